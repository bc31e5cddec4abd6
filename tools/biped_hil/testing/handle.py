"""The handle a test gets: one session of the node and the plant, started
as the harness starts it (run/session.py), that the test talks to while
it runs: python-can on the session's bus, frames encoded from the DBC,
sealed with the E2E CRC and signed with the key, answers waited for in
simulated cycles. In-process there is no bus to talk on: the session runs
to its end first, and the waits read its bus.log in the same way."""
from __future__ import annotations

import collections
import json
import subprocess
import threading
import time
from pathlib import Path

import can

from ..bus import protocol, secoc
from ..run import session, vm
from .checkout import no_iface
from .frames import BusReader, FrameLog, diag_names, feed_record, sync_cycle
from .options import HilError, SessionOptions

SYNC_WAIT_S = 5.0        # a signed frame's freshness: how long to wait for the next SYNC
STALL_S = 300.0          # a wait gives up when no frame came for this long (the session stopped)
HEADLINE = ("duration_s", "fell", "fall_reason", "steps", "distance_m", "zmp_true_max_m", "zmp_true_min_m",
            "time_outside_boundary_s", "model_valid", "bus_frames_missing")


class HilTimeout(AssertionError):
    """A wait whose frame did not come within its cycles."""


class Hil:
    """One session. Start it with `Hil.start(options, out)` (the plugin's
    `hil` and `hil_session` do), end it with `.stop()` or `.wait()`."""

    def __init__(self, options: SessionOptions, out: Path):
        self.options, self.out = options, Path(out)
        self.req = options.request(self.out)
        self.log = FrameLog()
        self.key = secoc.load_key(self.req.key) if self.req.key else None
        self._reader = self._programs = self._node = self._bus = None
        self._node_lines = collections.deque(maxlen=20)
        self._freshness, self._counters = -1, collections.Counter()
        self._ended, self._stopped_early, self._summary = False, False, None
        self._plant_killed = False

    @classmethod
    def start(cls, options: SessionOptions, out: Path) -> "Hil":
        """Starts a session in folder `out` (in-process: runs it to its end)."""
        h = cls(options, out)
        try:
            h._start()
        except BaseException:
            h.stop()
            raise
        return h

    def _start(self) -> None:
        if self.req.transport == "inprocess":
            try:
                session.run(self.req)
            except session.SessionError as e:
                raise HilError(f"the in-process session failed: {e}") from None
            feed_record(self.log, self.out / "bus.log")
            self._ended = True
            return
        if not vm.host_can_run(self.req.iface):
            raise HilError(no_iface(self.req.iface))
        self._reader = BusReader(self.req.iface, self.log)
        self._programs = session.SocketcanSession(self.req)
        try:
            self._programs.start_plant()
            argv = self._programs.node_argv()
        except session.SessionError as e:
            raise HilError(str(e)) from None
        if self.req.node == "host":
            argv.append("--quiet")
        self._node = self._programs.node = subprocess.Popen(argv, stderr=subprocess.PIPE, text=True)
        threading.Thread(target=self._drain_node, daemon=True).start()

    def _drain_node(self) -> None:
        for line in self._node.stderr:
            if line.strip() and not line.startswith("qemu-system-arm: warning:"):
                self._node_lines.append(line.rstrip())

    # -- the bus ---------------------------------------------------------

    @property
    def db(self):
        """The cantools database of protocol/biped.dbc."""
        return protocol.database()

    @property
    def bus(self) -> can.BusABC:
        """A python-can CAN FD bus on the session's interface, the test's own."""
        self._live("has no bus")
        if self._bus is None:
            self._bus = can.Bus(interface="socketcan", channel=self.req.iface, fd=True)
        return self._bus

    def _live(self, what: str) -> None:
        if self.req.transport == "inprocess":
            raise HilError(f"an in-process session {what}: ask for transport='socketcan'")

    def encode(self, name: str, *, strict: bool = True, **signals) -> tuple[int, bytes]:
        """(CAN ID, payload) of a message by name, its CRC filled in;
        signals left out are 0; strict=False encodes values out of their
        range on purpose. Not signed: see `send`."""
        try:
            return protocol.encode(name, signals, strict=strict)
        except KeyError:
            raise HilError(f"no message {name!r} in protocol/biped.dbc") from None
        except Exception as e:
            raise HilError(f"{name}: {e}") from None

    def seal(self, name: str, *, sign: bool = True, key: bytes | None = None, **signals) -> tuple[int, bytes]:
        """(CAN ID, payload) of a message by name as `send` would send it:
        the alive counter moved on where the test gave none, the E2E CRC,
        and where the frame is authenticated (FW_CMD, PARAM_SET) the MAC of
        the session's key (`key=`: another one; `sign=False`: a zero MAC),
        freshness the node's cycle. For a frame a test sends later, cut or twice."""
        self._live("has no bus to send on")
        msg = self.db.get_message_by_frame_id(self._frame_id(name))
        prefix = msg.signals[0].name.split("_crc")[0]
        counter = f"{prefix}_counter"
        if counter in {s.name for s in msg.signals} and counter not in signals:
            self._counters[name] = (self._counters[name] + 1) & 0xFF
            signals[counter] = self._counters[name]
        if any(s.name.endswith("_mac") for s in msg.signals):
            return self._signed(name, prefix, signals, sign, key)
        return self.encode(name, **signals)

    def send(self, name: str, *, sign: bool = True, key: bytes | None = None, **signals) -> tuple[int, bytes]:
        """Seals a message by name (see `seal`) and sends it; returns the
        frame sent. A later wait reads frames after this one."""
        frame = self.seal(name, sign=sign, key=key, **signals)
        self.send_raw(*frame)
        return frame

    def _signed(self, name, prefix, signals, sign, key) -> tuple[int, bytes]:
        use = key if key is not None else self.key
        if sign and use is None:
            raise HilError(f"{name} is authenticated and this session has no key: start it with key=True")
        self._freshness = max(self._bus_cycle(), self._freshness + 1)
        if not sign:
            return self.encode(name, **signals, **{f"{prefix}_freshness": self._freshness})
        return secoc.sign(use, signals, self._freshness, message=name)

    def _bus_cycle(self) -> int:
        """The node's cycle now, from the next SYNC on a socket of its own:
        the reader may be behind the bus, and a stamp from its cycle stale."""
        deadline = time.monotonic() + SYNC_WAIT_S
        with can.Bus(interface="socketcan", channel=self.req.iface, fd=True,
                     can_filters=[{"can_id": protocol.SYNC_ID, "can_mask": 0x7FF, "extended": False}]) as bus:
            while (left := deadline - time.monotonic()) > 0:
                msg = bus.recv(timeout=left)     # frames queued before the filter took hold come too
                if msg is not None and msg.arbitration_id == protocol.SYNC_ID and len(msg.data) >= 5:
                    return sync_cycle(bytes(msg.data))
        status = self.status
        return int(status["st_cycle"] if status else (self.log.cycle or 0))

    def send_raw(self, can_id: int, data: bytes, fd: bool = True) -> None:
        """Any frame as it is, for what a test means to be wrong."""
        self._live("has no bus to send on")
        self.log.skip_to_now()
        self.bus.send(can.Message(arbitration_id=can_id, data=data, is_fd=fd, bitrate_switch=fd,
                                  is_extended_id=False))

    # -- what came -------------------------------------------------------

    def wait_for(self, name: str, predicate=None, cycles: int = 1000, stall_s: float = STALL_S):
        """The signals of the next frame `name` (after the last wait's or
        send's) for which predicate(signals) holds, within `cycles` SYNCs;
        HilTimeout otherwise. Counted in simulated cycles, not wall time."""
        can_id = self._frame_id(name)
        first, passed, last = self.log.cycle, 0, None
        while True:
            f = self.log.next_frame(stall_s, alive=self._alive)
            if f is None:
                raise HilTimeout(f"no {name}{_what(predicate)} before the session {self._why_ended()} "
                                 f"(from cycle {first}, {passed} cycles); the last {name}: {last}")
            if f.can_id == protocol.SYNC_ID:
                passed += 1
                if passed > cycles:
                    raise HilTimeout(f"no {name}{_what(predicate)} within {cycles} cycles "
                                     f"(cycles {first}..{f.cycle}); the last {name}: {last}")
            elif f.can_id == can_id:
                try:
                    last = f.decode()
                except Exception:
                    continue
                if predicate is None or predicate(last):
                    return last

    def collect(self, *names: str, cycles: int | None = None, stall_s: float = STALL_S) -> list:
        """The signals of every frame of `names` (all frames without names)
        from where the last wait or send left off, over `cycles` SYNCs, or
        to the session's end (cycles=None)."""
        ids = {self._frame_id(n) for n in names}
        out, passed = [], 0
        while cycles is None or passed < cycles:
            f = self.log.next_frame(stall_s, alive=self._alive)
            if f is None:
                if cycles is not None:
                    raise HilTimeout(f"the session {self._why_ended()} {passed} cycles into {cycles}")
                break
            passed += f.can_id == protocol.SYNC_ID
            if not ids or f.can_id in ids:
                try:
                    out.append(f.decode())
                except Exception:
                    continue
        return out

    def _frame_id(self, name: str) -> int:
        try:
            return self.db.get_message_by_name(name).frame_id
        except KeyError:
            raise HilError(f"no message {name!r} in protocol/biped.dbc") from None

    def _alive(self) -> bool:
        return self._node is not None and self._node.poll() is None

    def _why_ended(self) -> str:
        if self.req.transport == "inprocess":
            return f"ended (cycle {self.log.cycle})"
        rc = self._node.poll() if self._node else None
        return f"stopped: the node exited with {rc}" if rc is not None else f"went silent for {STALL_S:g} s"

    @property
    def status(self):
        """The latest FW_STATUS, decoded (None before the first)."""
        f = self.log.latest.get(protocol.database().get_message_by_name("FW_STATUS").frame_id)
        return f.decode() if f else None

    @property
    def counters(self) -> dict:
        """The node's receive and command counters, each as its latest FW_STATUS gave it
        (one frame in twelve carries each: to wait for a count, wait_for a status whose
        `dg_<name>` has it)."""
        names, out = diag_names(), {}
        for sel, f in sorted(self.log.by_selector.items()):
            if sel in names:
                out[names[sel]] = f.decode()[f"dg_{names[sel]}"]
        return out

    def choice(self, signal: str, name: str) -> int:
        """A signal's value by its DBC name, e.g. choice('st_state', 'SAFE')."""
        for msg in self.db.messages:
            for s in msg.signals:
                if s.name == signal and s.choices:
                    for value, text in s.choices.items():
                        if str(text) == name:
                            return value
        raise HilError(f"no value {name!r} of signal {signal!r} in protocol/biped.dbc")

    # -- the session's end -----------------------------------------------

    @property
    def running(self) -> bool:
        """True until the session has ended (always False in-process)."""
        return not self._ended

    @property
    def node_rc(self) -> int | None:
        """The node's exit code once it ended (5: every device went silent)."""
        return self._node.poll() if self._node else None

    def kill_plant(self) -> None:
        """The plant dies at once (SIGKILL): the bus goes silent for the
        node. A later wait reads the frames after its death."""
        self._live("has no plant to kill")
        self._plant_killed = True
        sim = self._programs.sim
        if sim is not None and sim.poll() is None:
            sim.kill()
            sim.wait()
        self.log.skip_to_now()          # once it is dead: a wait counts the silent cycles only

    def wait(self, timeout_s: float = 3600.0) -> int | None:
        """Lets the session run to the end of its duration (or the node's
        own exit), then ends it; returns the node's exit code."""
        if self._ended:
            return self.node_rc
        try:
            self._node.wait(timeout=timeout_s)
            if not self._plant_killed:
                self._programs.finish()
        except subprocess.TimeoutExpired:
            raise HilError(f"the session did not end within {timeout_s:g} s") from None
        except session.SessionError as e:
            raise HilError(f"the session failed: {e}") from None
        finally:
            self._close()
        return self.node_rc

    def stop(self) -> None:
        """Ends the session now (each program writes its files). Idempotent."""
        if not self._ended:
            self._stopped_early = self._node is not None and self._node.poll() is None
            self._close()

    def _close(self) -> None:
        if self._programs is not None:
            self._programs.close()
        if self._reader is not None:
            self._reader.close()
        if self._bus is not None:
            self._bus.shutdown()
        self._ended = True

    def summary(self) -> dict:
        """summary.json's figures (docs/summary.md), the plant's truth;
        waits for the session's end first."""
        if self._summary is None:
            self.wait()
            if not (self.out / "plant.json").exists():
                raise HilError(f"no summary: the plant wrote no {self.out / 'plant.json'} (was it killed?)")
            self._summary = session.summarize(self.req, interrupted=self._stopped_early)
        return self._summary

    @property
    def truth_path(self) -> Path:
        """The plant's truth.csv (docs/truth.md), complete once the session ended."""
        return self.out / "truth.csv"

    @property
    def bus_log_path(self) -> Path:
        """The plant's record of every frame, bus.log (candump format)."""
        return self.out / "bus.log"

    def truth(self, columns=None):
        """truth.csv as a numpy structured array (docs/truth.md: one field a
        column, e.g. `t`, `zmp_x_true`); waits for the session's end first."""
        from ..judge import gait_metrics
        self.wait()
        if not self.truth_path.exists():
            raise HilError(f"no {self.truth_path}: the plant wrote none")
        return gait_metrics.load_truth(self.truth_path, columns)

    def plant_stats(self) -> dict:
        """The plant's plant.json (its truth at exit: fell, exit_reason, devices); waits for the end first."""
        return self._exit_file("plant.json", "the plant wrote none (was it killed?)")

    def node_stats(self) -> dict:
        """The host node's fw.json (its counters and state at exit); waits for the end first."""
        return self._exit_file("fw.json", "only the host node writes one, at its exit")

    def _exit_file(self, name: str, why_missing: str) -> dict:
        self.wait()
        path = self.out / name
        if not path.exists():
            raise HilError(f"no {path}: {why_missing}")
        return json.loads(path.read_text())

    def report(self) -> str:
        """What a failed test's report shows of this session."""
        lines = [f"session {self.out}: node {self.req.node}, {self.req.transport}"
                 + (f" on {self.req.iface}" if self.req.transport == "socketcan" else "")
                 + f", scenario {self.req.scenario.name}"]
        try:
            s = self.summary()
            lines.append("summary: " + ", ".join(f"{k} {s.get(k)}" for k in HEADLINE))
        except HilError as e:
            lines.append(f"summary: none ({e})")
        lines += [f"truth.csv: {self.truth_path}", f"bus.log:   {self.bus_log_path}",
                  f"the last {len(self.log.recent)} frames:"]
        lines += [f"  {f.describe()}" for f in self.log.recent]
        if self._node_lines:
            lines += ["the node's last lines:", *(f"  {line}" for line in self._node_lines)]
        return "\n".join(lines)


def _what(predicate) -> str:
    return "" if predicate is None else " that matched"
