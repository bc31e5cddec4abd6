"""python-can throws bad frames at the running firmware over vcan0: each is
rejected and counted, the status frames report the counters, and the robot
keeps standing."""
import pytest

from biped_hil.bus import secoc

pytestmark = pytest.mark.hil

LEG_FB_L, IMU, FW_CMD = 0x181, 0x1A0, 0x600
EXPECTED = {"rx_unknown": 4, "rx_bad_len": 2, "rx_bad_crc": 1, "rx_out_of_range": 2, "rx_stale": 2,
            "cmd_accepted": 1, "cmd_forged": 1, "cmd_replayed": 1, "cmd_stale": 1, "cmd_mac_short": 1}


def test_bad_frames_are_rejected_and_counted(hil_session):
    # No frame of this session is lost, so a long feedback timeout costs
    # nothing; a short one lets a machine busy with another session make the
    # plant late, and its late answers would count as stale.
    h = hil_session(duration_s=60, key=True, fb_timeout_ms=20000)
    fb = h.wait_for("LEG_FB_L")                # a frame of an earlier cycle, for replay
    old = fb.data
    cycle = h.wait_for("FW_STATUS", lambda s: s["st_cycle"] > fb.cycle + 50)["st_cycle"]
    # Unknown IDs (FD and classic).
    for can_id in (0x7FF, 0x123, 0x555):
        h.send_raw(can_id, bytes(8))
    h.send_raw(0x7FE, bytes(8), fd=False)
    # Wrong lengths for known IDs.
    h.send_raw(LEG_FB_L, old[:8])
    h.send_raw(IMU, bytes(16))
    # A corrupted payload: the CRC no longer matches.
    corrupt = bytearray(old)
    corrupt[5] ^= 0x40
    h.send_raw(LEG_FB_L, bytes(corrupt))
    # Out of range, with a valid CRC: Fz above its 1500 N limit, pitch beyond pi.
    h.send_raw(*h.encode("FOOT_FT_L", fz_l=1600.0, strict=False))
    h.send_raw(*h.encode("IMU_DATA", imu_pitch=3.2, strict=False))
    # Stale counters: an old frame replayed twice.
    h.send_raw(LEG_FB_L, old)
    h.send_raw(LEG_FB_L, old)
    # Commands: one authentic, then the same again (a replay), one signed
    # with another key (forged), one stamped far from the node's cycle
    # (stale), one cut short of its MAC.
    accepted = h.send("FW_CMD", fc_command=0)
    h.send_raw(*accepted)
    h.send("FW_CMD", key=bytes(16), fc_command=3)
    h.send_raw(*secoc.sign(h.key, {"fc_counter": 21, "fc_command": 3}, cycle + 50000))
    h.send_raw(FW_CMD, h.seal("FW_CMD", fc_command=3)[1][:12])
    # Every multiplexed counter comes round in FW_STATUS within some cycles.
    h.collect("FW_STATUS", cycles=100)
    status, state = h.counters, h.status["st_state"]
    h.stop()
    fw, plant = h.node_stats(), h.plant_stats()
    for name, value in EXPECTED.items():
        assert fw[name] == value, name
        assert status[name] == value, f"status frame: {name}"
    assert fw["state"] == 1 and fw["faults"] == 0 and state == 1
    assert plant["fell"] is False
    assert fw["cycles"] > 100
