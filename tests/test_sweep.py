"""biped-hil sweep: the push-recovery sweep, in-process over the cores.

One onset (the paper's), pushes only, up to 16 N: the series without
compensation stops at its first fall, 16 N, having survived 15 N (the
paper's +15 N case), and the one with compensation survives all 16.
The files it writes agree with what it found, and bad arguments are
refused with exit 2 before anything runs.
"""
import json

import pytest

from biped_hil import cli, sweep


@pytest.fixture(scope="module")
def swept(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    rc = cli.main(["sweep", "--out", str(out), "--onset", "1.8", "--max-force", "16", "--no-pulls"])
    return rc, out


def test_sweep_finds_the_first_fall_in_1_n_steps(swept):
    rc, out = swept
    assert rc == 0
    doc = json.loads((out / "sweep.json").read_text())
    by_mode = {s["comp"]: s for s in doc["series"]}
    off, on = by_mode[False], by_mode[True]
    assert off["max_survived_n"] == 15 and off["first_fall_n"] == 16 and off["runs"] == 16
    assert off["fall_reason"] and off["fall_time_s"] > 2.0
    assert on["max_survived_n"] == 16 and on["first_fall_n"] is None
    assert doc["table"] == [{"onset_s": 1.8, "push_off_n": 15, "push_on_n": 16, "push_ratio": round(16 / 15, 3)}]


def test_sweep_writes_a_table_and_a_plot(swept):
    _, out = swept
    md = (out / "sweep.md").read_text()
    assert "| 1.8000 | 15 | ≥ 16 |" in md
    png = (out / "sweep.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_onsets_cover_one_gait_cycle_from_the_papers():
    o = sweep.onsets(8)
    assert o[0] == 1.8 and len(o) == 8
    assert o[-1] < 1.8 + sweep.GAIT_CYCLE_S and o[1] - o[0] == pytest.approx(sweep.GAIT_CYCLE_S / 8, abs=1e-4)


@pytest.mark.parametrize("args", [["--onsets", "0"], ["--onset", "x"], ["--onset", "0.1"], ["--onset", "nan"],
                                  ["--onset", "inf"], ["--after", "nan"], ["--max-force", "0"],
                                  ["--push-duration", "-1"], ["--after", "0"], ["--jobs", "-2"],
                                  ["--bogus"]])
def test_bad_sweep_arguments_exit_2(tmp_path, args, capsys):
    assert cli.main(["sweep", "--out", str(tmp_path / "s"), *args]) == 2
    assert not (tmp_path / "s").exists()
    err = capsys.readouterr().err
    assert err.strip(), "a refusal says why"
