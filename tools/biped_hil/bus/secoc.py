"""Authenticated FW_CMD, the harness's side (docs/protocol.md,
"Authenticated commands"): the key file, and commands signed with
AES-128-CMAC from Python's `cryptography`, an implementation independent
of the node's own (protocol/cmac.c), so that each checks the other.

The MAC covers the frame's ID (2 bytes, low first) and bytes 1..10 (the
alive counter, the command, and the freshness value); its first 4 bytes
go to bytes 11..14; byte 0 is the E2E CRC over everything after it."""
import os
import secrets
import stat
from pathlib import Path

from cryptography.hazmat.primitives.cmac import CMAC
from cryptography.hazmat.primitives.ciphers import algorithms

from . import protocol

KEY_LEN = 16
FW_CMD = "FW_CMD"
PARAM_SET = "PARAM_SET"   # signed alike, with the same key and freshness


def _mac_field(message: str = FW_CMD) -> tuple[int, int]:
    """The MAC's bytes in an authenticated frame, from the DBC (the node's
    FW_CMD_MAC_OFFSET, FW_PARAM_SET_MAC_OFFSET and FW_CMD_MAC_LEN are checked
    against them by tests/test_secoc.py)."""
    msg = protocol.database().get_message_by_name(message)
    sig = next(s for s in msg.signals if s.name.endswith("_mac"))
    return sig.start // 8, sig.length // 8


MAC_OFFSET, MAC_LEN = _mac_field()
AUTH_FIRST, AUTH_END = 1, MAC_OFFSET     # the MAC covers bytes 1 up to itself


class KeyFileError(ValueError):
    """A key file that cannot be used; the message names the fix."""


def keygen(path: Path) -> None:
    """A new random key in a new file of mode 0600 (never overwrites one)."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        os.fchmod(fd, 0o600)     # whatever the umask
        os.write(fd, (secrets.token_hex(KEY_LEN) + "\n").encode())
    finally:
        os.close(fd)


def load_key(path: Path) -> bytes:
    """The key of a file the node would take (key_file.c's rules)."""
    try:
        st = os.stat(path, follow_symlinks=False)
    except OSError as e:
        raise KeyFileError(f"--key {path}: {e.strerror}; fix: 'biped-hil keygen {path}'") from None
    if not stat.S_ISREG(st.st_mode):
        raise KeyFileError(f"--key {path}: not a regular file")
    if stat.S_IMODE(st.st_mode) != 0o600:
        raise KeyFileError(f"--key {path}: mode {stat.S_IMODE(st.st_mode):04o} refused, the key must be its "
                        f"owner's alone; fix: chmod 600 {path}")
    text = Path(path).read_text().removesuffix("\n")
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(text) != 2 * KEY_LEN or len(key) != KEY_LEN:
        raise KeyFileError(f"--key {path}: not a key (32 hex digits and an optional newline)")
    return key


def cmac(key: bytes, message: bytes) -> bytes:
    c = CMAC(algorithms.AES(key))
    c.update(message)
    return c.finalize()


def mac_input(can_id: int, data: bytes, mac_offset: int = MAC_OFFSET) -> bytes:
    return bytes([can_id & 0xFF, can_id >> 8]) + data[AUTH_FIRST:mac_offset]


def sign(key: bytes, values: dict, freshness: int, strict: bool = True, message: str = FW_CMD) -> tuple[int, bytes]:
    """FW_CMD (or PARAM_SET) with `values` (fc_counter, fc_command, ...),
    stamped with `freshness` and authenticated: (CAN ID, 16 bytes).
    strict=False lets a test sign an out-of-range command on purpose."""
    prefix = "fc" if message == FW_CMD else "ps"
    offset, length = _mac_field(message)
    can_id, data = protocol.encode(message, {**values, f"{prefix}_freshness": freshness, f"{prefix}_mac": 0},
                                   strict=strict)
    data = bytearray(data)
    data[offset:offset + length] = cmac(key, mac_input(can_id, bytes(data), offset))[:length]
    return can_id, protocol.seal(can_id, bytes(data))


class Sender:
    """Signs a harness's commands: each stamped with the node's cycle as last
    seen in FW_STATUS, and later than the one before, with an alive counter
    that moves on every command."""

    def __init__(self, key: bytes):
        self.key = key
        self.freshness = -1
        self.counter = 0

    def command(self, cycle: int, **values) -> tuple[int, bytes]:
        self.freshness = max(cycle, self.freshness + 1)
        self.counter = (self.counter + 1) & 0xFF
        return sign(self.key, {"fc_counter": self.counter, **values}, self.freshness)
