"""A candump -L log, read once into arrays: the one reader of the bus's
records (bus.log, candump.log, a user's log).

Lines in the shape the plant writes, `(t) iface III#data` or
`(t) iface III##Fdata` with an 11-bit ID, are parsed in one pass over the
whole file. Any other non-blank line goes to python-can's candump reader
(CanutilsLogReader), which knows the rest of the format (29-bit IDs,
remote and error frames); what it refuses is a bad line, counted, never
taken. The frames keep the log's order, and each gets the cycle it
carries (`assign_cycles`).
"""
from __future__ import annotations

import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .protocol import SYNC_ID, cyclic_ids

_HEX = np.zeros(256, dtype=bool)
_HEX[np.frombuffer(b"0123456789abcdefABCDEF", dtype=np.uint8)] = True
_STAMP = np.zeros(256, dtype=bool)
_STAMP[np.frombuffer(b"0123456789.", dtype=np.uint8)] = True
_DIGIT = np.zeros(256, dtype=bool)
_DIGIT[np.frombuffer(b"0123456789", dtype=np.uint8)] = True
_SHAPE = re.compile(rb"\(([0-9]+\.?[0-9]*|\.[0-9]+)\) \S+ ([0-9A-Fa-f]{3})#(#[0-9])?((?:[0-9A-Fa-f]{2})*)\s*$")
# A 29-bit ID carries SocketCAN's extended-frame flag, as a socket gives it,
# so that it never reads as the 11-bit ID of the protocol's frames.
EFF_FLAG = 0x80000000
MAX_PAYLOAD = {False: 8, True: 64}     # bytes of a classic and of a CAN FD frame
_NIBBLE = np.zeros(256, dtype=np.int64)
for _i, _c in enumerate(b"0123456789abcdef"):
    _NIBBLE[_c] = _NIBBLE[ord(chr(_c).upper())] = _i


@dataclass
class Record:
    """The frames of a log in its order, one array entry a frame."""
    can_id: np.ndarray      # int64; a 29-bit ID with EFF_FLAG
    fd: np.ndarray          # bool: a CAN FD frame
    length: np.ndarray      # int64: payload bytes
    offset: np.ndarray      # int64: where its payload starts in `payload`
    payload: np.ndarray     # uint8: every frame's payload, back to back
    bad_lines: int          # lines that are no frame at all
    cycle: np.ndarray | None = None      # int64: the cycle a frame belongs to (valid where has_cycle)
    has_cycle: np.ndarray | None = None  # bool: False before the first SYNC
    cyclic: np.ndarray | None = None     # bool: a schedule frame counted by the cycle it carries

    def __len__(self) -> int:
        return len(self.can_id)

    def data(self, i: int) -> bytes:
        return self.payload[self.offset[i]:self.offset[i] + self.length[i]].tobytes()

    def frames(self):
        """(ID, data) of every frame, in the log's order."""
        return [(int(self.can_id[i]), self.data(i)) for i in range(len(self))]

    def byte(self, index: int) -> np.ndarray:
        """Payload byte `index` of every frame (0 where the frame is shorter)."""
        ok = self.length > index
        out = np.zeros(len(self), dtype=np.int64)
        out[ok] = self.payload[self.offset[ok] + index]
        return out

    def matrix(self, which: np.ndarray, width: int) -> np.ndarray:
        """The first `width` payload bytes of the frames `which` (each at
        least that long), one row a frame."""
        return self.payload[self.offset[which][:, None] + np.arange(width)[None, :]]


def _other_line(line: bytes):
    """python-can's word on a line outside the plant's shape: (ID, data, FD)
    of a frame, None for an error frame (not a frame of the protocol), or
    ValueError for no frame at all."""
    from can import CanutilsLogReader
    try:
        msg = next(iter(CanutilsLogReader(io.StringIO(line.decode("ascii")))))
    except (ValueError, IndexError, StopIteration, UnicodeDecodeError) as e:
        raise ValueError(str(e)) from None
    frame = line.split()[2].decode("ascii")
    hex_digits = frame.split("#", 1)[1][2 if msg.is_fd else 0:]
    if not msg.is_remote_frame and len(hex_digits) % 2:
        raise ValueError("a torn payload")
    if msg.is_error_frame:
        return None
    return msg.arbitration_id | (EFF_FLAG if msg.is_extended_id else 0), bytes(msg.data or b""), msg.is_fd


def _regions(n: int, spans) -> np.ndarray:
    """Per byte of n, the code of the span (code, start, end) it lies in, 0
    for none. The spans are disjoint and no two start (or end) at one byte."""
    marks = np.zeros(n + 1, dtype=np.int8)
    for code, lo, hi in spans:
        marks[lo] += code
        marks[hi] -= code
    return np.cumsum(marks[:-1], dtype=np.int8)


def _stamps_ok(stamps: np.ndarray, lengths: np.ndarray) -> bool:
    """Each timestamp (the bytes between the parentheses, back to back) a
    number as python-can reads it: digits, one point at most, one digit at least."""
    if not _STAMP[stamps].all():
        return False
    dots = np.add.reduceat((stamps == ord(".")).astype(np.int64), np.concatenate(([0], np.cumsum(lengths)[:-1])))
    return bool(((dots <= 1) & (lengths - dots >= 1)).all())


def _fast(text: bytes) -> Record | None:
    """The frames of a log whose every line is in the plant's shape, `(t)
    iface III#hex` or `(t) iface III##Fhex` with an 11-bit ID (blank lines
    aside), cut up with array operations; None for any other log."""
    a = np.frombuffer(text if text.endswith(b"\n") else text + b"\n", dtype=np.uint8)
    end = np.flatnonzero(a == 10)
    start = np.concatenate(([0], end[:-1] + 1))
    end = end - ((end > start) & (a[np.maximum(end - 1, 0)] == 13))
    start, end = start[end > start], end[end > start]
    sp = np.flatnonzero(a == 32)
    first = np.searchsorted(sp, start)
    if not len(start) or not (np.searchsorted(sp, end) - first == 2).all():
        return _record([], [], [], [], 0) if not len(start) else None
    s1, s2 = sp[first], sp[first + 1]
    tok = s2 + 1
    if not ((a[start] == ord("(")) & (s1 - 2 > start) & (a[s1 - 1] == ord(")")) & (s2 > s1 + 1)
            & (end - tok >= 4)).all() or not (a[tok + 3] == ord("#")).all():
        return None
    fd = (end - tok >= 6) & (a[np.minimum(tok + 4, len(a) - 1)] == ord("#"))
    data = tok + np.where(fd, 6, 4)
    if ((end - data) % 2).any() or ((end - data) // 2 > np.where(fd, MAX_PAYLOAD[True], MAX_PAYLOAD[False])).any():
        return None
    code = _regions(len(a), [(1, start + 1, s1 - 1), (2, tok, tok + 3), (3, tok[fd] + 5, tok[fd] + 6), (4, data, end)])
    if not _stamps_ok(a[code == 1], s1 - 2 - start) or not _DIGIT[a[code == 3]].all() \
            or not _HEX[a[(code == 2) | (code == 4)]].all():
        return None
    ids = (_NIBBLE[a[tok]] << 8) | (_NIBBLE[a[tok + 1]] << 4) | _NIBBLE[a[tok + 2]]
    payload = np.frombuffer(bytes.fromhex(a[code == 4].tobytes().decode("ascii")), dtype=np.uint8)
    return _record(ids, fd, (end - data) // 2, payload, 0)


def _by_line(text: bytes) -> Record:
    """Any log, a line at a time: the plant's shape by pattern, the rest through python-can."""
    frames, bad = [], 0
    for line in text.splitlines():
        m = _SHAPE.match(line)
        if m:
            frame = (int(m.group(2), 16), bytes.fromhex(m.group(4).decode("ascii")), m.group(3) is not None)
        elif not line.strip():
            continue
        else:
            try:
                frame = _other_line(line)
            except ValueError:
                bad += 1
                continue
        if frame is not None and len(frame[1]) > MAX_PAYLOAD[frame[2]]:
            bad += 1               # longer than its kind of frame can carry
        elif frame is not None:
            frames.append(frame)
    payload = np.frombuffer(b"".join(f[1] for f in frames), dtype=np.uint8)
    return _record([f[0] for f in frames], [f[2] for f in frames], [len(f[1]) for f in frames], payload, bad)


def _parse(text: bytes) -> Record:
    fast = _fast(text)
    return fast if fast is not None else _by_line(text)


def _record(ids, fd, length, payload, bad: int) -> Record:
    offset = np.zeros(len(length), dtype=np.int64)
    if len(length) > 1:
        offset[1:] = np.cumsum(length)[:-1]
    return Record(can_id=np.asarray(ids, dtype=np.int64), fd=np.asarray(fd, dtype=bool),
                  length=np.asarray(length, dtype=np.int64), offset=offset,
                  payload=np.asarray(payload, dtype=np.uint8), bad_lines=bad)


def assign_cycles(rec: Record, sync_id: int = SYNC_ID) -> Record:
    """Each frame's cycle: the one it carries, never its place in the log.

    SYNC carries its 32-bit cycle in bytes 1-4, the schedule's cyclic frames
    the cycle's low byte in byte 1; such a frame belongs to the cycle
    nearest the latest SYNC with that low byte (it may trail its SYNC, or
    lead it where the recorder lost that SYNC: on an SMP kernel a recorder
    can see one sender's frame after another's later ones). Frames without
    a cycle (commands, foreign IDs) go to the cycle of the latest SYNC."""
    is_sync = (rec.can_id == sync_id) & (rec.length >= 5)
    counted = is_sync | (np.isin(rec.can_id, list(cyclic_ids() - {sync_id})) & (rec.length >= 2))
    sync_at = np.flatnonzero(is_sync)
    sync_cycle = sum(rec.byte(1 + k)[sync_at] << (8 * k) for k in range(4))
    k = np.searchsorted(sync_at, np.arange(len(rec)), side="right") - 1
    rec.has_cycle = k >= 0
    latest = np.where(rec.has_cycle, sync_cycle[np.maximum(k, 0)] if len(sync_at) else 0, 0)
    lead = latest + ((rec.byte(1) - latest + 128) & 0xFF) - 128
    rec.cycle = np.where(counted & ~is_sync, lead, latest)
    rec.cyclic = counted
    return rec


def read(path: Path | str, sync_id: int = SYNC_ID) -> Record:
    """A candump -L log's frames, each with its cycle."""
    return assign_cycles(_parse(Path(path).read_bytes()), sync_id)


class Reader:
    """A log read in pieces of whole lines (as a session writes it): the
    same Record as `read` of the whole file."""

    def __init__(self):
        self._parts: list[Record] = []

    def feed(self, lines: bytes) -> None:
        self._parts.append(_parse(lines))

    def record(self, sync_id: int = SYNC_ID) -> Record:
        parts = self._parts or [_parse(b"")]
        payload = np.concatenate([p.payload for p in parts])
        joined = _record(np.concatenate([p.can_id for p in parts]), np.concatenate([p.fd for p in parts]),
                         np.concatenate([p.length for p in parts]), payload, sum(p.bad_lines for p in parts))
        return assign_cycles(joined, sync_id)


def as_record(log) -> Record:
    """A Record as it is, or the log at this path read."""
    return log if isinstance(log, Record) else read(log)
