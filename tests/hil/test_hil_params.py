"""The node's parameters over the bus (docs/node.md, "Parameters on the
bus"): `biped-hil param get|set|list` against a live SocketCAN session.
A SET is taken in STANDBY with the key; refused out of range, on a derived
row, with another key, and once the node stands, each refusal answered
with its reason and counted."""
import subprocess

import pytest

from biped_hil import paths
from biped_hil.bus import secoc

pytestmark = pytest.mark.hil

HIL = paths.ROOT / ".venv" / "bin" / "biped-hil"


def _param(*args, key=None):
    cmd = [str(HIL), "param", *args, "--iface", "vcan0", *(["--key", str(key)] if key else [])]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180)


def test_a_row_is_read_and_set_by_name_on_a_live_node_in_standby_only(hil_session, tmp_path):
    secoc.keygen(tmp_path / "other")
    h = hil_session(duration_s=600, plant_params={"hang_base": 1}, key=True, autostart=False, fb_timeout_ms=20000)
    key = h.req.key
    got = _param("get", "zmp_comp.k_gain")
    assert got.returncode == 0 and got.stdout.strip() == "zmp_comp.k_gain = 3", got.stderr
    done = _param("set", "zmp_comp.k_gain", "5", key=key)
    assert done.returncode == 0 and done.stdout.strip() == "zmp_comp.k_gain = 5", done.stderr
    assert _param("get", "zmp_comp.k_gain").stdout.strip() == "zmp_comp.k_gain = 5"
    refusals = {("zmp_comp.k_gain", "700"): "OUT_OF_RANGE", ("walk_ctrl.dt_s", "0.002"): "DERIVED",
                ("gait.n_steps", "2.5"): "NOT_WHOLE", ("fw_app.foot.toe_m", "0.03"): "FOOT"}
    for (name, value), why in refusals.items():
        r = _param("set", name, value, key=key)
        assert r.returncode == 1 and f"refused: {why}" in r.stdout, (name, r.stdout, r.stderr)
    forged = _param("set", "zmp_comp.k_gain", "4", key=tmp_path / "other")
    assert forged.returncode == 1 and "refused: UNAUTHENTIC" in forged.stdout
    assert _param("set", "zmp_comp.k_gain", "4").returncode == 2          # no key: a usage error
    assert h.status["st_state"] == h.choice("st_state", "STANDBY")
    h.send("FW_CMD", fc_command=h.choice("fc_command", "STAND"))
    h.wait_for("FW_STATUS", lambda s: s["st_state"] == h.choice("st_state", "STAND"))
    walking = _param("set", "zmp_comp.k_gain", "4", key=key)
    assert walking.returncode == 1 and "refused: NOT_STANDBY" in walking.stdout
    assert _param("get", "zmp_comp.k_gain").stdout.strip() == "zmp_comp.k_gain = 5"
    h.stop()
    fw = h.node_stats()
    assert fw["param_set"] == 1 and fw["param_refused"] == 6 and fw["param_got"] == 3, fw
    assert fw["params"]["zmp_comp.k_gain"] == 5 and fw["cmd_forged"] == 1
    # The exchange on the wire, as candump recorded it.
    log = (h.bus_log_path).read_text().splitlines()
    exchange = [line for line in log if len(line.split()) == 3 and line.split()[2][:3] in ("610", "611", "301")]
    assert {line.split()[2][:3] for line in exchange} == {"610", "611", "301"}
    print("candump -L of the parameter exchange:\n" + "\n".join(exchange[:8]))
