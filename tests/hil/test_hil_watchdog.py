"""The plant dies mid-session: the firmware reaches SAFE exactly after the
documented number of missed cycles, and then commands zero torque."""
import time

import cantools.logreader
import pytest

from biped_hil import protocol

from hilutil import Session, open_bus, wait_for

pytestmark = pytest.mark.hil

WATCHDOG_CYCLES = 10       # fw_config_default(), docs/firmware.md
STATE_STAND, STATE_SAFE = 1, 2


def test_plant_stop_trips_the_watchdog(vcan, tmp_path):
    s = Session(tmp_path / "wd", duration_s=60, fw_args=["--fb-timeout-ms", "50"], record=True)
    try:
        # Run until the node has completed some hundreds of cycles, however
        # slow the (emulated) machine: the bus says how far it got.
        with open_bus([0x300]) as bus:
            deadline = time.monotonic() + 120.0
            while protocol.decode(0x300, wait_for(bus, 0x300).data)["st_cycle"] < 300:
                assert time.monotonic() < deadline, "the session did not reach cycle 300 in 120 s"
            s.sim.kill()
            s.sim.wait()
            # 10 cycles x 50 ms of waiting: until the node says SAFE on the
            # bus, however loaded the (emulated) machine is, then a second
            # for candump to write what it received.
            deadline = time.monotonic() + 60.0
            while protocol.decode(0x300, wait_for(bus, 0x300).data)["st_state"] != STATE_SAFE:
                assert time.monotonic() < deadline, "the node did not reach SAFE within 60 s of the plant's death"
        time.sleep(1.0)
    finally:
        fw, _ = s.stop()
    last_complete = fw["last_complete_cycle"]
    assert last_complete >= 300
    assert fw["state"] == STATE_SAFE
    assert fw["faults"] & 0x1F == 0x1F       # every device's watchdog bit

    statuses, commands = [], []
    for _, f in cantools.logreader.Parser(open(s.out / "bus.log")).iterlines():
        if f is None:
            continue
        if f.frame_id == 0x300:
            statuses.append(protocol.decode(f.frame_id, f.data))
        elif f.frame_id in (0x101, 0x102):
            commands.append((f.frame_id, protocol.decode(f.frame_id, f.data)))
    by_cycle = {d["st_cycle"]: d for d in statuses}
    first_safe = min(c for c, d in by_cycle.items() if d["st_state"] == STATE_SAFE)
    assert by_cycle[last_complete]["st_state"] == STATE_STAND
    assert first_safe - last_complete == WATCHDOG_CYCLES
    # After the trip the drives get zero torque (no fresh velocity to damp with).
    safe_counters = {c & 0xFF for c in by_cycle if c >= first_safe}
    tail = [d for fid, d in commands[-10:]]
    assert tail, "no command frames after the trip"
    for d in tail:
        counter = d.get("cmd_l_counter", d.get("cmd_r_counter"))
        assert counter in safe_counters
        assert all(v == 0 for k, v in d.items() if k.startswith("tau_cmd"))
