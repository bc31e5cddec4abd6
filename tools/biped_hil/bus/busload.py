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
import re
from dataclasses import dataclass

from .protocol import CYCLE_S, database

BUDGET_PCT = 70.0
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


_LOG_LINE = re.compile(r"^\((?P<t>[\d.]+)\)\s+(?P<iface>\S+)\s+(?P<id>[0-9A-Fa-f]+)#(?P<fd>#[0-9A-Fa-f])?(?P<data>[0-9A-Fa-f]*)\s*$")


@dataclass
class LogLoad:
    cycles: int
    frames: int
    max_pct: float
    mean_pct: float
    bad_lines: int


@dataclass
class LogFrame:
    can_id: int
    data: bytes
    fd: bool
    cycle: int | None       # the cycle it belongs to; None before the first SYNC
    cyclic: bool            # one of the schedule's 1 ms frames (SYNC included)


def log_frames(path, counts: dict, sync_id: int = 0x080):
    """The frames of a candump -L log, each with the cycle it carries.

    A frame belongs to the cycle whose number it carries: SYNC its 32-bit
    cycle, the cyclic frames the cycle's low byte in byte 1. The log's
    order alone is not enough: on an SMP kernel a recorder can see one
    sender's frame after another sender's later ones (a feedback frame
    behind the next SYNC), and in lockstep the timestamps are not bus
    time either. Frames without a cycle (the harness command, foreign IDs)
    go to the cycle of the last SYNC. counts["bad"] counts the lines that
    are no frame at all."""
    cyclic = {m.frame_id for m in database().messages if m.cycle_time == 1}
    latest = None
    counts.setdefault("bad", 0)
    with open(path) as f:
        for line in f:
            m = _LOG_LINE.match(line)
            if not m:
                counts["bad"] += line.strip() != ""
                continue
            can_id, data = int(m.group("id"), 16), bytes.fromhex(m.group("data"))
            is_sync = can_id == sync_id and len(data) >= 5
            counted = is_sync or (can_id in cyclic and can_id != sync_id and len(data) >= 2)
            if is_sync:
                latest = int.from_bytes(data[1:5], "little")
                cycle = latest
            elif latest is None:
                cycle = None
            elif counted:
                # The cycle nearest the latest SYNC with this low byte: a
                # frame may trail its SYNC, or lead it when the recorder lost
                # that SYNC.
                cycle = latest + ((data[1] - latest + 128) & 0xFF) - 128
            else:
                cycle = latest
            yield LogFrame(can_id, data, m.group("fd") is not None, cycle, counted)


def log_load(path, sync_id: int = 0x080, bus: BusConfig | None = None) -> LogLoad:
    """Load per control cycle of a candump -L log (frames by the cycle they carry)."""
    bus = bus or BusConfig.from_dbc()
    per_cycle: dict[int, float] = {}
    counts: dict = {}
    frames = 0
    for fr in log_frames(path, counts, sync_id):
        frames += 1
        if fr.cycle is not None:   # before the first SYNC: not part of any cycle
            per_cycle[fr.cycle] = per_cycle.get(fr.cycle, 0.0) + bus.frame_time_s(len(fr.data), fr.fd)
    pct = [100.0 * x / CYCLE_S for x in per_cycle.values()]
    return LogLoad(len(pct), frames, max(pct, default=0.0), sum(pct) / len(pct) if pct else 0.0, counts["bad"])


@dataclass
class RecordCheck:
    cycles: int             # SYNC counters from the first to the last
    missing: int            # (cycle, cyclic frame) pairs with no frame carrying that cycle
    first_missing: str | None
    bad_lines: int          # lines that are no frame at all


def check_record(path, sync_id: int = 0x080) -> RecordCheck:
    """Every cyclic frame of the DBC's schedule, in every cycle from the first
    SYNC to the last, against the cycle counter it carries (not its place
    in the log): what the record lacks, and what it cannot even parse."""
    cyclic = sorted(m.frame_id for m in database().messages if m.cycle_time == 1)
    counts: dict = {}
    seen = {(fr.cycle, fr.can_id) for fr in log_frames(path, counts, sync_id) if fr.cycle is not None and fr.cyclic}
    syncs = [k for k, i in seen if i == sync_id]
    if not syncs:
        return RecordCheck(0, 0, None, counts["bad"])
    first, last = min(syncs), max(syncs)
    gaps = [(k, i) for k in range(first, last + 1) for i in cyclic if (k, i) not in seen]
    return RecordCheck(last - first + 1, len(gaps),
                       f"cycle {gaps[0][0]}, ID 0x{gaps[0][1]:03X}" if gaps else None, counts["bad"])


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
