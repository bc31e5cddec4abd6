"""The node on the emulated MCU: QEMU's mps2-an386 running build/m4/biped-fw.elf
(make firmware), its CAN FD frames on UART0 as slink frames
(protocol/slink.h) through a unix socket, its command line and exit code
through semihosting (docs/mcu.md).

replay() drives it from a recorded session's bus.log: the plant's frames
go in as the record has them, and every frame the node sends is compared
with the recorded node's, cycle by cycle."""
from __future__ import annotations

import binascii
import shutil
import socket
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from .. import paths

QEMU = "qemu-system-arm"
# The frames the node sends (protocol/biped.dbc, sender FW); every other
# frame of a record is an input of the node.
NODE_IDS = frozenset((0x080, 0x101, 0x102, 0x300))
SYNC_ID = 0x080
FD_LENGTHS = frozenset((0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64))
# Under -icount shift=0 an instruction takes one virtual nanosecond, and
# the board's cost meter (TIMER0) counts its 25 MHz clock: 40 ns a tick.
BOARD_TICK_HZ = 25_000_000
INSTRUCTIONS_PER_TICK = 1_000_000_000 // BOARD_TICK_HZ


class NotInstalled(RuntimeError):
    """QEMU or the ELF is missing: the message names the fix."""


def require() -> Path:
    """The ELF and QEMU, or NotInstalled naming 'make setup' / 'make firmware'."""
    if shutil.which(QEMU) is None:
        raise NotInstalled(f"{QEMU} is not installed: run 'make setup'")
    if not paths.M4_ELF.exists():
        raise NotInstalled(f"{paths.M4_ELF} is not built: run 'make firmware' (after 'make setup')")
    return paths.M4_ELF


def qemu_argv(link_socket: Path, node_args=(), icount: bool = True, elf: Path | None = None) -> list[str]:
    """QEMU for the node: UART0 on link_socket (QEMU listens, waits for the
    bridge), the node's arguments through semihosting. -icount shift=0:
    one instruction per virtual nanosecond, so the board's clock (SysTick)
    counts instructions, not the host's speed."""
    node_args = list(node_args)
    if "--key" in node_args[:-1]:
        # The board reads the file but cannot see its mode: checked here.
        from ..bus import secoc
        secoc.load_key(Path(node_args[node_args.index("--key") + 1]))
    args = ",".join(f"arg={a}" for a in ("biped-fw", *node_args))
    argv = [QEMU, "-M", "mps2-an386", "-nographic", "-monitor", "none", "-nodefaults",
            "-chardev", f"socket,id=link,path={link_socket},server=on,wait=on", "-serial", "chardev:link",
            "-semihosting-config", f"enable=on,target=native,{args}", "-kernel", str(elf or paths.M4_ELF)]
    if icount:
        argv[1:1] = ["-icount", "shift=0"]
    return argv


def encode(can_id: int, data: bytes) -> bytes:
    """One slink frame: flag, escaped (id, len, data, CRC-16/CCITT-FALSE), flag."""
    body = bytes((can_id & 0xFF, can_id >> 8, len(data))) + data
    crc = binascii.crc_hqx(body, 0xFFFF)
    body += bytes((crc & 0xFF, crc >> 8))
    return b"\x7e" + body.replace(b"\x7d", b"\x7d\x5d").replace(b"\x7e", b"\x7d\x5e") + b"\x7e"


@dataclass
class Decoder:
    """The receiving side of slink; counts what it drops."""
    buf: bytearray = field(default_factory=bytearray)
    dropped: int = 0

    def feed(self, chunk: bytes) -> list[tuple[int, bytes]]:
        self.buf += chunk
        out = []
        while True:
            start = self.buf.find(b"\x7e")
            if start < 0:
                self.buf.clear()
                return out
            end = self.buf.find(b"\x7e", start + 1)
            if end < 0:
                del self.buf[:start]
                return out
            raw = bytes(self.buf[start + 1:end])
            del self.buf[:end]          # the closing flag opens the next frame
            if not raw:
                continue
            body = raw.replace(b"\x7d\x5e", b"\x7e").replace(b"\x7d\x5d", b"\x7d")
            n = len(body) - 5
            if n < 0 or body[2] != n or n not in FD_LENGTHS or \
                    binascii.crc_hqx(body[:-2], 0xFFFF) != body[-2] | (body[-1] << 8):
                self.dropped += 1
                continue
            out.append((body[0] | (body[1] << 8), body[3:3 + n]))


@dataclass
class Replay:
    cycles: int                   # SYNCs the record holds
    identical: int                # of them, the cycles whose node frames all matched
    first_mismatch: int | None    # the first cycle that did not
    detail: str = ""
    dropped: int = 0              # link frames that failed their checks
    wall_s: float = 0.0
    cost: dict = field(default_factory=dict)   # cycle -> instructions (node option --profile)


def costs(console: str) -> dict[int, int]:
    """The node's --profile lines ('cost K TICKS'), as instructions per cycle."""
    out = {}
    for line in console.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] == "cost" and parts[1].isdigit() and parts[2].isdigit():
            out[int(parts[1])] = int(parts[2]) * INSTRUCTIONS_PER_TICK
    return out


class Board:
    """QEMU running the node, and the link socket to it."""

    def __init__(self, node_args=(), workdir: Path | None = None, elf: Path | None = None):
        require()
        self._tmp = tempfile.TemporaryDirectory(prefix="biped-m4-") if workdir is None else None
        base = Path(self._tmp.name) if self._tmp else workdir
        self.sock_path = base / "link.sock"
        self.console = open(base / "console.log", "w+b")
        self.proc = subprocess.Popen(qemu_argv(self.sock_path, node_args, elf=elf), stdin=subprocess.DEVNULL,
                                     stdout=self.console, stderr=subprocess.STDOUT)
        self.sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        deadline = time.monotonic() + 30.0
        while True:
            try:
                self.sock.connect(str(self.sock_path))
                break
            except (FileNotFoundError, ConnectionRefusedError):
                if self.proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("QEMU did not open the link socket: " + self.console_text())
                time.sleep(0.02)
        self.rx = Decoder()
        self.pending: list[tuple[int, bytes]] = []

    def console_text(self) -> str:
        self.console.flush()
        self.console.seek(0)
        return self.console.read().decode(errors="replace")

    def send(self, can_id: int, data: bytes):
        self.sock.sendall(encode(can_id, data))

    def recv(self, timeout_s: float = 60.0) -> tuple[int, bytes]:
        deadline = time.monotonic() + timeout_s
        while not self.pending:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no frame from the node")
            self.sock.settimeout(left)
            chunk = self.sock.recv(65536)
            if not chunk:
                raise ConnectionError("the node's link closed: " + self.console_text())
            self.pending += self.rx.feed(chunk)
        return self.pending.pop(0)

    def close(self) -> int | None:
        try:
            self.sock.close()
        finally:
            if self.proc.poll() is None:
                self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
            self.console.close()
            if self._tmp:
                self._tmp.cleanup()
        return self.proc.returncode


def replay(bus_log: Path, node_args=(), progress=None, elf: Path | None = None) -> Replay:
    """Feeds the record's inputs to the node on the MCU and compares its
    frames with the record's node frames, in order. A cycle is identical
    when every node frame from its SYNC to the next matched to the byte."""
    from ..bus import candump
    record = candump.read(bus_log).frames()
    t0 = time.monotonic()
    board = Board(["--quiet", "--fb-timeout-ms", "60000", *node_args], elf=elf)
    cycle, identical, first_bad, detail = -1, 0, None, ""
    cycle_ok, first_sync = True, None

    def close_cycle():
        nonlocal identical, first_bad
        identical += cycle_ok
        if not cycle_ok and first_bad is None:
            first_bad = cycle
    try:
        for can_id, data in record:
            if can_id not in NODE_IDS:
                board.send(can_id, data)
                continue
            got = board.recv()
            # Boot: the node repeats SYNC(0) until the devices answer.
            while cycle == 0 and got == first_sync and (can_id, data) != got:
                got = board.recv()
            if can_id == SYNC_ID:
                if cycle >= 0:
                    close_cycle()
                cycle += 1
                cycle_ok = True
                first_sync = first_sync or (can_id, data)
                if progress and cycle % 1000 == 0:
                    progress(cycle)
            if got != (can_id, data):
                if not detail:
                    detail = (f"cycle {cycle}: the node sent {got[0]:03X}#{got[1].hex()}, "
                              f"the record has {can_id:03X}#{data.hex()}")
                cycle_ok = False
        close_cycle()
    finally:
        dropped = board.rx.dropped
        console = board.console_text()
        board.close()
    return Replay(cycles=cycle + 1, identical=identical, first_mismatch=first_bad, detail=detail,
                  dropped=dropped, wall_s=round(time.monotonic() - t0, 1), cost=costs(console))
