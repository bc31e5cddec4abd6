"""The bus protocol on the Python side: the DBC through cantools, and the
E2E CRC-8 every frame carries in byte 0 (protocol/e2e.c is the C twin)."""
from functools import lru_cache

import cantools

from ..paths import DBC


@lru_cache(maxsize=1)
def database():
    return cantools.database.load_file(str(DBC))


# The control period: the SYNC's cycle time in the DBC, its one home.
CYCLE_S = database().get_message_by_name("SYNC").cycle_time / 1000.0
SYNC_ID = database().get_message_by_name("SYNC").frame_id


@lru_cache(maxsize=1)
def cyclic_ids() -> frozenset:
    """The schedule's frames of every cycle, SYNC among them."""
    return frozenset(m.frame_id for m in database().messages if m.cycle_time == 1)


def _crc8_update(crc: int, byte: int) -> int:
    crc ^= byte
    for _ in range(8):
        crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc


def e2e_crc8(can_id: int, payload: bytes) -> int:
    """SAE J1850 CRC-8 over the two ID bytes (low first) and payload[1:]."""
    crc = 0xFF
    crc = _crc8_update(crc, can_id & 0xFF)
    crc = _crc8_update(crc, (can_id >> 8) & 0xFF)
    for b in payload[1:]:
        crc = _crc8_update(crc, b)
    return crc ^ 0xFF


def seal(can_id: int, payload: bytes) -> bytes:
    data = bytearray(payload)
    data[0] = e2e_crc8(can_id, bytes(data))
    return bytes(data)


def encode(name: str, values: dict, strict: bool = True) -> tuple[int, bytes]:
    """Encodes a message by name with its CRC filled in; the CRC signal may
    be left out of `values`. strict=False lets a test build out-of-range
    payloads on purpose."""
    msg = database().get_message_by_name(name)
    full = {s.name: 0 for s in msg.signals}
    full.update(values)
    data = msg.encode(full, strict=strict)
    return msg.frame_id, seal(msg.frame_id, data)


def decode(can_id: int, data: bytes) -> dict:
    return database().decode_message(can_id, data, decode_choices=False)


def _raw_columns(sig, data):
    """A little-endian signal's raw values over a matrix of payloads."""
    import numpy as np
    first, last = sig.start // 8, (sig.start + sig.length - 1) // 8
    word = np.zeros(len(data), dtype=np.uint64)
    for k in range(first, last + 1):
        word |= data[:, k].astype(np.uint64) << np.uint64(8 * (k - first))
    raw = (word >> np.uint64(sig.start % 8)) & np.uint64((1 << sig.length) - 1)
    if sig.is_float:
        return raw.astype(np.uint32).view(np.float32).astype(np.float64)
    raw = raw.astype(np.int64)
    if sig.is_signed:
        raw = np.where(raw >= 1 << (sig.length - 1), raw - (1 << sig.length), raw)
    return raw


def decode_columns(can_id: int, data) -> tuple[dict, "object"]:
    """Every signal of a message over many frames at once: ({name: array},
    the frames that decode). `data` holds one frame a row, each at least the
    message's length; a multiplexed signal is NaN where its selector names
    another, and a frame whose selector names none does not decode (as
    cantools' decode_message refuses it). The values are cantools' own:
    raw times factor plus offset, in double."""
    import numpy as np
    msg = database().get_message_by_frame_id(can_id)
    raw = {s.name: _raw_columns(s, data) for s in msg.signals}
    ok = np.ones(len(data), dtype=bool)
    out = {}
    for s in msg.signals:
        conv = s.conversion
        scaled = raw[s.name] if (conv.scale == 1 and conv.offset == 0) else raw[s.name] * conv.scale + conv.offset
        if s.multiplexer_ids:
            here = np.isin(raw[s.multiplexer_signal], s.multiplexer_ids)
            scaled = np.where(here, scaled, np.nan)
        out[s.name] = scaled
    for s in msg.signals:
        if s.is_multiplexer:
            known = {i for t in msg.signals if t.multiplexer_signal == s.name for i in t.multiplexer_ids}
            ok &= np.isin(raw[s.name], sorted(known))
    return out, ok
