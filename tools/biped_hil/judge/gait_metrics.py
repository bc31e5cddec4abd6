"""Gait figures of a session for summary.json (docs/summary.md).

Two sources, on purpose:
- steps and distance come from the plant's truth.csv, so that the judge of
  a walk does not take the controller's word for it;
- the sensed ZMP figures come from the controller's FW_STATUS frames in
  bus.log (relative to the supporting ankle, docs/summary.md), so they are
  what the firmware itself saw; the true ZMP beside them from truth.csv,
  over the same single-support cycles, judged by the feet's measured load.
"""
from dataclasses import dataclass
from pathlib import Path

from ..bus import protocol
from ..config.foot import FEET, DEFAULT as DEFAULT_FOOT, Foot

CYCLE_S = protocol.CYCLE_S
TOUCHDOWN_N = 20.0           # a foot lands when its true load rises above this ...
LIFTOFF_N = 5.0              # ... after having been below this
MIN_AIR_S = 0.02             # for at least this long (a bounce is not a step) ...
MIN_STRIDE_M = 0.02          # ... and this far from where it lifted off (nor is a foot hopping in place)
FW_STATUS_ID = 0x300
FOOT_FT_IDS = {"l": 0x191, "r": 0x192}
GAIT_SS = 1
# Single support proper: the gait's single support with the other foot's
# *measured* load below this. The controller's touchdown detector fires at
# 8 N, so a landing foot can carry 4-15 N before FW_STATUS says "both".
SWING_UNLOADED_N = 2.0
ANKLE_ABOVE_FOOT_COM_M = 0.02   # docs/plant.md: the ankle 2 cm above the foot's CoM, along the foot's up axis


@dataclass
class ZmpFigures:
    zmp_max_m: float | None
    zmp_min_m: float | None
    zmp_true_max_m: float | None     # the plant's true ZMP over the same cycles (None without truth.csv)
    zmp_true_min_m: float | None
    time_outside_boundary_s: float
    single_support_s: float
    zmp_undefined_s: float       # single-support cycles without a valid sensed ZMP
    cycles: int                  # FW_STATUS frames read
    compensation_active_s: float = 0.0   # cycles with st_comp_active
    undecodable: int = 0         # frames of the figures' IDs that failed to decode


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


def frames_by_id(bus_log: Path, can_ids) -> dict:
    """{ID: [data bytes, ...]} of every frame with one of these IDs in a
    candump -L log, in one pass over it."""
    wanted = {f"{i:03X}": i for i in can_ids}
    out = {i: [] for i in can_ids}
    with open(bus_log) as f:
        for line in f:
            parts = line.split()
            if len(parts) != 3 or "#" not in parts[2]:
                continue
            name, body = parts[2].split("#", 1)
            if name not in wanted:
                continue
            if body.startswith("#"):          # CAN FD: ##<flags><data>
                body = body[2:]
            try:
                out[wanted[name]].append(bytes.fromhex(body))
            except ValueError:
                continue                      # a torn line: the record check counts it
    return out


def frames(bus_log: Path, can_id: int) -> list:
    """(data bytes) of every frame with this ID in a candump -L log."""
    return frames_by_id(bus_log, (can_id,))[can_id]


def statuses(bus_log: Path) -> list[dict]:
    """Every FW_STATUS of a candump -L log, decoded, one per control cycle
    in the order of the cycles they carry."""
    status = frames_by_cycle(bus_log, (FW_STATUS_ID,))[0][FW_STATUS_ID]
    return [status[k] for k in sorted(status)]


def single_support(support, phase, fz_l, fz_r):
    """Where a ZMP is judged against the band: the gait in single support,
    one foot down by the firmware (st_support 1 left, 2 right), and the
    other foot's measured load below SWING_UNLOADED_N. Scalars or arrays."""
    left = (support == 1) & (fz_r < SWING_UNLOADED_N)
    right = (support == 2) & (fz_l < SWING_UNLOADED_N)
    return (phase == GAIT_SS) & (left | right)


def frames_by_cycle(bus_log: Path, can_ids) -> tuple[dict, int]:
    """{ID: {cycle: decoded signals}} of these IDs in a candump -L log, each
    frame under the cycle its counter carries (busload.log_frames), never
    under its place in the log; the first of two frames with one cycle
    stands (a duplicate, or a frame the fault layer replayed). Also the
    number of frames that failed to decode: counted, not taken."""
    from ..bus.busload import log_frames
    out = {i: {} for i in can_ids}
    undecodable = 0
    for fr in log_frames(bus_log, {}):
        if fr.can_id not in out or fr.cycle is None or fr.cycle in out[fr.can_id]:
            continue
        try:
            out[fr.can_id][fr.cycle] = protocol.decode(fr.can_id, fr.data)
        except Exception:          # cantools raises its own errors for short or odd frames
            undecodable += 1
    return out, undecodable


def cycles(bus_log: Path) -> dict:
    """Per control cycle, from the first FW_STATUS's cycle to the last cycle
    that has every frame's ID: FW_STATUS's sensed ZMP (NaN where invalid or
    missing), support, gait phase and compensator flag (0 where missing),
    and both feet's measured vertical force (NaN where missing). "rows"
    holds the FW_STATUS of each cycle, None where the record lacks it."""
    import numpy as np
    ids = (FW_STATUS_ID, *FOOT_FT_IDS.values())
    by_id, undecodable = frames_by_cycle(bus_log, ids)
    status = by_id[FW_STATUS_ID]
    if not status:
        return {"zmp_rel_m": np.zeros(0), "support": np.zeros(0, int), "phase": np.zeros(0, int),
                "comp_active": np.zeros(0, int), "fz_l": np.zeros(0), "fz_r": np.zeros(0), "rows": [],
                "undecodable": undecodable}
    first = min(status)
    last = min(max(by_id[i], default=first - 1) for i in ids)
    span = range(first, last + 1)
    rows = [status.get(k) for k in span]

    def signal(name, default, dtype):
        return np.array([r[name] if r is not None else default for r in rows], dtype=dtype)
    fz = {side: np.array([by_id[i][k][f"fz_{side}"] if k in by_id[i] else np.nan for k in span], dtype=float)
          for side, i in FOOT_FT_IDS.items()}
    return {"zmp_rel_m": np.array([r["st_zmp_rel_x"] if r is not None and r["st_zmp_valid"] else np.nan
                                   for r in rows], dtype=float),
            "support": signal("st_support", 0, int), "phase": signal("st_gait_phase", 0, int),
            "comp_active": signal("st_comp_active", 0, int),
            "fz_l": fz["l"], "fz_r": fz["r"], "rows": rows, "undecodable": undecodable}


def ankle_xz(truth, side: str, foot: Foot):
    """A foot's ankle (x, z) from its CoM in truth.csv: half the ankle height
    up the foot, and back from the middle of the sole by the foot's own offset."""
    import numpy as np
    th = truth[f"foot_{side}_pitch"]
    back_m = 0.5 * (foot.toe_m - foot.heel_m)
    return (truth[f"foot_{side}_x"] - back_m * np.cos(th) + ANKLE_ABOVE_FOOT_COM_M * np.sin(th),
            truth[f"foot_{side}_z"] + back_m * np.sin(th) + ANKLE_ABOVE_FOOT_COM_M * np.cos(th))


def true_zmp_rel_m(truth, support, foot: Foot | None = None):
    """The plant's true ZMP relative to the supporting ankle (support 1
    left, 2 right; NaN otherwise), from truth.csv rows aligned with the
    cycles (row k is the state after period k, as FW_STATUS k is)."""
    import numpy as np
    f = foot or FEET[DEFAULT_FOOT]
    n = min(len(truth), len(support))
    rel = np.full(len(support), np.nan)
    for code, side in ((1, "l"), (2, "r")):
        ankle = ankle_xz(truth, side, f)[0][:n]
        sel = support[:n] == code
        rel[:n][sel] = (truth["zmp_x_true"][:n] - ankle)[sel]
    return rel


def zmp_from_bus_log(bus_log: Path, until_s: float | None = None, truth=None,
                     foot: Foot | None = None) -> ZmpFigures:
    """The summary's ZMP figures over single support proper, up to a fall;
    the true ZMP's too where truth.csv is given. The band is the foot's."""
    import numpy as np
    band = foot or FEET[DEFAULT_FOOT]
    c = cycles(bus_log)
    n = len(c["rows"])
    if until_s is not None:
        n = min(n, int(round(until_s / CYCLE_S)))   # after a fall: not walking any more
    ss = single_support(c["support"], c["phase"], c["fz_l"], c["fz_r"])[:n]
    sensed = c["zmp_rel_m"][:n][ss]
    rel = sensed[~np.isnan(sensed)]
    true_rel = None
    if truth is not None:
        t = true_zmp_rel_m(truth, c["support"][:n], band)[ss]
        true_rel = t[~np.isnan(t)]

    def extreme(v, f):
        return round(float(f(v)), 4) if v is not None and len(v) else None
    return ZmpFigures(
        zmp_max_m=extreme(rel, np.max), zmp_min_m=extreme(rel, np.min),
        zmp_true_max_m=extreme(true_rel, np.max), zmp_true_min_m=extreme(true_rel, np.min),
        time_outside_boundary_s=round(int(np.sum((rel > band.boundary_m) | (rel < band.rear_m))) * CYCLE_S, 3),
        single_support_s=round(int(np.sum(ss)) * CYCLE_S, 3),
        zmp_undefined_s=round(int(np.sum(np.isnan(sensed))) * CYCLE_S, 3),
        cycles=sum(r is not None for r in c["rows"]),
        compensation_active_s=round(int(np.sum(c["comp_active"][:n])) * CYCLE_S, 3),
        undecodable=c["undecodable"],
    )
