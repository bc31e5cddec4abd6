"""python-can throws bad frames at the running firmware over vcan0: each is
rejected and counted, the status frames report the counters, and the robot
keeps standing."""
import time

import pytest

from biped_hil.bus import protocol, secoc

from hilutil import Session, open_bus, send, wait_for

pytestmark = pytest.mark.hil

LEG_FB_L, IMU, FT_L, FW_CMD, STATUS = 0x181, 0x1A0, 0x191, 0x600, 0x300


def read_status_counters(timeout_s=60.0) -> dict:
    """Fresh FW_STATUS frames until every multiplexed counter was seen."""
    names = {0: "rx_unknown", 1: "rx_bad_len", 2: "rx_bad_crc", 3: "rx_out_of_range", 4: "rx_stale",
             5: "fb_missed", 7: "cmd_accepted", 8: "cmd_forged", 9: "cmd_replayed", 10: "cmd_stale",
             11: "cmd_mac_short"}
    seen = {}
    with open_bus([STATUS]) as bus:
        deadline = time.monotonic() + timeout_s
        while len(seen) < len(names) and time.monotonic() < deadline:
            msg = bus.recv(timeout=1.0)
            if msg is None or msg.arbitration_id != STATUS:
                continue
            d = protocol.decode(msg.arbitration_id, msg.data)
            assert "st_diag_sel" in d, f"undecodable status {msg}: {d}"
            sel = d["st_diag_sel"]
            if sel in names:
                seen[names[sel]] = d[next(k for k in d if k.startswith("dg_"))]
            seen_state = d["st_state"]
    seen["state"] = seen_state
    return seen


def test_bad_frames_are_rejected_and_counted(vcan, tmp_path):
    secoc.keygen(tmp_path / "key")
    key = secoc.load_key(tmp_path / "key")
    # No frame of this session is lost, so a long feedback timeout costs
    # nothing; a short one lets a machine busy with another session make the
    # plant late, and its late answers would count as stale.
    s = Session(tmp_path / "bad", duration_s=60, fw_args=["--key", str(tmp_path / "key"), "--fb-timeout-ms", "20000"])
    try:
        with open_bus([LEG_FB_L]) as listen:
            old = bytes(wait_for(listen, LEG_FB_L).data)   # a frame of an earlier cycle, for replay
        time.sleep(0.5)
        with open_bus([STATUS]) as listen:
            cycle = protocol.decode(STATUS, wait_for(listen, STATUS).data)["st_cycle"]
        with open_bus() as bus:
            # Unknown IDs (FD and classic).
            for can_id in (0x7FF, 0x123, 0x555):
                send(bus, can_id, bytes(8))
            send(bus, 0x7FE, bytes(8), fd=False)
            # Wrong lengths for known IDs.
            send(bus, LEG_FB_L, old[:8])
            send(bus, IMU, bytes(16))
            # A corrupted payload: the CRC no longer matches.
            corrupt = bytearray(old)
            corrupt[5] ^= 0x40
            send(bus, LEG_FB_L, bytes(corrupt))
            # Out of range, with a valid CRC: Fz above its 1500 N limit, pitch beyond pi.
            send(bus, *protocol.encode("FOOT_FT_L", {"fz_l": 1600.0}, strict=False))
            send(bus, *protocol.encode("IMU_DATA", {"imu_pitch": 3.2}, strict=False))
            # Stale counters: an old frame replayed twice.
            send(bus, LEG_FB_L, old)
            send(bus, LEG_FB_L, old)
            # Commands: one authentic, then the same again (a replay), one
            # signed with another key (forged), one stamped far from the
            # node's cycle (stale), one cut short of its MAC.
            sender = secoc.Sender(key)
            cmd = sender.command(cycle, fc_command=0)
            send(bus, *cmd)
            send(bus, *cmd)
            send(bus, *secoc.sign(bytes(16), {"fc_counter": 20, "fc_command": 3}, cycle + 1))
            send(bus, *secoc.sign(key, {"fc_counter": 21, "fc_command": 3}, cycle + 50000))
            send(bus, FW_CMD, sender.command(cycle, fc_command=3)[1][:12])
        time.sleep(1.0)
        status = read_status_counters()
    finally:
        fw, plant = s.stop()
    expected = {"rx_unknown": 4, "rx_bad_len": 2, "rx_bad_crc": 1, "rx_out_of_range": 2, "rx_stale": 2,
                "cmd_accepted": 1, "cmd_forged": 1, "cmd_replayed": 1, "cmd_stale": 1, "cmd_mac_short": 1}
    for key, value in expected.items():
        assert fw[key] == value, key
        assert status[key] == value, f"status frame: {key}"
    assert fw["state"] == 1 and fw["faults"] == 0 and status["state"] == 1
    assert plant is not None and plant["fell"] is False
    assert fw["cycles"] > 100
