"""The push window in whole control cycles (docs/plant.md, the push): an
onset or a length inside a cycle goes to the nearest cycle, half a cycle
up, by one rule in the plant. Checked on onsets that binary floating point
cannot hold (0.7 s is 699.999... cycles as a double) and on half cycles, in
`run` (in-process) and in a sweep's forked scan, whose prefix must end
before the window whatever the onset."""
import json

import numpy as np
import pytest

from biped_hil import paths
from biped_hil.judge import gait_metrics
from conftest import run

pytestmark = pytest.mark.usefixtures("built")

HIL = paths.ROOT / ".venv" / "bin" / "biped-hil"
CYCLE_S = 0.001
# (onset s, length s) -> (first pushed cycle, cycles pushed)
WINDOWS = {(0.7, 0.2): (700, 200), (2.3, 0.2): (2300, 200), (2.2875, 0.2): (2288, 200),
           (2.0125, 0.1004): (2013, 100), (1.8, 0.2): (1800, 200), (1.23449, 0.0505): (1234, 51)}


def _pushed_cycles(truth_csv):
    """(first pushed cycle, how many) from truth.csv's push column alone."""
    d = gait_metrics.load_truth(truth_csv, ["t", "push_fx"])
    rows = np.flatnonzero(d["push_fx"] != 0)
    first = int(round(d["t"][rows[0]] / CYCLE_S)) - 1           # t is the cycle's end
    assert np.all(np.diff(rows) == 1), "the window is one run of cycles"
    return first, len(rows)


@pytest.mark.parametrize("onset_s, length_s", sorted(WINDOWS))
def test_a_push_starts_and_lasts_whole_cycles_by_the_rule(tmp_path, onset_s, length_s):
    out = tmp_path / "run"
    r = run([HIL, "run", "--scenario", "stand", "--transport", "inprocess", "--out", out, "--push", "5",
             "--push-start", repr(onset_s), "--push-duration", repr(length_s),
             "--duration", repr(onset_s + length_s + 0.05)])
    assert r.returncode == 0, r.stderr
    assert _pushed_cycles(out / "truth.csv") == WINDOWS[(onset_s, length_s)]
    d = gait_metrics.load_truth(out / "truth.csv", ["push_fx"])
    assert set(np.unique(d["push_fx"])) == {0.0, 5.0}             # every pushed cycle whole


@pytest.mark.parametrize("onset_s", [2.3, 0.7, 2.0125])
def test_a_sweep_forks_before_any_onset(tmp_path, onset_s):
    out = tmp_path / "sweep"
    r = run([HIL, "sweep", "--onset", repr(onset_s), "--max-force", "2", "--after", "0.2", "--no-pulls",
             "--modes", "paper", "--jobs", "1", "--out", out, "--keep-runs", tmp_path / "runs"], timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    kept = sorted((tmp_path / "runs").rglob("truth.csv"))
    assert kept, "the sweep kept its runs"
    first, _ = _pushed_cycles(kept[0])
    assert first == int(np.floor(onset_s / CYCLE_S + 0.5 + 1e-6))
    (series,) = json.loads((out / "sweep.json").read_text())["series"]
    assert series["forked"] and series["onset_s"] == onset_s and series["runs"] == 2
