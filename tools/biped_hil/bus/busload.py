"""Bus load of the 1 kHz cycle: from the DBC schedule and from a recorded
candump log.

Worst-case frame lengths count every stuff bit that can occur. A classic
11-bit frame of n bytes takes 8n + 47 bits plus up to floor((34 + 8n - 1)/4)
stuff bits (111 + 24 = 135 bits for 8 bytes). A CAN FD frame with bit-rate
switch is timed in two phases:
  arbitration rate: SOF, 11-bit ID, RRS, IDE, FDF, res, BRS (17 bits, up to 4
    dynamic stuff bits) and CRC delimiter, ACK slot, ACK delimiter, EOF (7),
    intermission (3): 34 bits at worst;
  data rate: ESI, DLC (5 bits), the payload, up to floor((5 + 8n - 1)/4)
    dynamic stuff bits, the stuff count with its parity and fixed stuff bit
    (5), the CRC (17 bits up to 16 bytes, 21 above) and its fixed stuff
    bits (one per 4 bits).
"""
import math
from dataclasses import dataclass

import numpy as np

from . import candump
from .protocol import CYCLE_S, SYNC_ID, cyclic_ids, database

BUDGET_PCT = 70.0
# A 29-bit ID's arbitration: the 18-bit extension, SRR and IDE, and their
# worst-case stuff bits, at the arbitration rate (classic and CAN FD alike).
EXTENDED_ID_BITS = 20 + 5
FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)


def fd_dlc_bytes(n: int) -> int:
    """Payload bytes on the wire for n data bytes (FD pads to a DLC size)."""
    for size in FD_LENGTHS:
        if size >= n:
            return size
    raise ValueError(f"CAN FD payload of {n} bytes exceeds 64")


def classic_frame_bits(n: int) -> int:
    return 8 * n + 47 + (34 + 8 * n - 1) // 4


def fd_frame_bits(n: int) -> tuple[int, int]:
    """(arbitration-rate bits, data-rate bits), worst case, BRS on."""
    n = fd_dlc_bytes(n)
    crc_bits = 17 if n <= 16 else 21
    data = 5 + 8 * n + (5 + 8 * n - 1) // 4 + 5 + crc_bits + math.ceil(crc_bits / 4)
    return 34, data


@dataclass
class BusConfig:
    nominal_bps: int
    data_bps: int

    @classmethod
    def from_dbc(cls):
        attrs = database().dbc.attributes
        return cls(int(attrs["Baudrate"].value), int(attrs["BaudrateCANFD"].value))

    def frame_time_s(self, n: int, fd: bool = True) -> float:
        if not fd:
            return classic_frame_bits(n) / self.nominal_bps
        arb, data = fd_frame_bits(n)
        return arb / self.nominal_bps + data / self.data_bps


@dataclass
class ScheduleRow:
    name: str
    frame_id: int
    length: int
    period_ms: int
    frame_us: float
    load_pct: float


def worst_cycle_pct(bus: BusConfig | None = None) -> float:
    """Load of the worst cycle: every cyclic frame once, and the largest
    sporadic one. A cycle carries one sporadic frame at most: the harness
    has one request out at a time (FW_CMD, PARAM_GET or PARAM_SET), and the
    node answers a parameter request in the cycle after it (PARAM_VALUE)."""
    bus = bus or BusConfig.from_dbc()
    times = [(m.cycle_time == 1, bus.frame_time_s(m.length, m.is_fd)) for m in database().messages]
    cyclic = sum(t for is_cyclic, t in times if is_cyclic)
    return 100.0 * (cyclic + max((t for is_cyclic, t in times if not is_cyclic), default=0.0)) / CYCLE_S


def schedule_load(bus: BusConfig | None = None) -> tuple[list[ScheduleRow], float]:
    """Per-frame load of the DBC schedule (GenMsgCycleTime) and the total."""
    bus = bus or BusConfig.from_dbc()
    rows = []
    for msg in database().messages:
        period_ms = msg.cycle_time or 1
        t = bus.frame_time_s(msg.length, msg.is_fd)
        rows.append(ScheduleRow(msg.name, msg.frame_id, msg.length, period_ms, t * 1e6,
                                100.0 * t / (period_ms * 1e-3)))
    return rows, sum(r.load_pct for r in rows)


@dataclass
class LogLoad:
    cycles: int
    frames: int
    max_pct: float
    mean_pct: float
    bad_lines: int


def frame_times_s(rec: candump.Record, bus: BusConfig) -> "object":
    """Each frame's worst-case time on the bus, s."""
    key = 2 * rec.length + rec.fd                  # one entry a (length, FD) pair
    kinds, which = np.unique(key, return_inverse=True)
    times = np.array([bus.frame_time_s(int(k) // 2, bool(k % 2)) for k in kinds], dtype=float)
    extended = (rec.can_id & candump.EFF_FLAG) != 0
    return times[which] + extended * (EXTENDED_ID_BITS / bus.nominal_bps)


def log_load(log, bus: BusConfig | None = None) -> LogLoad:
    """Load per control cycle of a candump -L log (a path or a read
    candump.Record): frames by the cycle they carry; the frames before the
    first SYNC belong to no cycle."""
    rec = candump.as_record(log)
    bus = bus or BusConfig.from_dbc()
    sel = rec.has_cycle
    cycles, first, inverse = np.unique(rec.cycle[sel], return_index=True, return_inverse=True)
    per_cycle = np.bincount(inverse, weights=frame_times_s(rec, bus)[sel], minlength=len(cycles))
    # The mean summed in the order the cycles first appear, as a reader of the log meets them.
    pct = (100.0 * per_cycle / CYCLE_S)[np.argsort(first, kind="stable")].tolist()
    return LogLoad(len(pct), len(rec), max(pct, default=0.0), sum(pct) / len(pct) if pct else 0.0, rec.bad_lines)


@dataclass
class RecordCheck:
    cycles: int             # SYNC counters from the first to the last
    missing: int            # (cycle, cyclic frame) pairs with no frame carrying that cycle
    first_missing: str | None
    bad_lines: int          # lines that are no frame at all


def check_record(log) -> RecordCheck:
    """Every cyclic frame of the DBC's schedule, in every cycle from the first
    SYNC to the last, against the cycle counter it carries (not its place
    in the log): what the record lacks, and what it cannot even parse."""
    rec = candump.as_record(log)
    counted = rec.cyclic & rec.has_cycle
    syncs = rec.cycle[counted & (rec.can_id == SYNC_ID)]
    if not len(syncs):
        return RecordCheck(0, 0, None, rec.bad_lines)
    first, last = int(syncs.min()), int(syncs.max())
    span = np.arange(first, last + 1)
    missing, gaps = 0, []
    for can_id in sorted(cyclic_ids()):
        absent = ~np.isin(span, rec.cycle[counted & (rec.can_id == can_id)])
        missing += int(absent.sum())
        if absent.any():
            gaps.append((int(span[absent][0]), can_id))
    gap = min(gaps) if gaps else None
    return RecordCheck(len(span), missing, f"cycle {gap[0]}, ID 0x{gap[1]:03X}" if gap else None, rec.bad_lines)


def schedule_table_markdown() -> str:
    bus = BusConfig.from_dbc()
    rows, total = schedule_load(bus)
    out = [f"CAN FD, {bus.nominal_bps // 1000} kbit/s arbitration, {bus.data_bps // 1000} kbit/s data, "
           f"worst-case stuffing, {1 / CYCLE_S:.0f} Hz cycle",
           "",
           "| frame | ID | bytes | period ms | arb bits | data bits | frame us | load % |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        arb, data = fd_frame_bits(r.length)
        out.append(f"| {r.name} | 0x{r.frame_id:03X} | {r.length} | {r.period_ms} | {arb} | {data} "
                   f"| {r.frame_us:.1f} | {r.load_pct:.2f} |")
    out.append(f"| **average** | | | | | | | **{total:.1f}** |")
    out.append(f"| **worst cycle** (every cyclic frame and one sporadic one) | | | | | | | "
               f"**{worst_cycle_pct(bus):.1f}** "
               f"(budget {BUDGET_PCT:.0f}) |")
    return "\n".join(out)
