"""build/can-uart-bridge on vcan0 (docs/mcu.md): a board's good slink
frames reach the bus, torn and corrupt ones are dropped and counted and
never reach it, and the bus's frames reach the board encoded."""
import socket
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

from biped_hil.mcu import m4
from biped_hil import paths


pytestmark = pytest.mark.hil


def _socket_dir():
    """Unix sockets need a local file system: the VM's shared output
    directory is 9p, which cannot hold one."""
    return tempfile.TemporaryDirectory(prefix="biped-link-")


def test_the_bridge_passes_good_frames_and_drops_bad_ones(hil_bus):
    tmp = _socket_dir()
    path = Path(tmp.name) / "b.sock"
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(str(path))
    server.listen(1)
    with hil_bus([0x123, 0x124, 0x125]) as bus:
        bridge = subprocess.Popen([str(paths.BRIDGE_BIN), "--socket", str(path)], stderr=subprocess.PIPE, text=True)
        board, _ = server.accept()
        good = m4.encode(0x123, bytes(range(8)))
        corrupt = bytearray(m4.encode(0x124, bytes(range(8))))
        corrupt[6] ^= 0x40
        torn = m4.encode(0x125, bytes(range(16)))[:10]
        board.sendall(good + bytes(corrupt) + torn + m4.encode(0x123, b"\x7e\x7d"))
        got = [bus.recv(timeout=10) for _ in range(2)]
        assert [(m.arbitration_id, bytes(m.data)) for m in got] == [(0x123, bytes(range(8))), (0x123, b"\x7e\x7d")]
        assert bus.recv(timeout=0.5) is None          # nothing else reached the bus
        # The bus's frames reach the board, encoded.
        with hil_bus() as sender:
            import can
            sender.send(can.Message(arbitration_id=0x191, data=bytes(range(8)), is_fd=True, is_extended_id=False))
        board.settimeout(10)
        rx, deadline = m4.Decoder(), time.monotonic() + 10
        frames = []
        while not frames and time.monotonic() < deadline:
            frames = rx.feed(board.recv(4096))
        assert frames == [(0x191, bytes(range(8)))]
        board.close()
        assert bridge.wait(timeout=10) == 0
    server.close()
    tmp.cleanup()
    err = bridge.stderr.read()
    assert "2 frames to vcan0" in err and "1 bad CRC" in err and "1 bad length" in err
