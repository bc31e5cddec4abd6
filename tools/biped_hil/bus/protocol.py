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
