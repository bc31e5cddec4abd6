"""The paper's figures re-measured from the plant's truth alone.

An outside check of every figure make paper reports: it reads a session's
truth.csv and plant.json (and the foot it ran on), never the controller's
bus record, and judges the true ZMP over true single support (the other
foot carries under SWING_UNLOADED_N). The supporting ankle, its toe and
heel points come from the foot's pose in truth.csv and the foot's sole.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

from ..config.foot import Foot, of_session
from .gait_metrics import ANKLE_ABOVE_FOOT_COM_M, ankle_xz, step_times

SWING_UNLOADED_N = 5.0
CARRYING_N = 20.0        # a foot that carries: a heel or toe judged unloaded only under a loaded foot
# A heel point less than this deep in the pad carries under 10 N of Eq. 14's
# law at k0/2 (the plant's two sole points): unloaded beside a toe that carries the rest.
HEEL_UNLOADED_PEN_M = 0.001
CYCLE_S = 0.001


def read_truth(path: Path) -> dict:
    """truth.csv's columns by name, read once."""
    import numpy as np
    names = path.open().readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


@dataclass
class Support:
    """Per cycle: the supporting side (0 left, 1 right, -1 none) in true single
    support, the true ZMP relative to its ankle, and its sole's ends."""
    side: "object"
    zmp_rel_m: "object"
    toe_gap_m: "object"      # the toe point ahead of the ZMP, in world x
    heel_lifted: "object"    # the heel point under HEEL_UNLOADED_PEN_M deep while the foot carries
    pitch_rad: "object"


def support(d: dict, foot: Foot, pad_m: float) -> Support:
    import numpy as np
    n = len(d["t"])
    side = np.full(n, -1)
    rel = np.full(n, np.nan)
    gap = np.full(n, np.nan)
    lifted = np.zeros(n, dtype=bool)
    pitch = np.full(n, np.nan)
    for k, (s, o) in enumerate((("l", "r"), ("r", "l"))):
        sel = (d[f"fz_{s}"] > SWING_UNLOADED_N) & (d[f"fz_{o}"] < SWING_UNLOADED_N)
        th = d[f"foot_{s}_pitch"]
        fwd_x, fwd_z, up_x, up_z = np.cos(th), -np.sin(th), np.sin(th), np.cos(th)
        ax, az = ankle_xz(d, s, foot)
        h = 2 * ANKLE_ABOVE_FOOT_COM_M
        toe_x = ax + foot.toe_m * fwd_x - h * up_x
        heel_z = az - foot.heel_m * fwd_z - h * up_z
        side[sel] = k
        rel[sel] = (d["zmp_x_true"] - ax)[sel]
        gap[sel] = (toe_x - d["zmp_x_true"])[sel]
        lifted |= sel & (heel_z > pad_m - HEEL_UNLOADED_PEN_M) & (d[f"fz_{s}"] > CARRYING_N)
        pitch[sel] = th[sel]
    return Support(side=side, zmp_rel_m=rel, toe_gap_m=gap, heel_lifted=lifted, pitch_rad=pitch)


def segments(side) -> list[tuple[int, int]]:
    """Runs of one supporting side: (first, last+1) cycle indices."""
    out, k = [], 0
    n = len(side)
    while k < n:
        if side[k] < 0:
            k += 1
            continue
        j = k
        while j < n and side[j] == side[k]:
            j += 1
        out.append((k, j))
        k = j
    return [(a, b) for a, b in out if b - a >= 20]   # a 20 ms touch is not a support


@dataclass
class Judgement:
    fell: bool
    fall_reason: str | None
    model_valid: bool
    steps_after_push: int
    peak_m: float | None             # the true ZMP's peak over the push's support and the next
    peak_toe_gap_m: float | None     # the sole's toe (toe_m) ahead of that peak
    min_toe_point_gap_m: float | None  # the least the toe point lay ahead of the ZMP there
    outside_s: float                 # time past the band there
    heel_lifted_s: float             # time the supporting heel was unloaded there
    max_pitch_deg: float | None
    undisturbed_max_m: float | None  # the whole walk's single-support peak (the walk's Fig. 4)
    boundary_m: float

    def as_dict(self) -> dict:
        return asdict(self)


def judge(run_dir: Path, push_start_s: float, push_s: float, foot: Foot | None = None) -> Judgement:
    """The session in run_dir on its foot (None: the one its summary names)."""
    import numpy as np
    d = read_truth(run_dir / "truth.csv")
    plant = json.loads((run_dir / "plant.json").read_text())
    foot = foot or of_session(run_dir)
    sup = support(d, foot, plant["geometry"]["pad_thickness_m"])
    t = d["t"]
    end = plant["fall_time_s"] if plant["fell"] else t[-1]
    segs = [(a, b) for a, b in segments(sup.side) if t[a] <= end]
    walking = t > 0.5                                  # after the first single support's start
    sel = np.zeros(len(t), dtype=bool)
    first = next((i for i, (a, b) in enumerate(segs) if t[b - 1] >= push_start_s), None)
    for a, b in segs[first:first + 2] if first is not None else []:
        sel[a:b] = True
    sel &= t <= end
    rel = sup.zmp_rel_m
    outside = sel & ((rel > foot.boundary_m) | (rel < foot.rear_m))
    any_sel = bool(np.any(sel & ~np.isnan(rel)))
    peak = float(np.nanmax(rel[sel])) if any_sel else None
    steps_after = sum(1 for s in step_times(d) if s > push_start_s + push_s and s <= end)
    whole = walking & (t <= end) & ~np.isnan(rel)
    return Judgement(
        fell=bool(plant["fell"]), fall_reason=plant["fall_reason"] or None,
        model_valid=bool(plant.get("model_valid", True)), steps_after_push=steps_after,
        peak_m=peak, peak_toe_gap_m=None if peak is None else foot.toe_m - peak,
        min_toe_point_gap_m=float(np.nanmin(sup.toe_gap_m[sel])) if any_sel else None,
        outside_s=round(float(np.sum(outside)) * CYCLE_S, 3),
        heel_lifted_s=round(float(np.sum(sel & sup.heel_lifted)) * CYCLE_S, 3),
        max_pitch_deg=float(np.degrees(np.nanmax(sup.pitch_rad[sel]))) if any_sel else None,
        undisturbed_max_m=float(np.max(rel[whole])) if np.any(whole) else None,
        boundary_m=foot.boundary_m)
