"""Gait figures of a session for summary.json (docs/summary.md).

Two sources, on purpose:
- steps and distance come from the plant's truth.csv, so that the judge of
  a walk does not take the controller's word for it;
- the sensed ZMP figures come from the controller's FW_STATUS frames in
  bus.log (relative to the supporting ankle, docs/summary.md), so they are
  what the firmware itself saw; the true ZMP beside them from truth.csv,
  over the same single-support cycles, judged by the feet's measured load.
"""
import io
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..bus import candump, protocol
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


# The columns of truth.csv the summary reads (parsing them is its cost).
SUMMARY_COLUMNS = ("t", "base_x", "fz_l", "fz_r", "foot_l_x", "foot_l_z", "foot_l_pitch",
                   "foot_r_x", "foot_r_z", "foot_r_pitch", "zmp_x_true")


class TruthReader:
    """truth.csv read in pieces of whole lines (as a session writes it), the
    header first; only `columns` parsed where given (parsing is the cost)."""

    def __init__(self, columns=None):
        self.columns, self.names, self.keep, self._parts = columns, None, None, []

    def feed(self, lines: bytes) -> None:
        if self.names is None:
            header, _, lines = lines.partition(b"\n")
            self.names = header.decode("ascii").strip().split(",")
            self.keep = [i for i, n in enumerate(self.names) if self.columns is None or n in self.columns]
        if lines.strip():
            self._parts.append(np.loadtxt(io.BytesIO(lines), delimiter=",", usecols=self.keep,
                                          ndmin=2).reshape(-1, len(self.keep)))

    def array(self):
        """A numpy structured array, one float field a column."""
        if self.names is None:
            raise ValueError("truth.csv has no header")
        data = np.concatenate(self._parts) if self._parts else np.zeros((0, len(self.keep)))
        return np.ascontiguousarray(data).view([(self.names[i], float) for i in self.keep]).reshape(-1)


def load_truth(truth: Path, columns=None):
    """truth.csv as a numpy structured array, one float field a column, the
    file read once; only `columns` (in the file's order) where given."""
    reader = TruthReader(columns)
    reader.feed(Path(truth).read_bytes())
    return reader.array()


def _touchdowns(fz, on_n: float, off_n: float) -> list[tuple[int, int]]:
    """(i, i_off) per touchdown: the row where the load rose above on_n,
    and the row where it had fallen below off_n before (a hysteresis
    from the ground: the first row below off_n lifts off, the first above
    on_n after it lands)."""
    fz = np.asarray(fz)
    below, above = fz < off_n, fz > on_n
    at = np.flatnonzero(below | above)
    rising = above[at]
    first = np.ones(len(at), dtype=bool)
    first[1:] = rising[1:] != rising[:-1]          # the first row of each run below or above
    at, rising = at[first], rising[first]
    if len(rising) and rising[0]:                  # on the ground already: nothing to land
        at = at[1:]
    n = len(at) // 2
    return list(zip(at[1:2 * n:2].tolist(), at[0:2 * n:2].tolist()))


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


def frames(log, can_id: int) -> list:
    """(data bytes) of every frame with this ID in a candump -L log, in its order."""
    rec = candump.as_record(log)
    return [rec.data(i) for i in np.flatnonzero(rec.can_id == can_id)]


def single_support(support, phase, fz_l, fz_r):
    """Where a ZMP is judged against the band: the gait in single support,
    one foot down by the firmware (st_support 1 left, 2 right), and the
    other foot's measured load below SWING_UNLOADED_N. Scalars or arrays."""
    left = (support == 1) & (fz_r < SWING_UNLOADED_N)
    right = (support == 2) & (fz_l < SWING_UNLOADED_N)
    return (phase == GAIT_SS) & (left | right)


@dataclass
class ByCycle:
    """One message's frames by the cycle each carries (candump.assign_cycles),
    never by its place in the log: the first frame of a cycle that decodes
    stands (a duplicate, or a frame the fault layer replayed, does not)."""
    cycle: "object"          # int64, sorted
    signals: dict            # name -> array over `cycle` (NaN: a multiplexed signal not sent)
    undecodable: int         # frames that failed to decode before their cycle had one that did


def by_cycle(log, can_id: int) -> ByCycle:
    rec = candump.as_record(log)
    width = protocol.database().get_message_by_frame_id(can_id).length
    at = np.flatnonzero((rec.can_id == can_id) & rec.has_cycle)
    long_enough = rec.length[at] >= width
    ok = np.zeros(len(at), dtype=bool)
    columns, decodes = protocol.decode_columns(can_id, rec.matrix(at[long_enough], width))
    ok[long_enough] = decodes
    cycles = rec.cycle[at]
    cycle, first = np.unique(cycles[ok], return_index=True)
    taken = np.flatnonzero(ok)[first]                 # positions in `at`, first decode per cycle
    # A failure counts unless a frame of its cycle decoded before it.
    first_ok = dict(zip(cycle.tolist(), taken.tolist()))
    failed = np.flatnonzero(~ok)
    undecodable = sum(1 for j, k in zip(failed.tolist(), cycles[failed].tolist()) if first_ok.get(k, j + 1) > j)
    rows = np.searchsorted(np.flatnonzero(long_enough), taken)
    return ByCycle(cycle, {name: col[rows] for name, col in columns.items()}, undecodable)


def statuses(log) -> dict:
    """Every FW_STATUS of a candump -L log, decoded: {signal: array}, one
    entry a control cycle in the order of the cycles they carry ("cycle")."""
    st = by_cycle(log, FW_STATUS_ID)
    return {"cycle": st.cycle, **st.signals}


def _over(by: ByCycle, span, fill=np.nan) -> dict:
    """Every signal over the cycles of span, `fill` where the record lacks the cycle."""
    k = np.searchsorted(span, by.cycle)
    inside = (k < len(span)) & (span[np.minimum(k, len(span) - 1)] == by.cycle) if len(span) else k < 0
    out = {}
    for name, values in by.signals.items():
        out[name] = np.full(len(span), fill, dtype=float)
        out[name][k[inside]] = values[inside]
    return out


def cycles(log) -> dict:
    """Per control cycle, from the first FW_STATUS's cycle to the last cycle
    that has every frame's ID: FW_STATUS's sensed ZMP (NaN where invalid or
    missing), support, gait phase and compensator flag (0 where missing),
    and both feet's measured vertical force (NaN where missing). "status"
    holds every FW_STATUS signal over the span (NaN where missing), and
    "present" the cycles whose FW_STATUS the record holds."""
    rec = candump.as_record(log)
    status = by_cycle(rec, FW_STATUS_ID)
    feet = {side: by_cycle(rec, i) for side, i in FOOT_FT_IDS.items()}
    undecodable = status.undecodable + sum(f.undecodable for f in feet.values())
    if not len(status.cycle):
        span = np.zeros(0, dtype=np.int64)
    else:
        last = min(int(by.cycle[-1]) if len(by.cycle) else int(status.cycle[0]) - 1 for by in (status, *feet.values()))
        span = np.arange(int(status.cycle[0]), last + 1)
    present = np.isin(span, status.cycle)
    st = _over(status, span)
    valid = present & (np.nan_to_num(st.get("st_zmp_valid", np.zeros(len(span)))) != 0)

    def flag(name):
        return np.nan_to_num(st[name], nan=0).astype(int) if len(span) else np.zeros(0, int)
    return {"zmp_rel_m": np.where(valid, st.get("st_zmp_rel_x", np.full(len(span), np.nan)), np.nan),
            "support": flag("st_support"), "phase": flag("st_gait_phase"), "comp_active": flag("st_comp_active"),
            "fz_l": _over(feet["l"], span)["fz_l"], "fz_r": _over(feet["r"], span)["fz_r"],
            "status": st, "present": present, "undecodable": undecodable}


def ankle_xz(truth, side: str, foot: Foot):
    """A foot's ankle (x, z) from its CoM in truth.csv: half the ankle height
    up the foot, and back from the middle of the sole by the foot's own offset."""
    th = truth[f"foot_{side}_pitch"]
    back_m = 0.5 * (foot.toe_m - foot.heel_m)
    return (truth[f"foot_{side}_x"] - back_m * np.cos(th) + ANKLE_ABOVE_FOOT_COM_M * np.sin(th),
            truth[f"foot_{side}_z"] + back_m * np.sin(th) + ANKLE_ABOVE_FOOT_COM_M * np.cos(th))


def true_zmp_rel_m(truth, support, foot: Foot | None = None):
    """The plant's true ZMP relative to the supporting ankle (support 1
    left, 2 right; NaN otherwise), from truth.csv rows aligned with the
    cycles (row k is the state after period k, as FW_STATUS k is)."""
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
    band = foot or FEET[DEFAULT_FOOT]
    c = cycles(bus_log)
    n = len(c["present"])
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
        cycles=int(np.sum(c["present"])),
        compensation_active_s=round(int(np.sum(c["comp_active"][:n])) * CYCLE_S, 3),
        undecodable=c["undecodable"],
    )
