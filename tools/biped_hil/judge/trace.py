"""A session's trace, one sample per control cycle: what the figures and
the animation read, from bus.log (the node's view) and truth.csv (the
plant's)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from . import gait_metrics
from ..config.foot import of_session


@dataclass
class Trace:
    t: "object"              # numpy arrays, one sample per control cycle
    zmp_rel_m: "object"      # sensed ZMP relative to the supporting ankle (NaN: undefined)
    true_zmp_rel_m: "object" # the plant's true ZMP relative to the same ankle
    support: "object"        # 1 left, 2 right, 3 both
    phase: "object"          # FW_STATUS st_gait_phase
    ss: "object"             # single support proper (gait_metrics.single_support)
    comp_active: "object"
    zdd_des: "object"        # the compensator's desired base acceleration, m/s2
    dz: "object"             # its base height offset, m
    truth: "object"


def load_trace(case_dir: Path) -> Trace:
    import numpy as np
    c = gait_metrics.cycles(case_dir / "bus.log")
    # FW_STATUS of cycle k answers SYNC k: the state at the end of period k.
    t = (np.arange(len(c["present"])) + 1) * gait_metrics.CYCLE_S
    truth = gait_metrics.load_truth(case_dir / "truth.csv")
    true_rel = gait_metrics.true_zmp_rel_m(truth, c["support"], of_session(case_dir))
    return Trace(t=t, zmp_rel_m=c["zmp_rel_m"], true_zmp_rel_m=true_rel,
                 support=c["support"], phase=c["phase"],
                 ss=gait_metrics.single_support(c["support"], c["phase"], c["fz_l"], c["fz_r"]),
                 comp_active=c["comp_active"],
                 zdd_des=c["status"]["st_base_zdd_des"],
                 dz=c["status"]["st_comp_dz"],
                 truth=truth)
