"""Walking over SocketCAN (issues 4 and 5): the paper's controller in
biped-fw and the plant in biped-sim on vcan0. Each run's summary and
truth equal the in-process run's: the bus carries the same encoded
frames, the compensator sees the same inputs.

- The walk, 5 s: it walks.
- +20 N at 1.8-2.0 s with the compensator on, 4 s (the push and the two
  steps after it, where a fall would come): no fall, the compensator acts.
- The same push met by DCM balance and capture-point stepping (beyond the
  paper), 3 s: the landing moved, and the bus gives the in-process truth.
- The paper's +15 N on the paper's foot with the planned lift, 2.5 s: the
  foot reaches both nodes' models and the plant alike, the lift acts.
"""
import pytest


pytestmark = pytest.mark.hil

SAME = ("fell", "fall_reason", "steps", "distance_m", "zmp_max_m", "zmp_min_m", "time_outside_boundary_s",
        "single_support_s", "zmp_undefined_s", "duration_s", "steps_after_push", "compensation_active_s", "push")


def assert_same_as_inprocess(pair):
    (s_dir, s), (i_dir, i) = pair["socketcan"], pair["inprocess"]
    assert {k: s[k] for k in SAME} == {k: i[k] for k in SAME}
    assert (s_dir / "truth.csv").read_bytes() == (i_dir / "truth.csv").read_bytes()
    assert s["controller"]["fb_missed"] == 0 and s["devices"]["cmd_missing"] == 0
    return s


@pytest.fixture(scope="module")
def walks(both_transports, tmp_path_factory):
    return both_transports("walk", tmp_path_factory.mktemp("walk"), 5.0)


@pytest.fixture(scope="module")
def pushed(both_transports, tmp_path_factory):
    return both_transports("push20", tmp_path_factory.mktemp("push20"), 4.0)


@pytest.fixture(scope="module")
def stepped(both_transports, tmp_path_factory):
    return both_transports("push20_step", tmp_path_factory.mktemp("push20_step"), 3.0)


def test_walk_over_socketcan_matches_inprocess(walks):
    s = assert_same_as_inprocess(walks)
    assert not s["fell"]
    assert s["steps"] >= 4          # 5 s: the initial double support, then a step each 0.65 s
    assert s["distance_m"] > 0.3


def test_push20_with_compensation_over_socketcan_matches_inprocess(pushed):
    s = assert_same_as_inprocess(pushed)
    assert s["compensation"] and s["push"] == {"force_n": 20.0, "start_s": 1.8, "duration_s": 0.2}
    assert not s["fell"], s["fall_reason"]
    assert s["compensation_active_s"] > 0.1


def test_push20_with_stepping_over_socketcan_matches_inprocess(stepped):
    s = assert_same_as_inprocess(stepped)
    assert s["balance"] == "dcm" and s["stepping"] is True
    assert not s["fell"], s["fall_reason"]
    # The pushed swing landed more than 0.1 m ahead of its nominal foothold,
    # one 0.12 m step ahead of the stance foot as the push began: the step
    # moved. (The stance foot may lift at once after it, so it is read then.)
    import numpy as np
    truth = np.genfromtxt(stepped["socketcan"][0] / "truth.csv", delimiter=",", names=True)
    landed, onset = int(round(2.3 / 0.001)), int(round(1.8 / 0.001))
    assert truth["foot_l_x"][landed] - (truth["foot_r_x"][onset] + 0.12) > 0.1


@pytest.fixture(scope="module")
def paper15(both_transports, tmp_path_factory):
    return both_transports("paper", tmp_path_factory.mktemp("paper15"), 2.5, push_n=15.0)


def test_the_paper_foot_15n_over_socketcan_matches_inprocess(paper15):
    s = assert_same_as_inprocess(paper15)
    assert s["foot"] == {"name": "paper", "heel_m": 0.0, "toe_m": 0.1, "boundary_m": 0.07}
    assert not s["fell"] and s["compensation_active_s"] > 0.05
    assert s["zmp_true_max_m"] > s["foot"]["boundary_m"]
