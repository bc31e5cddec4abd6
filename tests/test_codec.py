"""The generated C codec (build/codec-check) and cantools give the same bytes
for the same physical values across each signal's range, edges included,
and decode to the same values; the C and Python E2E CRCs agree."""
import random
import subprocess

import pytest

from biped_hil.bus import protocol

from conftest import ROOT


@pytest.fixture(scope="module")
def codec(built):
    proc = subprocess.Popen([str(ROOT / "build" / "codec-check")], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)

    def ask(line: str) -> str:
        proc.stdin.write(line + "\n")
        proc.stdin.flush()
        return proc.stdout.readline().strip()
    yield ask
    proc.stdin.close()
    proc.wait()


def signal_values(sig, rng, n_random=20):
    """Edges, one LSB inside them, zero where in range, and random values.
    Random doubles never land exactly on half an LSB, where Python rounds
    half to even and C's round() half away from zero (docs/protocol.md)."""
    lo, hi = float(sig.minimum), float(sig.maximum)
    lsb = float(sig.scale)
    vals = [lo, hi, min(lo + lsb, hi), max(hi - lsb, lo)]
    if lo <= 0.0 <= hi:
        vals.append(0.0)
    vals += [rng.uniform(lo, hi) for _ in range(n_random)]
    return vals


def mux_cases(msg):
    """(selector values, signals encoded for it) for plain and multiplexed messages."""
    muxers = [s for s in msg.signals if s.is_multiplexer]
    if not muxers:
        return [({}, list(msg.signals))]
    mux = muxers[0]
    cases = []
    for sel in sorted({i for s in msg.signals for i in (s.multiplexer_ids or [])}):
        sigs = [s for s in msg.signals if not s.multiplexer_ids or sel in s.multiplexer_ids]
        cases.append(({mux.name: sel}, [s for s in sigs if s is not mux]))
    return cases


@pytest.mark.parametrize("name", [m.name for m in protocol.database().messages])
def test_c_and_cantools_agree(codec, name):
    db = protocol.database()
    msg = db.get_message_by_name(name)
    rng = random.Random(msg.frame_id)
    checked = 0
    for fixed, sigs in mux_cases(msg):
        columns = {s.name: signal_values(s, rng) for s in sigs}
        rows = max(len(v) for v in columns.values())
        for i in range(rows):
            values = dict(fixed)
            for s in sigs:
                col = columns[s.name]
                values[s.name] = col[i % len(col)]
            expected = msg.encode(values, scaling=True, strict=True)
            vector = [values.get(s.name, 0.0) for s in msg.signals]
            got = codec(f"E {msg.frame_id:X} " + " ".join(repr(float(v)) for v in vector))
            assert got == expected.hex().upper(), f"{name} {values}"

            decoded_c = [float(x) for x in codec(f"D {msg.frame_id:X} {got}").split()]
            decoded_py = msg.decode(expected, decode_choices=False)
            for s, c_value in zip(msg.signals, decoded_c):
                if s.name in decoded_py:
                    assert c_value == pytest.approx(float(decoded_py[s.name]), rel=0, abs=1e-12), s.name
            checked += 1
    assert checked >= 25


def test_crc_c_and_python_agree(codec):
    rng = random.Random(7)
    for msg in protocol.database().messages:
        for _ in range(20):
            payload = bytes(rng.randrange(256) for _ in range(msg.length))
            assert int(codec(f"C {msg.frame_id:X} {payload.hex()}"), 16) == protocol.e2e_crc8(msg.frame_id, payload)


def test_crc_binds_the_frame_id():
    payload = bytes(range(8))
    assert protocol.e2e_crc8(0x101, payload) != protocol.e2e_crc8(0x102, payload)


def test_codec_rejects_unknown_id_and_bad_payload(codec):
    assert codec("E 7FF 1 2").startswith("ERR")
    assert codec("D 181 ZZ").startswith("ERR")
