"""The plant dies mid-session: the firmware reaches SAFE exactly after the
documented number of missed cycles, and then commands zero torque until
it ends the run (exit 5, docs/firmware.md)."""
import time

import pytest

from biped_hil.bus import protocol

from bindings import fwapp

pytestmark = pytest.mark.hil

WATCHDOG_CYCLES = fwapp.watchdog_cycles()
STATE_STAND, STATE_SAFE = 1, 2
STATUS, CMD_L, CMD_R = 0x300, 0x101, 0x102
EXIT_DEVICES_LOST = 5


def test_plant_stop_trips_the_watchdog(hil_session, hil_bus):
    # A bus of the test's own that keeps every status and command: the last
    # status the plant answers before the kill is the one the trip counts from.
    bus = hil_bus([STATUS, CMD_L, CMD_R])
    h = hil_session(duration_s=60, fb_timeout_ms=50)
    statuses, commands = [], []
    # Some hundreds of cycles, however slow the machine (the bus says how far it got).
    deadline = time.monotonic() + 120.0
    while not statuses or statuses[-1]["st_cycle"] < 300:
        assert time.monotonic() < deadline, "the session did not reach cycle 300 in 120 s"
        m = bus.recv(timeout=1.0)
        if m is not None:
            d = protocol.decode(m.arbitration_id, m.data)
            (statuses if m.arbitration_id == STATUS else commands).append(d)
    h.kill_plant()
    # 20 cycles x 50 ms of waiting, however loaded the machine, then
    # whatever the queue still holds.
    assert h.wait(timeout_s=120) == EXIT_DEVICES_LOST
    while (m := bus.recv(timeout=0.5)) is not None:
        d = protocol.decode(m.arbitration_id, m.data)
        (statuses if m.arbitration_id == STATUS else commands).append(d)
    fw = h.node_stats()
    last_complete = fw["last_complete_cycle"]
    assert last_complete >= 300
    assert fw["state"] == STATE_SAFE
    assert fw["faults"] & 0x1F == 0x1F       # every device's watchdog bit

    by_cycle = {d["st_cycle"]: d for d in statuses}
    first_safe = min(c for c, d in by_cycle.items() if d["st_state"] == STATE_SAFE)
    assert by_cycle[last_complete]["st_state"] == STATE_STAND
    assert first_safe - last_complete == WATCHDOG_CYCLES
    # After the trip the drives get zero torque (no fresh velocity to damp with).
    safe_counters = {c & 0xFF for c in by_cycle if c >= first_safe}
    tail = commands[-10:]
    assert len(tail) == 10, "no command frames after the trip"
    for d in tail:
        counter = d.get("cmd_l_counter", d.get("cmd_r_counter"))
        assert counter in safe_counters
        assert all(v == 0 for k, v in d.items() if k.startswith("tau_cmd"))
