"""Gait figures of a session for summary.json (DESIGN section 8).

Two sources, on purpose:
- steps and distance come from the plant's truth.csv, so that the judge of
  a walk does not take the controller's word for it;
- the ZMP figures come from the controller's FW_STATUS frames in bus.log
  (the *sensed* ZMP relative to the supporting ankle, as DESIGN section 8
  asks), so they are what the firmware itself saw.
"""
import csv
from dataclasses import dataclass
from pathlib import Path

from . import protocol

CYCLE_S = 1e-3
BAND_HALF_M = 0.035          # the 7 cm safety band around the supporting ankle (DESIGN section 6)
TOUCHDOWN_N = 20.0           # a foot lands when its true load rises above this ...
LIFTOFF_N = 5.0              # ... after having been below this
MIN_AIR_S = 0.02             # for at least this long (a bounce is not a step) ...
MIN_STRIDE_M = 0.02          # ... and this far from where it lifted off (nor is a foot hopping in place)
FW_STATUS_ID = 0x300
GAIT_SS = 1


@dataclass
class ZmpFigures:
    zmp_max_m: float | None
    zmp_min_m: float | None
    time_outside_boundary_s: float
    single_support_s: float
    zmp_undefined_s: float       # single-support cycles without a valid sensed ZMP
    cycles: int                  # FW_STATUS frames read
    compensation_active_s: float = 0.0   # cycles with st_comp_active


def steps_from_truth(truth: Path) -> tuple[int, float]:
    """Touchdowns of either foot after a real lift-off, and the base's travel in x."""
    steps = 0
    x0 = x1 = None
    airborne = {"l": 0.0, "r": 0.0}     # seconds below LIFTOFF_N, while in the air
    in_air = {"l": False, "r": False}
    lift_x = {"l": 0.0, "r": 0.0}
    with open(truth, newline="") as f:
        rows = csv.DictReader(f)
        last_t = 0.0
        for row in rows:
            t = float(row["t"])
            dt = t - last_t
            last_t = t
            x = float(row["base_x"])
            x0 = x if x0 is None else x0
            x1 = x
            for side in ("l", "r"):
                fz = float(row[f"fz_{side}"])
                foot_x = float(row[f"foot_{side}_x"])
                if in_air[side]:
                    airborne[side] += dt
                    if fz > TOUCHDOWN_N:
                        if airborne[side] >= MIN_AIR_S and abs(foot_x - lift_x[side]) >= MIN_STRIDE_M:
                            steps += 1
                        in_air[side] = False
                elif fz < LIFTOFF_N:
                    in_air[side] = True
                    airborne[side] = 0.0
                    lift_x[side] = foot_x
    return steps, (x1 - x0) if x0 is not None else 0.0


TD_WINDOW_S = 0.15           # the touchdown transient: the weight acceptance's first 150 ms


@dataclass
class TouchdownFigures:
    touchdowns: int
    peak_force_rate_n_s: float | None   # median over touchdowns of the peak |d fz / dt| in the window
    rebound_m: float | None             # median of the foot's largest rise above its touchdown height


def touchdowns_from_truth(truth: Path) -> TouchdownFigures:
    """The touchdown transient, from the plant's truth: how hard the load
    changes and how far the foot bounces back up (the paper's reason for
    the impedance modulation)."""
    import numpy as np
    d = np.genfromtxt(truth, delimiter=",", names=True)
    rates, rebounds = [], []
    n_win = int(round(TD_WINDOW_S / CYCLE_S))
    for side in ("l", "r"):
        fz, z, t = d[f"fz_{side}"], d[f"foot_{side}_z"], d["t"]
        rate = np.abs(np.diff(fz)) / CYCLE_S
        in_air, t_off = False, 0.0
        for i in range(len(fz)):
            if in_air and fz[i] > 8.0:
                in_air = False
                if t[i] - t_off >= 0.1 and i + n_win < len(fz):
                    rates.append(rate[i:i + n_win].max())
                    rebounds.append((z[i:i + n_win] - z[i]).max())
            elif not in_air and fz[i] < 3.0:
                in_air, t_off = True, t[i]
    if not rates:
        return TouchdownFigures(0, None, None)
    return TouchdownFigures(len(rates), round(float(np.median(rates)), 1), round(float(np.median(rebounds)), 6))


def _frames(bus_log: Path, can_id: int):
    """(data bytes) of every frame with this ID in a candump -L log."""
    wanted = f"{can_id:03X}#"
    with open(bus_log) as f:
        for line in f:
            parts = line.split()
            if len(parts) != 3 or not parts[2].startswith(wanted):
                continue
            body = parts[2][len(wanted):]
            if body.startswith("#"):          # CAN FD: ##<flags><data>
                body = body[2:]
            try:
                yield bytes.fromhex(body)
            except ValueError:
                continue                      # a torn line: not ours to judge


def zmp_from_bus_log(bus_log: Path) -> ZmpFigures:
    rel = []
    ss = undefined = active = 0
    cycles = 0
    for data in _frames(bus_log, FW_STATUS_ID):
        try:
            m = protocol.decode(FW_STATUS_ID, data)
        except Exception:
            continue                          # counted by nobody: a bad frame is the firmware's business
        cycles += 1
        active += int(m["st_comp_active"])
        single = m["st_support"] in (1, 2) and m["st_gait_phase"] == GAIT_SS
        if not single:
            continue
        ss += 1
        if m["st_zmp_valid"]:
            rel.append(float(m["st_zmp_rel_x"]))
        else:
            undefined += 1
    outside = sum(1 for r in rel if abs(r) > BAND_HALF_M)
    return ZmpFigures(
        zmp_max_m=round(max(rel), 4) if rel else None,
        zmp_min_m=round(min(rel), 4) if rel else None,
        time_outside_boundary_s=round(outside * CYCLE_S, 3),
        single_support_s=round(ss * CYCLE_S, 3),
        zmp_undefined_s=round(undefined * CYCLE_S, 3),
        cycles=cycles,
        compensation_active_s=round(active * CYCLE_S, 3),
    )
