"""The node's parameters on a live bus (docs/node.md, "Parameters on the
bus"): `biped-hil param list|get|set`, over python-can on the session's
interface.

A row travels by its index in the node's list (`build/biped-fw
--list-params`, the same tables); every PARAM_VALUE carries the FNV-1a
hash of the row's name, which is checked here, so a node built from other
tables is caught, never misread. PARAM_SET is signed as FW_CMD is
(secoc.py) and taken only in STANDBY; a refusal comes back with its
reason."""
import json
import math
import subprocess
import sys
import time
from dataclasses import dataclass

from . import protocol, secoc
from ..paths import FW_BIN

STATUS_ID = protocol.database().get_message_by_name("FW_STATUS").frame_id
VALUE_ID = protocol.database().get_message_by_name("PARAM_VALUE").frame_id
# ps_value's range, from the DBC.
VALUE_MAX = protocol.database().get_message_by_name("PARAM_SET").get_signal_by_name("ps_value").maximum
# pv_status's names, from the DBC's value table.
STATUS = {int(k): str(v) for k, v in
          protocol.database().get_message_by_name("PARAM_VALUE").get_signal_by_name("pv_status").choices.items()}


class ParamError(RuntimeError):
    """A request the node refused or did not answer; the message says why."""


def fnv1a(name: str) -> int:
    h = 2166136261
    for b in name.encode():
        h = ((h ^ b) * 16777619) & 0xFFFFFFFF
    return h


def rows() -> list[dict]:
    """The node's rows, in the order the bus numbers them."""
    if not FW_BIN.exists():
        raise ParamError(f"{FW_BIN} is missing; run 'make'")
    r = subprocess.run([str(FW_BIN), "--list-params"], capture_output=True, text=True)
    try:
        return json.loads(r.stdout) if r.returncode == 0 else None
    except json.JSONDecodeError:
        pass
    raise ParamError(f"{FW_BIN} --list-params failed (exit {r.returncode}); run 'make'")


@dataclass
class Value:
    name: str
    value: float
    status: str
    settable: bool


class Client:
    """One asker on the bus: an alive counter per frame kind, and (for SET)
    the key and the node's cycle for the freshness."""

    def __init__(self, bus, names: list[str], key: bytes | None = None, timeout_s: float = 10.0):
        self.bus, self.names, self.timeout_s = bus, names, timeout_s
        self.sender = secoc.Sender(key) if key else None
        self.counter = 0

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise ParamError(f"no parameter '{name}' (build/biped-fw --list-params lists them)") from None

    def _send(self, name: str, values: dict) -> None:
        self.bus.send(_message(*protocol.encode(name, values)))

    def _cycle(self) -> int:
        """The node's cycle, from a FW_STATUS sent after this asks (the
        socket's queue may hold old ones: a stale freshness is refused)."""
        while self.bus.recv(timeout=0) is not None:
            pass
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline:
            msg = self.bus.recv(timeout=0.5)
            if msg is not None and msg.arbitration_id == STATUS_ID:
                return protocol.decode(STATUS_ID, bytes(msg.data))["st_cycle"]
        raise ParamError(f"no FW_STATUS within {self.timeout_s:g} s: is a session running on this interface?")

    def _answer(self, index: int) -> Value:
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline:
            msg = self.bus.recv(timeout=0.5)
            if msg is None or msg.arbitration_id != VALUE_ID:
                continue
            v = protocol.decode(VALUE_ID, bytes(msg.data))
            if v["pv_index"] != index:
                continue
            status = STATUS.get(int(v["pv_status"]), str(v["pv_status"]))
            name = self.names[index] if index < len(self.names) else f"#{index}"
            if status != "NO_SUCH_PARAM" and (v["pv_count"] != len(self.names) or v["pv_name_hash"] != fnv1a(name)):
                raise ParamError(f"row {index} of the node is not {name}: it was built from other tables than "
                                 f"{FW_BIN}")
            return Value(name, float(v["pv_value"]), status, bool(v["pv_settable"]))
        raise ParamError(f"no PARAM_VALUE for row {index} within {self.timeout_s:g} s")

    def get(self, name: str) -> Value:
        index = self.index(name)
        self.counter = (self.counter + 1) & 0xFF
        self._send("PARAM_GET", {"pg_counter": self.counter, "pg_index": index})
        return self._answer(index)

    def set(self, name: str, value: float) -> Value:
        if self.sender is None:
            raise ParamError("PARAM_SET needs the node's key: --key FILE (biped-hil keygen FILE)")
        index = self.index(name)
        self.sender.freshness = max(self._cycle(), self.sender.freshness + 1)
        self.sender.counter = (self.sender.counter + 1) & 0xFF
        self.bus.send(_message(*secoc.sign(self.sender.key, {"ps_counter": self.sender.counter, "ps_index": index,
                                                            "ps_value": value}, self.sender.freshness,
                                           message=secoc.PARAM_SET)))
        return self._answer(index)


def _message(can_id: int, data: bytes):
    import can
    return can.Message(arbitration_id=can_id, data=data, is_fd=True, bitrate_switch=True, is_extended_id=False)


def main(args) -> int:
    """biped-hil param list|get NAME|set NAME VALUE: 0, 1 when the node refused
    or did not answer, 2 for bad arguments."""
    import can
    key = None
    try:
        if args.action == "set":
            key = secoc.load_key(args.key) if args.key else None
            if key is None:
                raise ParamError("PARAM_SET needs the node's key: --key FILE")
            value = float(args.value)
            if not (math.isfinite(value) and abs(value) <= VALUE_MAX):
                raise ParamError(f"set: VALUE needs a finite number within +-{VALUE_MAX:g}, got {args.value!r}")
        names = [r["name"] for r in rows()]
    except (secoc.KeyFileError, ParamError, ValueError) as e:
        print(f"biped-hil param: {e}", file=sys.stderr)
        return 2
    try:
        bus = can.Bus(interface="socketcan", channel=args.iface, fd=True)
    except (OSError, can.CanError) as e:
        print(f"biped-hil param: cannot open {args.iface}: {e}; fix: 'make vcan', or run it in the VM",
              file=sys.stderr)
        return 3
    with bus:
        try:
            client = Client(bus, names, key, args.timeout)
            if args.action == "list":
                for name in client.names:
                    v = client.get(name)
                    print(f"{name} = {v.value:.9g}" + ("" if v.settable else "  (derived)"))
                return 0
            v = client.get(args.name) if args.action == "get" else client.set(args.name, value)
        except ParamError as e:
            print(f"biped-hil param: {e}", file=sys.stderr)
            return 1
    print(f"{v.name} = {v.value:.9g}" + ("" if v.status == "OK" else f"  refused: {v.status}"))
    return 0 if v.status == "OK" else 1
