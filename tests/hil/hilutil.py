"""Helpers of the HIL tests: start the two binaries on vcan0 by hand (the
tests need to reach between them), talk to the bus with python-can."""
import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import can

from biped_hil import paths
from biped_hil.run.session import CANDUMP_RCVBUF


class Session:
    """biped-sim and biped-fw on vcan0, optionally recorded by candump."""

    def __init__(self, out: Path, duration_s: float = 60.0, fw_args=(), record=False, iface="vcan0", sim_args=()):
        self.out = out
        out.mkdir(parents=True, exist_ok=True)
        self.recorder = None
        if record:
            self.log = open(out / "bus.log", "w")
            self.recorder = subprocess.Popen(["candump", "-L", "-r", str(CANDUMP_RCVBUF), iface], stdout=self.log)
            time.sleep(0.3)
        self.sim = subprocess.Popen([str(paths.SIM_BIN), "--iface", iface, "--out", str(out),
                                     "--duration", str(duration_s), "--quiet", *sim_args], stderr=subprocess.PIPE,
                                    text=True)
        # The node's first SYNC must find the plant listening: on a machine
        # busy with another emulator the plant takes seconds to bind, and a
        # boot SYNC repeats only after the node's feedback wait.
        wait_ready(self.sim)
        self.fw = subprocess.Popen([str(paths.FW_BIN), "--iface", iface, "--duration", str(duration_s),
                                    "--stats", str(out / "fw.json"), "--quiet", *fw_args])

    def stop(self) -> tuple[dict, dict | None]:
        """Stops both (SIGTERM: each writes its report) and returns them."""
        for p in (self.fw, self.sim):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in (self.fw, self.sim):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        if self.recorder:
            time.sleep(0.2)
            self.recorder.send_signal(signal.SIGINT)
            self.recorder.wait(timeout=10)
            self.log.close()
        fw = json.loads((self.out / "fw.json").read_text())
        plant_path = self.out / "plant.json"
        plant = json.loads(plant_path.read_text()) if plant_path.exists() else None
        return fw, plant


def wait_ready(proc: subprocess.Popen, timeout_s: float = 60.0) -> None:
    """Waits until biped-sim says it is ready; its stderr goes on to ours."""
    ready = threading.Event()

    def forward():
        for line in proc.stderr:
            sys.stderr.write(line)
            if "ready" in line:
                ready.set()
        ready.set()     # it ended: no need to wait out the timeout
    threading.Thread(target=forward, daemon=True).start()
    assert ready.wait(timeout_s) and proc.poll() is None, f"biped-sim did not start in {timeout_s} s"


def open_bus(ids=None, iface="vcan0") -> can.BusABC:
    filters = [{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in ids] if ids else None
    return can.Bus(interface="socketcan", channel=iface, fd=True, can_filters=filters)


def wait_for(bus: can.BusABC, can_id: int, timeout_s: float = 60.0) -> can.Message:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = bus.recv(timeout=1.0)
        if msg is not None and msg.arbitration_id == can_id:
            return msg
    raise AssertionError(f"no frame 0x{can_id:03X} on the bus within {timeout_s} s")


def send(bus: can.BusABC, can_id: int, data: bytes, fd: bool = True):
    bus.send(can.Message(arbitration_id=can_id, data=data, is_fd=fd, bitrate_switch=fd,
                         is_extended_id=False))


def both_transports(name: str, base: Path, duration_s: float, push_n: float | None = None) -> dict:
    """One scenario over SocketCAN and in-process: {transport: (out dir, summary)}."""
    from biped_hil.config import scenario
    from biped_hil.run import session
    out = {}
    for transport in ("socketcan", "inprocess"):
        req = session.Request(scenario=scenario.load(name), out=base / transport, transport=transport,
                              duration_s=duration_s, push_n=push_n, quiet=True)
        out[transport] = (req.out, session.run(req))
    return out
