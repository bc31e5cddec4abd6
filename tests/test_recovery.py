"""Push recovery beyond one step, in-process, judged on the plant's truth
(docs/recovery.md): a push late in single support, at an onset the
8-point sweep grid does not hold, that the stepping survives with the
landing time chosen with the place and the next step started at once
where one step cannot capture, and did not with the sooner rule alone."""
import json

import numpy as np
import pytest

from biped_hil.config import programs
from conftest import ROOT, run

INPROC = ROOT / "build" / "biped-inproc"
ONSET_S, PUSH_S, FORCE_N = 2.05, 0.2, 36.0
RECOVERY = ["--balance", "dcm", "--stepping", "on", "--comp", "on"]
# The laws before step timing and capturability: the sooner rule alone, only a long step skips the double support.
SOONER_ONLY = ["--step-timing", "on", "--set", "step_adjust.n_step=1"]
LOADED_N = 20.0              # a foot carrying more is down


def _pushed(out, *extra):
    out.mkdir(parents=True, exist_ok=True)
    r = run([INPROC, "--out", out, "--quiet", "--mode", "walk", "--duration", ONSET_S + PUSH_S + 4.0,
             "--push", FORCE_N, "--push-start", ONSET_S, "--push-duration", PUSH_S, *RECOVERY, *extra])
    assert r.returncode == 0, r.stderr
    return json.loads((out / "plant.json").read_text()), np.genfromtxt(out / "truth.csv", delimiter=",", names=True)


def landings(truth, after_s: float) -> list[tuple[float, str, float, float]]:
    """(time, side, ankle x, capture point x) at each touchdown after after_s,
    in time order; the capture point is the base's, x + v / w."""
    w = programs.node_params()["step_adjust.omega_rad_s"]["default"]
    out = []
    for side in "lr":
        down = truth[f"fz_{side}"] > LOADED_N
        for i in np.flatnonzero(np.diff(down.astype(int)) == 1) + 1:
            if truth["t"][i] > after_s:
                out.append((float(truth["t"][i]), side, float(truth[f"foot_{side}_x"][i]),
                            float(truth["base_x"][i] + truth["base_vx"][i] / w)))
    return sorted(out)


@pytest.fixture(scope="module")
def recovered(tmp_path_factory, built):
    return _pushed(tmp_path_factory.mktemp("recovery"))


def test_a_push_between_the_grids_onsets_is_survived_with_steps_after_it(recovered):
    plant, truth = recovered
    assert not plant["fell"] and plant["model_valid"]
    assert len(landings(truth, ONSET_S + PUSH_S)) >= 5


def test_the_sooner_rule_alone_falls_there(tmp_path, built):
    plant, _ = _pushed(tmp_path / "sooner", *SOONER_ONLY)
    assert plant["fell"]


def test_two_steps_recover_where_one_does_not(recovered):
    """The first landing after the onset leaves the capture point past the
    new foot's CoP reach (one step does not capture); the second lands with
    it inside that reach (sole_ahead_m: the tolerance is the sole's own)."""
    _, truth = recovered
    c = programs.node_params()["step_adjust.sole_ahead_m"]["default"]
    (t1, s1, foot1, xi1), (t2, s2, foot2, xi2) = landings(truth, ONSET_S)[:2]
    assert s1 != s2 and t2 > t1
    assert xi1 - foot1 > c
    assert abs(xi2 - foot2) <= c
    # The second step is a recovery step: longer than the plan's.
    assert foot2 - foot1 > programs.node_params()["gait.step_len_m"]["default"] + 0.1
