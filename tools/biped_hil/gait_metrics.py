"""Gait figures of a session for summary.json (DESIGN section 8).

Two sources, on purpose:
- steps and distance come from the plant's truth.csv, so that the judge of
  a walk does not take the controller's word for it;
- the ZMP figures come from the controller's FW_STATUS frames in bus.log
  (the *sensed* ZMP relative to the supporting ankle, as DESIGN section 8
  asks), so they are what the firmware itself saw.
"""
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


def load_truth(truth: Path):
    """truth.csv as a numpy structured array, read once per summary."""
    import numpy as np
    return np.genfromtxt(truth, delimiter=",", names=True)


def _touchdowns(fz, on_n: float, off_n: float):
    """(i, i_off) per touchdown: the row where the load rose above on_n,
    and the row where it had fallen below off_n before."""
    in_air, i_off = False, 0
    for i, f in enumerate(fz):
        if in_air and f > on_n:
            in_air = False
            yield i, i_off
        elif not in_air and f < off_n:
            in_air, i_off = True, i


def step_times(d) -> list[float]:
    """When either foot touched down after a real lift-off (a step), sorted."""
    t = d["t"]
    times = []
    for side in ("l", "r"):
        foot_x = d[f"foot_{side}_x"]
        for i, i_off in _touchdowns(d[f"fz_{side}"], TOUCHDOWN_N, LIFTOFF_N):
            if t[i] - t[i_off] >= MIN_AIR_S and abs(foot_x[i] - foot_x[i_off]) >= MIN_STRIDE_M:
                times.append(float(t[i]))
    return sorted(times)


def steps_from_truth(d, until_s: float | None = None) -> tuple[int, float]:
    """Steps and the base's travel in x, up to until_s (a fall: what the
    robot does on the ground is not walking)."""
    if until_s is not None:
        d = d[d["t"] <= until_s]
    if len(d) == 0:
        return 0, 0.0
    return len(step_times(d)), float(d["base_x"][-1] - d["base_x"][0])


TD_WINDOW_S = 0.15           # the touchdown transient: the weight acceptance's first 150 ms


@dataclass
class TouchdownFigures:
    touchdowns: int
    peak_force_rate_n_s: float | None   # median over touchdowns of the peak |d fz / dt| in the window
    rebound_m: float | None             # median of the foot's largest rise above its touchdown height


def touchdowns_from_truth(d) -> TouchdownFigures:
    """The touchdown transient, from the plant's truth: how hard the load
    changes and how far the foot bounces back up (the paper's reason for
    the impedance modulation)."""
    import numpy as np
    rates, rebounds = [], []
    n_win = int(round(TD_WINDOW_S / CYCLE_S))
    t = d["t"]
    for side in ("l", "r"):
        fz, z = d[f"fz_{side}"], d[f"foot_{side}_z"]
        rate = np.abs(np.diff(fz)) / CYCLE_S
        for i, i_off in _touchdowns(fz, 8.0, 3.0):
            if t[i] - t[i_off] >= 0.1 and i + n_win < len(fz):
                rates.append(rate[i:i + n_win].max())
                rebounds.append((z[i:i + n_win] - z[i]).max())
    if not rates:
        return TouchdownFigures(0, None, None)
    return TouchdownFigures(len(rates), round(float(np.median(rates)), 1), round(float(np.median(rebounds)), 6))


def frames(bus_log: Path, can_id: int):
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


def statuses(bus_log: Path) -> list[dict]:
    """Every FW_STATUS of a candump -L log, decoded, one per control cycle."""
    return [protocol.decode(FW_STATUS_ID, data) for data in frames(bus_log, FW_STATUS_ID)]


def single_support(support, phase):
    """Where the sensed ZMP is judged against the band: the gait in single
    support and one foot down (st_support). Scalars or numpy arrays."""
    return (phase == GAIT_SS) & ((support == 1) | (support == 2))


def zmp_from_bus_log(bus_log: Path, until_s: float | None = None) -> ZmpFigures:
    rel = []
    ss = undefined = active = 0
    cycles = 0
    for data in frames(bus_log, FW_STATUS_ID):
        try:
            m = protocol.decode(FW_STATUS_ID, data)
        except Exception:
            continue                          # counted by nobody: a bad frame is the firmware's business
        cycles += 1
        if until_s is not None and cycles * CYCLE_S > until_s:
            continue                          # after a fall: not walking any more
        active += int(m["st_comp_active"])
        if not single_support(m["st_support"], m["st_gait_phase"]):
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
