"""The paper's +20 N push at the base (1.8..2.0 s): the robot rides it out,
and the plant's true ZMP stays within my own limit. Run it on the
emulated Cortex-M4F with `pytest --biped-node m4`."""
import pytest

ZMP_LIMIT_M = 0.06           # my threshold on the true ZMP, ahead of the stance ankle


@pytest.mark.hil(scenario="push20", duration_s=2.5)
def test_the_robot_rides_out_a_20_n_push_with_the_true_zmp_within_my_limit(hil):
    summary = hil.summary()
    assert summary["model_valid"], summary["model_invalid_reasons"]
    assert not summary["fell"], summary["fall_reason"]
    assert summary["zmp_true_max_m"] < ZMP_LIMIT_M

    truth = hil.truth(["t", "push_fx"])                      # the push happened, as planned
    pushed = truth["t"][truth["push_fx"] > 0]
    assert truth["push_fx"].max() == pytest.approx(20.0)
    assert pushed.min() == pytest.approx(1.8, abs=0.002) and pushed.max() == pytest.approx(2.0, abs=0.002)
