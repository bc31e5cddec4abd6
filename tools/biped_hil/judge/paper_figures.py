"""The paper's figures' thresholds and the claims about its robot without
compensation, on truth_judge's Judgement (docs/compensator.md, "The
paper's robot"): below the report, so that a study can ask them too."""
from __future__ import annotations

OFF_TOE_MIN_M = 0.005        # Fig. 5: without compensation the ZMP passes the band, this far off the toe
PEAK_GAIN_MIN_M = 0.003      # ... and the compensated peak lies at least this much lower
AT_TOE_M = 0.003             # Fig. 7: +20 N without compensation reaches the toe point within this
INSIDE_TOE_M = 0.002         # Fig. 9: with compensation its peak stays this far inside the toe point
STEPS_ON = 5                 # Fig. 9: and it walks on this many steps


def fig4_holds(walk) -> bool:
    """Fig. 4: the undisturbed walk's single-support ZMP inside the boundary."""
    return walk.undisturbed_max_m is not None and walk.undisturbed_max_m < walk.boundary_m


def fig5_off_holds(off) -> bool:
    """Fig. 5 without compensation: past the boundary, and OFF_TOE_MIN_M off the toe."""
    return off.peak_m is not None and off.peak_m > off.boundary_m and off.peak_toe_gap_m >= OFF_TOE_MIN_M


def fig7_8_holds(off20) -> bool:
    """Figs. 7-8: +20 N without compensation at the toe point within AT_TOE_M, and the foot tips or it falls."""
    tipped = off20.fell or off20.heel_lifted_s > 0
    return off20.min_toe_point_gap_m is not None and off20.min_toe_point_gap_m <= AT_TOE_M and tipped


def uncompensated_figures_hold(walk, off15, off20) -> bool:
    """What the paper shows of its robot without compensation (Figs. 4, 5 and 7-8), which the robot
    itself must show before its compensator is judged (docs/compensator.md, "The paper's robot")."""
    return fig4_holds(walk) and fig5_off_holds(off15) and fig7_8_holds(off20)
