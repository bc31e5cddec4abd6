"""The one reader of candump -L logs (biped_hil.bus.candump) against
python-can's own reader, and the array decoder against cantools, frame
by frame: on a recorded walk and on logs and payloads drawn at random."""
import io
import math

import can
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from biped_hil.bus import candump, protocol

from conftest import run


def python_can_frames(text: str):
    """(ID, data, FD) of every line python-can reads (a 29-bit ID with
    SocketCAN's EFF flag), and the lines it refuses; refused too: a payload
    of an odd number of digits, or longer than its kind of frame carries."""
    frames, bad = [], 0
    for line in text.splitlines():
        if not line.strip():
            continue
        try:
            msg = next(iter(can.CanutilsLogReader(io.StringIO(line))))
            digits = line.split()[2].split("#", 1)[1][2 if msg.is_fd else 0:]
            if not msg.is_remote_frame and len(digits) % 2:
                raise ValueError("torn")
            if len(msg.data or b"") > (64 if msg.is_fd else 8):
                raise ValueError("too long")
        except (ValueError, IndexError, StopIteration):
            bad += 1
            continue
        if not msg.is_error_frame:
            frames.append((msg.arbitration_id | (candump.EFF_FLAG if msg.is_extended_id else 0),
                           bytes(msg.data or b""), msg.is_fd))
    return frames, bad


def reader_frames(rec: candump.Record):
    return [(i, d, bool(f)) for (i, d), f in zip(rec.frames(), rec.fd)]


@pytest.fixture(scope="module")
def walk_log(tmp_path_factory, built):
    out = tmp_path_factory.mktemp("walk")
    assert run([built.INPROC_BIN, "--out", out, "--duration", "1.0", "--mode", "walk", "--bus-log", out / "bus.log",
                "--quiet"]).returncode == 0
    return out / "bus.log"


def test_a_recorded_walk_reads_as_python_can_reads_it(walk_log):
    rec = candump.read(walk_log)
    ref, bad = python_can_frames(walk_log.read_text())
    assert len(rec) == len(ref) > 8000 and rec.bad_lines == bad == 0
    assert reader_frames(rec) == ref


_HEX = "0123456789ABCDEF"
payloads = st.binary(min_size=0, max_size=64)
def _plant_text(f) -> str:
    return f"(0.{f[0]:06d}) vcan0 {f[0]:03X}#{'#1' if f[2] else ''}{f[1].hex().upper()}"


plant_line = st.booleans().flatmap(lambda fd: st.tuples(st.integers(0, 0x7FF), st.binary(max_size=64 if fd else 8),
                                                        st.just(fd))).map(_plant_text)
other_line = st.one_of(
    st.tuples(st.integers(0, 0x1FFFFFFF), payloads.filter(lambda b: len(b) <= 8)).map(
        lambda f: f"(1.5) vcan1 {f[0]:08X}#{f[1].hex()}"),                       # 29-bit, lower case
    st.integers(0, 0x7FF).map(lambda i: f"(2.0) can0 {i:03X}#R"),                # remote frame
    st.text(alphabet=_HEX + "#() .x", min_size=1, max_size=40),                  # noise
    plant_line.map(lambda line: line[:-1] if line[-1] != "#" else line + "A"),     # torn: odd digits
    plant_line.map(lambda line: line + " R"),                                       # an rx flag
    st.tuples(st.integers(0, 0x7FF), st.binary(min_size=9, max_size=64), st.just(False)).map(_plant_text),  # too long
    plant_line.map(lambda line: line.replace("##1", "##A")),                       # a flags digit python-can refuses
    plant_line.map(lambda line: "(.)" + line[line.index(")") + 1:]),                # no number in the stamp
    plant_line.map(lambda line: "(1..2)" + line[line.index(")") + 1:]),
)
logs = st.lists(st.one_of(plant_line, plant_line, other_line, st.just(""), st.just("   ")), max_size=40)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(logs, st.booleans())
def test_any_log_reads_as_python_can_reads_it(lines, final_newline):
    text = "\n".join(lines) + ("\n" if final_newline else "")
    rec = candump._parse(text.encode())
    ref, bad = python_can_frames(text)
    assert reader_frames(rec) == ref and rec.bad_lines == bad


@settings(max_examples=200, deadline=None)
@given(st.lists(plant_line, min_size=1, max_size=30))
def test_the_fast_path_and_the_line_by_line_path_agree(lines):
    text = ("\n".join(lines) + "\n").encode()
    fast = candump._fast(text)
    assert fast is not None
    slow = candump._by_line(text)
    for field in ("can_id", "fd", "length", "offset", "payload"):
        assert np.array_equal(getattr(fast, field), getattr(slow, field)), field


def _same(a: float, b) -> bool:
    """An array's value and cantools' (None: a multiplexed signal not sent)."""
    if math.isnan(a):
        return b is None or (isinstance(b, float) and math.isnan(b))
    return a == b


@pytest.mark.parametrize("name", [m.name for m in protocol.database().messages])
def test_the_array_decoder_is_cantools(name):
    msg = protocol.database().get_message_by_name(name)

    @settings(max_examples=60, deadline=None)
    @given(st.lists(st.binary(min_size=msg.length, max_size=msg.length), min_size=1, max_size=20))
    def check(payloads):
        cols, ok = protocol.decode_columns(msg.frame_id, np.frombuffer(b"".join(payloads), np.uint8)
                                           .reshape(len(payloads), msg.length))
        for j, data in enumerate(payloads):
            try:
                ref = protocol.decode(msg.frame_id, data)
            except Exception:          # cantools' own errors: a selector that names no signal
                assert not ok[j]
                continue
            assert ok[j]
            for s in msg.signals:
                value = cols[s.name][j]
                assert _same(float(value), ref.get(s.name)), (s.name, value, ref.get(s.name))
    check()


def test_a_sync_lost_by_the_recorder_leaves_its_frames_their_cycle(walk_log):
    """The cycle a frame carries, not its place: with one SYNC gone, the
    frames after it still belong to that SYNC's cycle."""
    lines = walk_log.read_text().splitlines()
    sync = [k for k, line in enumerate(lines) if " 080##" in line]
    edited = [line for k, line in enumerate(lines) if k != sync[500]]
    full = candump._parse(walk_log.read_bytes())
    lost = candump._parse(("\n".join(edited) + "\n").encode())
    candump.assign_cycles(full), candump.assign_cycles(lost)
    keep = np.ones(len(full), dtype=bool)
    keep[sync[500]] = False
    assert np.array_equal(full.cycle[keep][full.cyclic[keep]], lost.cycle[lost.cyclic])


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.integers(1, 400_000), min_size=1, max_size=8))
def test_a_log_read_in_pieces_is_the_log_read_whole(walk_log, sizes):
    """The summary parses bus.log as the session writes it (run/prefetch.py):
    in pieces of whole lines, the same Record."""
    text, reader, pos = walk_log.read_bytes(), candump.Reader(), 0
    for size in sizes + [len(walk_log.read_bytes())]:
        cut = text.rfind(b"\n", pos, pos + size) + 1 or len(text)
        if cut > pos:
            reader.feed(text[pos:cut])
        pos = max(pos, cut)
    whole, pieces = candump.read(walk_log), reader.record()
    for field in ("can_id", "fd", "length", "offset", "payload", "cycle", "has_cycle", "cyclic"):
        assert np.array_equal(getattr(whole, field), getattr(pieces, field)), field


def test_truth_read_in_pieces_is_truth_read_whole(walk_log):
    from biped_hil.judge import gait_metrics
    truth = walk_log.parent / "truth.csv"
    text = truth.read_bytes()
    reader = gait_metrics.TruthReader(gait_metrics.SUMMARY_COLUMNS)
    cuts = [0] + [text.index(b"\n", k) + 1 for k in (30, 200_000, 600_000)] + [len(text)]
    for a, b in zip(cuts, cuts[1:]):
        reader.feed(text[a:b])
    whole, pieces = gait_metrics.load_truth(truth, gait_metrics.SUMMARY_COLUMNS), reader.array()
    assert whole.dtype == pieces.dtype and len(whole) == 1000
    assert all(np.array_equal(whole[c], pieces[c], equal_nan=True) for c in whole.dtype.names)
