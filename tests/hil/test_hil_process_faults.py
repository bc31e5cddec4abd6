"""Processes killed mid-walk on the live bus: kill -9 on the plant, kill -9
on the node, SIGINT to the harness. Each party reacts as docs/faults.md
says, and every file left behind ends on a whole line and parses."""
import json
import signal
import subprocess
import time

import cantools.logreader
import pytest

from biped_hil import paths
from biped_hil.bus import protocol
from conftest import ROOT
from bindings import fwapp

pytestmark = pytest.mark.hil

WATCHDOG_CYCLES = fwapp.watchdog_cycles()
EXIT_DEVICES_LOST = 5       # FW_EXIT_DEVICES_LOST
EXIT_NO_SYNC = 4            # biped-sim: the bus went silent
STATE_WALK, STATE_SAFE = 3, 2


def start(out, sim_args=(), fw_args=()):
    out.mkdir(parents=True, exist_ok=True)
    sim = subprocess.Popen([str(paths.SIM_BIN), "--iface", "vcan0", "--out", str(out), "--duration", "60",
                            "--quiet", "--bus-log", str(out / "bus.log"), *sim_args],
                           stderr=subprocess.PIPE, text=True)
    assert "ready" in sim.stderr.readline()
    fw = subprocess.Popen([str(paths.FW_BIN), "--iface", "vcan0", "--duration", "60", "--mode", "walk",
                           "--stats", str(out / "fw.json"), "--quiet", "--fb-timeout-ms", "50", *fw_args],
                          stderr=subprocess.PIPE, text=True)
    return sim, fw


def kill_left(*procs):
    """Whatever a failed test left running."""
    for p in procs:
        if p.poll() is None:
            p.kill()


def run_until_cycle(bus, cycle, timeout_s=300.0, proc=None):
    """However slow the (emulated, shared) machine, a harness that has to
    start up in it first included: the bus says how far the session got.
    A watched process that ends before then fails the wait at once."""
    deadline = time.monotonic() + timeout_s
    while True:
        assert proc is None or proc.poll() is None, f"the session ended before cycle {cycle}"
        assert time.monotonic() < deadline, f"the session did not reach cycle {cycle} in {timeout_s} s"
        msg = bus.recv(timeout=1.0)
        if msg is not None and msg.arbitration_id == 0x300 and protocol.decode(0x300, msg.data)["st_cycle"] >= cycle:
            return


def whole_lines(path):
    text = path.read_text()
    assert text.endswith("\n"), f"{path} ends inside a line"
    return text.splitlines()


def test_kill_9_on_the_plant_latches_safe_and_the_node_exits(hil_bus, tmp_path):
    sim, fw = start(tmp_path)
    try:
        with hil_bus([0x300]) as bus:
            run_until_cycle(bus, 600, proc=fw)  # mid-walk: the first step is under way
            sim.send_signal(signal.SIGKILL)
            sim.wait()
            statuses = []
            rc = fw.wait(timeout=120)
            while (m := bus.recv(timeout=0.5)) is not None:
                statuses.append(protocol.decode(0x300, m.data))
    finally:
        kill_left(fw, sim)
    assert rc == EXIT_DEVICES_LOST
    assert "every device silent" in fw.stderr.read()
    st = json.loads((tmp_path / "fw.json").read_text())
    assert st["state"] == STATE_SAFE and st["faults"] & 0x1F == 0x1F
    by_cycle = {d["st_cycle"]: d["st_state"] for d in statuses}
    safe = [c for c, s in by_cycle.items() if s == STATE_SAFE]
    assert safe, "no FW_STATUS said SAFE"
    # SAFE in the 10th cycle without a complete answer, then zero torque
    # until every device has been silent for 20 (one more where the kill
    # came between two devices' answers of a cycle).
    assert min(safe) - st["last_complete_cycle"] == WATCHDOG_CYCLES
    assert 2 * WATCHDOG_CYCLES <= max(by_cycle) - st["last_complete_cycle"] <= 2 * WATCHDOG_CYCLES + 1
    assert all(s == STATE_SAFE for c, s in by_cycle.items() if c >= min(safe))
    assert by_cycle.get(st["last_complete_cycle"], STATE_WALK) == STATE_WALK


def test_kill_9_on_the_node_the_drives_cut_torque_and_the_plant_exits_4(hil_bus, tmp_path):
    sim, fw = start(tmp_path, sim_args=["--idle-timeout-s", "3"])
    try:
        with hil_bus([0x300]) as bus:
            run_until_cycle(bus, 600, proc=fw)
        fw.send_signal(signal.SIGKILL)
        fw.wait()
        rc = sim.wait(timeout=120)
    finally:
        kill_left(fw, sim)
    assert rc == EXIT_NO_SYNC
    assert "no SYNC" in sim.stderr.read()
    plant = json.loads((tmp_path / "plant.json").read_text())
    assert plant["exit_reason"] == "no_sync"
    assert plant["drive_tau_at_exit_nm"] == [0.0] * 6 and plant["devices"]["drive_timeouts"] > 0
    header, *rows = whole_lines(tmp_path / "truth.csv")
    assert len(rows) >= 600 and all(r.count(",") == header.count(",") for r in rows)
    frames = list(cantools.logreader.Parser(open(tmp_path / "bus.log")).iterlines())
    assert frames and all(f is not None for _, f in frames)


def test_sigint_to_biped_hil_run_stops_the_children_and_keeps_whole_files(hil_bus, tmp_path):
    out = tmp_path / "run"
    hil = subprocess.Popen([str(ROOT / ".venv" / "bin" / "biped-hil"), "run", "--scenario", "walk",
                            "--transport", "socketcan", "--duration", "60", "--quiet", "--out", str(out)],
                           stderr=subprocess.PIPE, text=True)
    try:
        with hil_bus([0x300]) as bus:
            run_until_cycle(bus, 400, proc=hil)
        hil.send_signal(signal.SIGINT)
        rc = hil.wait(timeout=120)
    finally:
        kill_left(hil)
    assert rc == 130, hil.stderr.read()
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] is True and 0.4 <= s["duration_s"] < 60
    header, *rows = whole_lines(out / "truth.csv")
    assert len(rows) >= 400 and all(r.count(",") == header.count(",") for r in rows)
    frames = list(cantools.logreader.Parser(open(out / "bus.log")).iterlines())
    assert frames and all(f is not None for _, f in frames)
    # No child is left on the bus.
    left = subprocess.run(["pgrep", "-f", "--", str(out)], capture_output=True, text=True).stdout.split()
    assert left == []
