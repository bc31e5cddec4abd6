"""The sweep's findings beyond its table (studies/sweep_findings.py): the
worst onset of each mode and direction, and the series' endings by cause,
on made-up series and on a real short sweep's sweep.json and sweep.md."""
import json

import pytest

from biped_hil.studies import sweep_findings
from biped_hil.studies.sweep import SeriesResult
from conftest import run
from biped_hil import paths

HIL = paths.ROOT / ".venv" / "bin" / "biped-hil"


def _series(onset, survived, fall=None, invalid=None, sign=1, comp=True):
    return SeriesResult(onset, comp, sign, survived, survived + 1 if fall else None, fall, None, survived + 1,
                        survived + 1 if invalid else None, invalid, balance="dcm", stepping=True)


SERIES = [_series(1.8, 48, "base_pitch"), _series(1.9, 35, "foot_tipped"), _series(2.0, 35, "base_pitch"),
          _series(2.1, 60), _series(2.2, 40, invalid=["pad_bottomed"]), _series(1.8, 45, "foot_tipped", sign=-1)]


def test_the_worst_onset_is_the_smallest_margin_with_every_onset_that_has_it():
    rows = {(w["mode"], w["direction"]): w for w in sweep_findings.worst(SERIES)}
    push = rows[("dcm+stepping+comp", "push")]
    assert push["worst_n"] == 35 and push["onsets_s"] == [1.9, 2.0]
    assert push["endings"] == ["base_pitch", "foot_tipped"]
    assert rows[("dcm+stepping+comp", "pull")]["worst_n"] == 45


def test_every_series_is_counted_once_by_how_it_ended():
    (push,) = [c for c in sweep_findings.by_cause(SERIES) if c["direction"] == "push"]
    assert push["causes"] == {"base_pitch": 2, "foot_tipped": 1, sweep_findings.CAP: 1,
                              "left the model (pad_bottomed)": 1}
    assert sum(push["causes"].values()) == 5
    md = sweep_findings.markdown(sweep_findings.worst(SERIES), sweep_findings.by_cause(SERIES))
    assert "| dcm+stepping+comp | push | 35 | 1.9000, 2.0000 | base_pitch; foot_tipped |" in md


@pytest.mark.usefixtures("built")
def test_a_sweep_reports_its_worst_onset_and_its_falls_by_cause(tmp_path):
    out = tmp_path / "sweep"
    r = run([HIL, "sweep", "--onset", "1.8", "--onset", "2.0", "--max-force", "30", "--after", "1.0",
             "--no-pulls", "--modes", "paper", "--jobs", "2", "--out", out], timeout=900)
    assert r.returncode == 0, r.stderr[-2000:]
    doc = json.loads((out / "sweep.json").read_text())
    margins = {s["onset_s"]: s["max_survived_n"] for s in doc["series"]}
    (worst,) = doc["worst"]
    assert worst["worst_n"] == min(margins.values())
    assert worst["onsets_s"] == [o for o, m in margins.items() if m == worst["worst_n"]]
    (causes,) = doc["falls_by_cause"]
    assert sum(causes["causes"].values()) == 2
    expected = {s["fall_reason"] for s in doc["series"] if s["first_fall_n"] is not None}
    assert expected <= set(causes["causes"])
    assert "## The worst onset" in (out / "sweep.md").read_text()
    # Beside each margin, the stepping bound of its onset and the ratio.
    bounds = {b["onset_s"]: b for b in doc["bound"]}
    for onset, margin in margins.items():
        b = bounds[onset]
        assert b["push_bound_n"] >= b["push_placement_n"] > 0
        assert b["push_paper_ratio"] == pytest.approx(margin / b["push_bound_n"], abs=1e-3)
    assert "## Against the stepping bound" in (out / "sweep.md").read_text()
