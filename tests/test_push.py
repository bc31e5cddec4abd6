"""The paper's experiments (Section 5), in-process: the walk without a
push, +15 N and +20 N at the base CoM from 1.8 s to 2.0 s, with and
without the on-line ZMP compensator (docs/balance.md).

- No push: the compensator never acts, so the walk with it on is the walk
  without it, to the byte of truth.csv.
- +15 N: no fall either way; the sensed ZMP leaves the band both ways, and
  with compensation it spends less time outside and goes less far past
  the band; the compensator is active during the push and after it, and
  the base is back at its nominal height within the documented time.
- +20 N without compensation: the ZMP runs to the toe and stays there, and
  the robot falls. With compensation: no fall, and at least 5 steps after
  the push.
"""
import numpy as np
import pytest

from biped_hil.judge import trace
from biped_hil.config import foot, scenario
from biped_hil.judge import gait_metrics
from biped_hil.report import paper
from biped_hil.run import session

DURATION_S = 6.0
CENTRED = foot.FEET["centred"]   # the push15 and push20 scenarios' foot
PUSH_END_S = 2.0
TOE_M = 0.045                 # the supporting sole's CoP limit: toe 5 cm less the 5 mm margin
RETURN_S = 0.3                # zc_params_default: the cubic's duration (docs/compensator.md)


def _run(out, name, comp, duration=DURATION_S):
    req = session.Request(scenario=scenario.load(name), out=out, transport="inprocess", duration_s=duration,
                          comp=comp, quiet=True)
    return session.run(req)


@pytest.fixture(scope="module")
def runs(built, tmp_path_factory):
    root = tmp_path_factory.mktemp("push")
    got = {}
    for key, name, comp, dur in (("walk_on", "walk", True, 10.0), ("walk_off", "walk", False, 10.0),
                                 ("p15_on", "push15", True, DURATION_S), ("p15_off", "push15", False, DURATION_S),
                                 ("p20_on", "push20", True, DURATION_S), ("p20_off", "push20", False, DURATION_S)):
        got[key] = (_run(root / key, name, comp, dur), root / key)
    return got


def _beyond_band_cm_s(trace):
    """The single-support ZMP's excursion past the band, integrated (cm s)."""
    z = np.abs(np.nan_to_num(paper.ss_zmp_cm(trace)))
    over = np.clip(z - CENTRED.boundary_m * 100, 0, None)
    return float(np.sum(over) * gait_metrics.CYCLE_S)


def test_no_push_walk_is_the_same_with_the_compensator_on(runs):
    (on, on_dir), (off, off_dir) = runs["walk_on"], runs["walk_off"]
    assert on["compensation"] and not off["compensation"]
    assert not on["fell"] and on["steps"] >= 10 and on["distance_m"] >= 1.0
    assert on["time_outside_boundary_s"] == 0.0
    assert on["compensation_active_s"] == 0.0
    assert (on_dir / "truth.csv").read_bytes() == (off_dir / "truth.csv").read_bytes()


def test_15n_no_fall_either_way_and_the_compensator_keeps_the_zmp_closer(runs):
    (on, on_dir), (off, off_dir) = runs["p15_on"], runs["p15_off"]
    assert on["push"] == {"force_n": 15.0, "start_s": 1.8, "duration_s": 0.2}
    assert not on["fell"], on["fall_reason"]
    assert not off["fell"], off["fall_reason"]
    # The ZMP leaves the band either way (the paper's Fig. 5) ...
    assert on["time_outside_boundary_s"] > 0.05 and off["time_outside_boundary_s"] > 0.05
    assert on["zmp_max_m"] > CENTRED.boundary_m and off["zmp_max_m"] > CENTRED.boundary_m
    # ... and with the compensator it is back inside sooner and goes less far past the band.
    assert on["time_outside_boundary_s"] < off["time_outside_boundary_s"]
    t_on, t_off = trace.load_trace(on_dir), trace.load_trace(off_dir)
    assert _beyond_band_cm_s(t_on) < 0.8 * _beyond_band_cm_s(t_off)


def test_15n_compensator_acts_during_and_after_the_push_and_the_base_returns(runs):
    (on, on_dir), (walk, walk_dir) = runs["p15_on"], runs["walk_on"]
    tr = trace.load_trace(on_dir)
    active = tr.comp_active > 0
    assert active[(tr.t >= 1.8) & (tr.t < PUSH_END_S)].any()
    assert active[(tr.t >= PUSH_END_S) & (tr.t < 3.0)].any()    # Fig. 6: it goes on after the push
    assert np.abs(tr.zdd_des[active]).max() > 1.0                 # it asked for something
    # Back home: the offset is zero within RETURN_S of the compensator's
    # last activity, and the base height is the unpushed walk's again.
    last = tr.t[np.flatnonzero(active)[-1]]
    assert last < 4.0
    home = tr.t > last + RETURN_S + 0.002
    assert np.all(tr.dz[home] == 0.0)
    d = gait_metrics.load_truth(on_dir / "truth.csv")
    w = gait_metrics.load_truth(walk_dir / "truth.csv")
    n = len(d)
    late = d["t"] > last + RETURN_S + 0.2
    assert np.abs(d["base_z"][late] - w["base_z"][:n][late]).max() < 0.003


def test_20n_without_compensation_zmp_stays_at_the_toe_and_the_robot_falls(runs):
    s, out = runs["p20_off"]
    assert s["fell"], "the paper's Fig. 7-8: without compensation +20 N is a fall"
    assert s["fall_reason"].startswith(("foot_tipped", "base_pitch", "base_low", "body_contact"))
    tr = trace.load_trace(out)
    zmp_cm = np.where(tr.t < s["fall_time_s"], paper.ss_zmp_cm(tr), np.nan)
    at_toe = np.nan_to_num(zmp_cm) >= (TOE_M - 0.0005) * 100
    # It reaches the toe and stays there: the longest run of cycles at the toe.
    runs_ = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], at_toe.astype(int), [0]]))))[::2]
    assert s["zmp_max_m"] >= TOE_M
    assert runs_.max() * gait_metrics.CYCLE_S >= 0.15


def test_20n_with_compensation_walks_on(runs):
    s, _ = runs["p20_on"]
    assert not s["fell"], s["fall_reason"]
    assert s["steps_after_push"] >= 5
    assert s["compensation_active_s"] > 0.1


def test_the_paper_cases_stay_inside_the_plants_model(runs):
    """No sole point past Eq. 14's range, no crashed stop, no drift, in any
    of the paper's cases (docs/plant.md): their outcomes count."""
    for key, (s, _) in runs.items():
        assert s["model_valid"] is True, (key, s["model_invalid_reasons"])
        assert max(s["pad_max_penetration_m"].values()) < 0.997 * 0.01, key


def test_zmp_figures_are_judged_over_single_support_proper(runs):
    """The summary's ZMP figures count only cycles in which the swing foot's
    measured load is below 2 N (a landing foot carries load before the
    touchdown detector fires), and give the plant's true ZMP over the same
    cycles beside the sensed one; both stay on the sole."""
    for key in ("p15_on", "p15_off", "p20_on", "p20_off"):
        s, out = runs[key]
        c = gait_metrics.cycles(out / "bus.log")
        ss = gait_metrics.single_support(c["support"], c["phase"], c["fz_l"], c["fz_r"])
        swing_fz = np.where(c["support"] == 1, c["fz_r"], c["fz_l"])
        assert ss.sum() > 1000 and np.all(swing_fz[ss] < gait_metrics.SWING_UNLOADED_N), key
        # The firmware's own single support is wider: it includes landing feet under load.
        firmware_ss = (c["phase"] == gait_metrics.GAIT_SS) & ((c["support"] == 1) | (c["support"] == 2))
        assert np.any(firmware_ss & ~ss & (swing_fz > 4.0)), key
        assert -0.05 <= s["zmp_true_min_m"] < s["zmp_true_max_m"] <= 0.05, key
        assert abs(s["zmp_true_max_m"] - s["zmp_max_m"]) < 0.005, key
