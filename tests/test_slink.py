"""slink, the CAN FD frame link over a UART between the emulated MCU and
the host bridge (protocol/slink.h), through build/libfwapp.so, against the
harness's Python slink (biped_hil.mcu.m4) written from the format:
0x7E-delimited, 0x7D escapes, CRC-16/CCITT-FALSE (binascii.crc_hqx with
0xFFFF), each side decoding the other's frames. Torn,
corrupt, overlong and malformed frames are dropped and counted, never
delivered."""
import binascii
import ctypes
import random

import pytest

from biped_hil.mcu import m4
from bindings.fwapp import lib

FD_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
MAX_ENCODED = 2 + 2 * (2 + 1 + 64 + 2)


class Frame(ctypes.Structure):
    _fields_ = [("id", ctypes.c_uint32), ("len", ctypes.c_uint8), ("data", ctypes.c_uint8 * 64)]


class Decoder(ctypes.Structure):
    _fields_ = [("buf", ctypes.c_uint8 * (2 + 1 + 64 + 2)), ("n", ctypes.c_size_t), ("escaped", ctypes.c_int),
                ("overflow", ctypes.c_int), ("frames", ctypes.c_uint32), ("bad_crc", ctypes.c_uint32),
                ("bad_length", ctypes.c_uint32), ("bad_id", ctypes.c_uint32), ("overruns", ctypes.c_uint32)]


def _lib():
    lib_ = lib()
    lib_.slink_encode.restype = ctypes.c_size_t
    lib_.slink_crc16.restype = ctypes.c_uint16
    return lib_


# The reference encoder is the harness's own (biped_hil.mcu.m4, which drives
# the emulated MCU's link), written from the format: one Python slink,
# checked here against the C one both ways.
reference_encode = m4.encode


def encode(can_id: int, data: bytes) -> bytes:
    f = Frame(can_id, len(data))
    ctypes.memmove(f.data, data, len(data))
    out = (ctypes.c_uint8 * MAX_ENCODED)()
    n = _lib().slink_encode(ctypes.byref(f), out, MAX_ENCODED)
    return bytes(out[:n])


class Rx:
    def __init__(self):
        self.d = Decoder()
        _lib().slink_decoder_init(ctypes.byref(self.d))

    def feed(self, stream: bytes) -> list[tuple[int, bytes]]:
        got, f = [], Frame()
        for b in stream:
            if _lib().slink_decode_byte(ctypes.byref(self.d), ctypes.c_uint8(b), ctypes.byref(f)):
                got.append((f.id, bytes(f.data[:f.len])))
        return got


def test_the_crc_is_ccitt_false():
    assert _lib().slink_crc16(b"123456789", 9) == 0x29B1 == binascii.crc_hqx(b"123456789", 0xFFFF)


@pytest.mark.parametrize("length", FD_LENGTHS)
def test_every_fd_length_encodes_as_the_reference_and_comes_back(length):
    rng = random.Random(length)
    for _ in range(50):
        can_id = rng.randrange(0x800)
        # Flag and escape bytes on purpose, beside random ones.
        data = bytes(rng.choice((0x7E, 0x7D, rng.randrange(256))) for _ in range(length))
        wire = encode(can_id, data)
        assert wire == reference_encode(can_id, data)
        assert Rx().feed(wire) == [(can_id, data)]


@pytest.mark.parametrize("can_id,length", [(0x800, 8), (0xFFFF, 0), (0x100, 9), (0x100, 65), (0x100, 13)])
def test_a_frame_no_bus_carries_is_not_encoded(can_id, length):
    f = Frame(can_id, length)
    out = (ctypes.c_uint8 * MAX_ENCODED)()
    assert _lib().slink_encode(ctypes.byref(f), out, MAX_ENCODED) == 0


def test_a_corrupt_byte_is_dropped_and_counted_and_the_next_frame_arrives():
    good = reference_encode(0x123, bytes(range(8)))
    bad = bytearray(good)
    bad[5] ^= 0x01
    rx = Rx()
    assert rx.feed(bytes(bad) + good) == [(0x123, bytes(range(8)))]
    assert (rx.d.bad_crc, rx.d.frames) == (1, 1)


def test_a_torn_frame_is_dropped_and_the_link_resynchronises():
    a = reference_encode(0x080, b"\x01\x02\x03\x04\x05")
    b = reference_encode(0x201, bytes(range(16)))
    rx = Rx()
    # Started mid-frame, then a frame cut short by the next one's flag.
    got = rx.feed(a[4:] + b[:9] + b)
    assert got == [(0x201, bytes(range(16)))]
    assert rx.d.bad_length == 2 and rx.d.frames == 1


def test_a_stream_without_flags_overruns_and_is_counted_once():
    rx = Rx()
    assert rx.feed(b"\x7e" + bytes(500) + b"\x7e") == []
    assert rx.d.overruns == 1 and rx.d.frames == 0


@pytest.mark.parametrize("body", [
    bytes([0x00, 0x01, 8]) + bytes(4),            # the length says 8, 4 bytes follow
    bytes([0x00, 0x01, 9]) + bytes(9),            # 9 bytes is no CAN FD length
    bytes([0x00, 0x08, 0]),                        # an identifier beyond 11 bits, with a good CRC below
])
def test_malformed_frames_are_dropped(body):
    crc = binascii.crc_hqx(body, 0xFFFF)
    wire = b"\x7e" + body + bytes([crc & 0xFF, crc >> 8]) + b"\x7e"
    rx = Rx()
    assert rx.feed(wire) == []
    assert rx.d.bad_length + rx.d.bad_id + rx.d.bad_crc == 1


def test_back_to_back_flags_are_one_boundary():
    a = reference_encode(0x080, b"\x00")
    rx = Rx()
    assert rx.feed(b"\x7e\x7e\x7e" + a + a) == [(0x080, b"\x00")] * 2
    assert rx.d.bad_length == 0


def test_the_harness_decoder_reads_the_c_encoder_and_drops_what_it_drops():
    rng = random.Random(3)
    frames = [(rng.randrange(0x800), bytes(rng.choice((0x7E, 0x7D, rng.randrange(256))) for _ in range(n)))
              for n in FD_LENGTHS]
    stream = b"".join(encode(i, d) for i, d in frames)
    bad = bytearray(encode(0x124, bytes(range(8))))
    bad[5] ^= 0x01
    rx = m4.Decoder()
    # Byte by byte and in one piece, a corrupt frame in the middle.
    got = [f for b in stream[:40] for f in rx.feed(bytes([b]))] + rx.feed(stream[40:] + bytes(bad))
    assert got == frames and rx.dropped == 1
