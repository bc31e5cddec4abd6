"""What a test sees of the bus: the frames in their order, each with the
cycle of the SYNC before it, decoded only when asked.

A FrameLog is fed by a live reader on the session's interface (SocketCAN)
or by the plant's bus.log at once (in-process); a test's waits read it
the same way in both, by cycles, never by wall time."""
from __future__ import annotations

import collections
import socket
import threading
import time
from dataclasses import dataclass

import can

from ..bus import protocol

# The reader's socket queue: a test busy elsewhere must not make it drop frames.
RCVBUF_BYTES = 8 << 20
SO_RCVBUFFORCE = getattr(socket, "SO_RCVBUFFORCE", 33)
RECENT_FRAMES = 20          # what a failure report shows
PENDING_MAX = 2_000_000     # frames kept for a wait that has not come yet


class Signals(dict):
    """A frame's decoded signals; `.cycle` is the cycle it came in, `.name`
    its message, `.can_id` and `.data` the frame as it was."""
    cycle: int | None = None
    name: str = ""
    can_id: int = 0
    data: bytes = b""


@dataclass(frozen=True)
class Frame:
    cycle: int | None       # the last SYNC's cycle before it (None before the first)
    can_id: int
    data: bytes

    @property
    def name(self) -> str | None:
        try:
            return protocol.database().get_message_by_frame_id(self.can_id).name
        except KeyError:
            return None

    def decode(self) -> Signals:
        out = Signals(protocol.decode(self.can_id, self.data))
        out.cycle, out.name, out.can_id, out.data = self.cycle, self.name or "", self.can_id, self.data
        return out

    def describe(self) -> str:
        """One line a person reads: cycle, ID, message and its signals."""
        head = f"cycle {self.cycle if self.cycle is not None else '-':>7}  0x{self.can_id:03X} {self.name or '?':<11}"
        try:
            sig = " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in self.decode().items())
        except Exception as e:          # an injected bad frame is worth seeing as it is
            sig = f"undecodable ({type(e).__name__}): {self.data.hex()}"
        return f"{head} {sig}"


def _signal_reader(message: str, signal: str):
    """A function that reads one unsigned little-endian signal from a payload."""
    sig = protocol.database().get_message_by_name(message).get_signal_by_name(signal)
    first, nbytes = sig.start // 8, (sig.start % 8 + sig.length + 7) // 8
    mask = (1 << sig.length) - 1
    return lambda data: (int.from_bytes(data[first:first + nbytes], "little") >> (sig.start % 8)) & mask


sync_cycle = _signal_reader("SYNC", "sync_cycle")     # a SYNC payload's cycle
STATUS_ID = protocol.database().get_message_by_name("FW_STATUS").frame_id
_DIAG_SEL = _signal_reader("FW_STATUS", "st_diag_sel")


def diag_names() -> dict[int, str]:
    """FW_STATUS's multiplexed counters: selector -> name (dg_ dropped)."""
    msg = protocol.database().get_message_by_name("FW_STATUS")
    return {s.multiplexer_ids[0]: s.name.removeprefix("dg_") for s in msg.signals if s.multiplexer_ids}


class FrameLog:
    """Frames in arrival order: the recent ones, the latest of each ID and of
    each status counter, and those a wait has still to read (`pending`)."""

    def __init__(self):
        self.cond = threading.Condition()
        self.recent = collections.deque(maxlen=RECENT_FRAMES)
        self.pending = collections.deque(maxlen=PENDING_MAX)
        self.latest: dict[int, Frame] = {}
        self.by_selector: dict[int, Frame] = {}
        self.cycle: int | None = None
        self.frames_seen = 0
        self.ended = False          # no more frames will come
        self.horizon = 0.0          # frames the kernel stamped before this are history to a wait

    def add(self, can_id: int, data: bytes, stamp: float | None = None) -> None:
        with self.cond:
            if can_id == protocol.SYNC_ID and len(data) >= 5:
                self.cycle = sync_cycle(data)
            f = Frame(self.cycle, can_id, bytes(data))
            self.recent.append(f)
            if stamp is None or stamp >= self.horizon:
                self.pending.append(f)
            self.latest[can_id] = f
            if can_id == STATUS_ID and len(data) >= 14:
                self.by_selector[_DIAG_SEL(data)] = f
            self.frames_seen += 1
            self.cond.notify_all()

    def end(self) -> None:
        with self.cond:
            self.ended = True
            self.cond.notify_all()

    def skip_to_now(self) -> None:
        """What came before now is history: a wait after this reads later
        frames. By the kernel's receive stamps, so a reader that is behind
        still puts each frame on the right side of now."""
        with self.cond:
            self.horizon = time.time()
            self.pending.clear()

    def next_frame(self, stall_s: float, alive=None) -> Frame | None:
        """The next frame a wait reads; None once the log has ended, a second
        after alive() turned false, or when no frame came for stall_s of wall time."""
        with self.cond:
            deadline, grace = time.monotonic() + stall_s, None
            while not self.pending:
                now = time.monotonic()
                if alive is not None and grace is None and not alive():
                    grace = now + 1.0          # the frames still on their way
                if self.ended or now >= deadline or (grace is not None and now >= grace):
                    return None
                self.cond.wait(0.2)
            return self.pending.popleft()


class BusReader:
    """A thread that copies every frame on an interface into a FrameLog,
    on its own python-can socket (the test's `.bus` is another)."""

    def __init__(self, iface: str, log: FrameLog):
        self.log = log
        self.bus = can.Bus(interface="socketcan", channel=iface, fd=True)
        try:
            self.bus.socket.setsockopt(socket.SOL_SOCKET, SO_RCVBUFFORCE, RCVBUF_BYTES)
        except (OSError, AttributeError):
            pass                        # not root: the default queue
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, name=f"biped-hil reader {iface}", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        try:
            while True:
                msg = self.bus.recv(timeout=0.2)
                if msg is None:
                    if self._stop.is_set():
                        break
                elif not msg.is_error_frame:
                    self.log.add(msg.arbitration_id, bytes(msg.data), msg.timestamp)
        finally:
            self.log.end()

    def close(self, drain_s: float = 30.0) -> None:
        """Stops once the socket's queue is empty (the session's last frames
        read), closes the socket."""
        self._stop.set()
        self.thread.join(timeout=drain_s)
        self.bus.shutdown()


def feed_record(log: FrameLog, path) -> None:
    """A whole bus.log into the log (an in-process session's frames)."""
    from ..bus import candump
    rec = candump.read(path)
    for can_id, data in rec.frames():
        log.add(can_id, data)
    log.end()
