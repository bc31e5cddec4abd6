"""The node's watchdog: when the plant goes silent, the node goes to SAFE
within its watchdog's cycles and says which devices it lost."""
import pytest

WATCHDOG_CYCLES = 10        # missed cycles that trip SAFE: set by name on the node below
ALL_DEVICES = 0x1F          # st_faults: both drives, both feet and the IMU


# A short feedback wait: each silent cycle costs the node that long.
@pytest.mark.hil(scenario="stand", fb_timeout_ms=50, node_params={"fw_app.watchdog_cycles": WATCHDOG_CYCLES})
def test_the_node_goes_safe_when_the_plant_goes_silent(hil):
    stand = hil.choice("st_state", "STAND")
    hil.wait_for("FW_STATUS", lambda s: s["st_state"] == stand and s["st_cycle"] >= 200, cycles=2000)
    hil.kill_plant()
    safe = hil.choice("st_state", "SAFE")
    # Each device is lost when its own frames stop: the plant may die between two of one cycle.
    hil.wait_for("FW_STATUS", lambda s: s["st_state"] == safe and s["st_faults"] & ALL_DEVICES == ALL_DEVICES,
                 cycles=WATCHDOG_CYCLES + 10)            # + the cycles still in flight
