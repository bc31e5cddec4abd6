"""Walking over SocketCAN (issue 4): the paper's controller in biped-fw and
the plant in biped-sim on vcan0, 5 s. It walks, and its summary and truth
equal the in-process run's: the bus carries the same encoded frames."""
import pytest

from hilutil import both_transports

pytestmark = pytest.mark.hil

SAME = ("fell", "fall_reason", "steps", "distance_m", "zmp_max_m", "zmp_min_m", "time_outside_boundary_s",
        "single_support_s", "zmp_undefined_s", "duration_s")


@pytest.fixture(scope="module")
def walks(vcan, tmp_path_factory):
    return both_transports("walk", tmp_path_factory.mktemp("walk"), 5.0)


def test_walk_over_socketcan_matches_inprocess(walks):
    (s_dir, s), (i_dir, i) = walks["socketcan"], walks["inprocess"]
    assert not s["fell"]
    assert s["steps"] >= 4          # 5 s: the initial double support, then a step each 0.65 s
    assert s["distance_m"] > 0.3
    assert {k: s[k] for k in SAME} == {k: i[k] for k in SAME}
    assert (s_dir / "truth.csv").read_bytes() == (i_dir / "truth.csv").read_bytes()
    assert s["controller"]["fb_missed"] == 0 and s["devices"]["cmd_missing"] == 0
