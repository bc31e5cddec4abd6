"""A frame whose E2E CRC is wrong is counted and ignored: the node keeps
standing on the plant's good frames."""
import pytest


@pytest.mark.hil(scenario="stand", duration_s=2.0)
def test_a_frame_with_a_bad_crc_is_counted_and_ignored(hil):
    hil.wait_for("FW_STATUS", lambda s: s["st_cycle"] >= 100, cycles=2000)
    can_id, data = hil.encode("FOOT_FT_L", fz_l=900.0)       # a foot suddenly loaded...
    corrupt = bytes([data[0] ^ 0xFF]) + data[1:]              # ...in a frame that fails its CRC
    hil.send_raw(can_id, corrupt)
    hil.wait_for("FW_STATUS", lambda s: s.get("dg_rx_bad_crc") == 1, cycles=100)
    counters = hil.counters
    assert counters["rx_bad_len"] == counters["rx_out_of_range"] == counters["rx_stale"] == 0
    assert hil.status["st_state"] == hil.choice("st_state", "STAND")
    summary = hil.summary()                                   # the plant's truth: it stood
    assert not summary["fell"] and summary["model_valid"]
