"""biped-hil sweep: the push-recovery sweep, in-process over the cores.

One onset (the paper's), pushes only, up to 16 N: the series without
compensation stops at its first fall, 16 N, having survived 15 N (the
paper's +15 N case), and the one with compensation survives all 16.
The files it writes agree with what it found, and bad arguments are
refused with exit 2 before anything runs. The runs of one onset fork from
one shared prefix (biped-inproc --scan): each is its plain run to the
byte; a run that leaves the plant's model is never counted as survived.
"""
import json
import stat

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


def _same_run(a, b):
    """Two runs' files equal, but for the wall time."""
    pa, pb = (json.loads((d / "plant.json").read_text()) for d in (a, b))
    pa.pop("wall_s"), pb.pop("wall_s")
    assert pa == pb
    assert (a / "fw.json").read_bytes() == (b / "fw.json").read_bytes()
    assert (a / "truth.csv").read_bytes() == (b / "truth.csv").read_bytes()


def test_forked_runs_are_the_plain_runs_to_the_byte(built, tmp_path):
    """Forces 1..4 each way and compensation on and off, from one prefix,
    against the same sessions run from the start."""
    onset, push_s, after_s = 1.8, 0.2, 1.0
    series = [sweep.Series(onset, c, sg) for c in (False, True) for sg in (1, -1)]
    got = sweep.run_onset(onset, series, 4, push_s, after_s, built.INPROC_BIN, tmp_path / "forked")
    assert all(r.forked and r.max_survived_n == 4 for r in got)
    for s in series:
        for f in (1, 4):
            plain = tmp_path / "plain" / f"{s.comp}{s.sign}{f}"
            sweep.run_one(s.sign * f, onset, s.comp, onset + push_s + after_s, push_s, built.INPROC_BIN, plain)
            _same_run(tmp_path / "forked" / sweep._scan_name(s) / str(f), plain)


def test_without_a_shared_prefix_the_series_run_plain(built, tmp_path):
    """biped-inproc --scan exits 5 when the compensator acted before the
    push; the sweep then runs each force from the start, same results."""
    fake = tmp_path / "inproc"
    fake.write_text(f"#!/bin/sh\ncase \"$*\" in *--scan*) exit 5;; esac\nexec {built.INPROC_BIN} \"$@\"\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    series = [sweep.Series(1.8, False, 1)]
    plain = sweep.run_onset(1.8, series, 3, 0.2, 1.0, fake)
    forked = sweep.run_onset(1.8, series, 3, 0.2, 1.0, built.INPROC_BIN)
    assert not plain[0].forked and forked[0].forked
    assert (plain[0].max_survived_n, plain[0].first_fall_n) == (forked[0].max_survived_n, forked[0].first_fall_n)


def _rep(fell=False, valid=True, reasons=()):
    return {"fell": fell, "fall_reason": "base_pitch" if fell else "", "fall_time_s": 3.0, "model_valid": valid,
            "model_invalid_reasons": list(reasons)}


def test_a_run_outside_the_model_is_never_survived():
    s = sweep.Series(1.8, True, 1)
    stood_outside = sweep.series_result(s, [_rep(), _rep(), _rep(valid=False, reasons=["pad_bottomed"])], 40, True)
    assert stood_outside.max_survived_n == 2 and stood_outside.first_invalid_n == 3
    assert stood_outside.first_fall_n is None and stood_outside.invalid_reasons == ["pad_bottomed"]
    # A fall is a fall even where the model gave way on the way down.
    crashed = sweep.series_result(s, [_rep(), _rep(fell=True, valid=False, reasons=["joint_stop_torque"])], 40, True)
    assert crashed.max_survived_n == 1 and crashed.first_fall_n == 2 and crashed.first_invalid_n is None
    rows = sweep.table([stood_outside, sweep.series_result(sweep.Series(1.8, False, 1), [_rep(fell=True)], 40, True)])
    md = sweep.markdown(rows, 40)
    assert "| 1.8000 | 0 | 2 † |" in md and "left the plant's model" in md
    assert rows[0]["push_on_invalid_n"] == 3
