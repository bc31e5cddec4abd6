"""The controller's parameters by name (docs/node.md, "Parameters by name"):
one row of every module set three ways, the node's command line, a
scenario's [controller.set] and `biped-hil run --set`, gives one truth.csv;
the rows' bad names and values are refused in one line. In-process."""
import json
import subprocess
from pathlib import Path

import pytest

from biped_hil.config import scenario
from biped_hil.run import session
from biped_hil.paths import BUILD, ROOT

from conftest import run

HIL = ROOT / ".venv" / "bin" / "biped-hil"

# One settable row per module, each away from its default.
ROWS = {"gait.step_len_m": 0.1, "gait_contact.on_n": 12, "estimator.vel_blend": 0.3, "zmp.total_min_n": 30,
        "stand_ctrl.kp_nm_per_rad": 250, "walk_ctrl.base_zeta": 0.9, "dcm.gain": 4, "step_adjust.deadband_m": 0.03,
        "step_timing.w_time": 2.0,
        "zmp_comp.k_gain": 5, "fw_app.walk_settle_cycles": 250}
DURATION = "2"


def _sets() -> list[str]:
    return [a for name, v in ROWS.items() for a in ("--set", f"{name}={v}")]


def _by_the_node(out: Path) -> Path:
    sc = scenario.load("walk")
    out.mkdir()
    args = session.inproc_args(session.Request(scenario=sc, out=out))
    r = run([BUILD / "biped-inproc", "--out", out, "--quiet", *args, "--duration", DURATION, *_sets()])
    assert r.returncode == 0, r.stderr
    return out


def _by_the_harness(out: Path, *args) -> Path:
    r = run([HIL, "run", "--transport", "inprocess", "--out", out, "--quiet", "--duration", DURATION, *args])
    assert r.returncode == 0, r.stderr
    return out


def test_a_row_of_every_module_set_three_ways_gives_one_truth(built, tmp_path):
    listed = json.loads(run([BUILD / "biped-fw", "--list-params"]).stdout)
    assert {name.split(".")[0] for name in ROWS} == {p["name"].split(".")[0] for p in listed}
    toml = tmp_path / "walk_set.toml"
    toml.write_text((ROOT / "scenarios" / "walk.toml").read_text() + "\n[controller.set]\n" +
                    "".join(f"{name} = {v!r}\n" for name, v in ROWS.items()))
    node = _by_the_node(tmp_path / "node")
    file = _by_the_harness(tmp_path / "file", "--scenario", toml)
    flag = _by_the_harness(tmp_path / "flag", "--scenario", "walk", *_sets())
    plain = _by_the_harness(tmp_path / "plain", "--scenario", "walk")
    truth = (node / "truth.csv").read_bytes()
    assert (file / "truth.csv").read_bytes() == truth and (flag / "truth.csv").read_bytes() == truth
    assert (plain / "truth.csv").read_bytes() != truth
    # The node records what it ran with, and the summary passes it on.
    recorded = json.loads((flag / "summary.json").read_text())["controller"]["params"]
    assert recorded == pytest.approx({**ROWS, "fw_app.walk_at_start": 1})
    assert json.loads((plain / "fw.json").read_text())["params"] == {"fw_app.walk_at_start": 1}


@pytest.mark.parametrize("args,needle", [
    (["--set", "zmp_comp.k_gain=700"], "zmp_comp.k_gain needs 0..600, got '700'"),
    (["--set", "gait.n_steps=2.5"], "gait.n_steps needs an integer 0..1000, got '2.5'"),
    (["--set", "gait.step_len_m=abc"], "gait.step_len_m needs 0..0.3 m, got 'abc'"),
    (["--set", "zmp_comp.no_such_row=1"], "--set: no parameter 'zmp_comp.no_such_row'"),
    (["--set", "zmp_comp.k_gain"], "--set needs NAME=VALUE, got 'zmp_comp.k_gain'"),
    (["--set"], "--set needs NAME=VALUE, got ''"),
    (["--set", "walk_ctrl.dt_s=0.002"], "walk_ctrl.dt_s is derived"),
    (["--steps", "1001"], "--steps (gait.n_steps) needs an integer 0..1000, got '1001'"),
])
def test_a_bad_name_or_value_exits_2_naming_the_row(built, args, needle):
    for binary in (BUILD / "biped-fw", BUILD / "biped-inproc"):
        extra = ["--out", "/nonexistent"] if binary.name == "biped-inproc" else ["--check"]
        r = run([binary, *extra, *args])
        assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.parametrize("body,needle", [
    ('[controller.set]\nzmp_comp.k_gain = 700.0\n', "'controller.set.zmp_comp.k_gain' = 700.0 is outside"),
    ('[controller.set]\nzmp_comp.nope = 1.0\n', "'controller.set.zmp_comp.nope': no such parameter"),
    ('[controller.set]\ngait.n_steps = 2.5\n', "'controller.set.gait.n_steps' must be int"),
    ('[controller.set]\nwalk_ctrl.dt_s = 0.002\n', "derived by the node"),
    ('[controller]\ncomp_gain = 700.0\n', "'controller.comp_gain' = 700.0 is outside [0, 600]"),
])
def test_a_scenarios_bad_row_is_refused_before_anything_runs(built, tmp_path, body, needle):
    toml = tmp_path / "bad.toml"
    toml.write_text("format = 1\n" + body)
    r = run([HIL, "run", "--transport", "inprocess", "--out", tmp_path / "out", "--scenario", toml])
    assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "out").exists()


def test_the_list_is_the_same_json_the_plant_gives(built):
    plant = json.loads(subprocess.run([str(BUILD / "biped-sim"), "--list-params"], capture_output=True,
                                      text=True, check=True).stdout)
    node = json.loads(run([BUILD / "biped-fw", "--list-params"]).stdout)
    assert set(plant[0]) <= set(node[0]) and "settable" in node[0]
    assert len({p["name"] for p in node}) == len(node)


def test_the_bus_ranges_of_the_compensators_setting_are_its_rows(built):
    """FW_CMD sets, and FW_STATUS reports, K_gain and the band: the DBC's
    ranges of those signals are the rows', so what the node takes by name it
    can take and report on the bus (the DBC is the protocol's own source)."""
    from biped_hil.bus import protocol
    listed = json.loads(run([BUILD / "biped-fw", "--list-params"]).stdout)
    rows = {p["name"]: p for p in listed}
    db = protocol.database()
    for message, signal, row in (("FW_CMD", "fc_k_gain", "zmp_comp.k_gain"), ("FW_CMD", "fc_boundary", "zmp_comp.band_m"),
                                 ("FW_STATUS", "st_k_gain", "zmp_comp.k_gain"), ("FW_STATUS", "st_band", "zmp_comp.band_m")):
        s = db.get_message_by_name(message).get_signal_by_name(signal)
        assert (s.minimum, s.maximum) == pytest.approx((rows[row]["min"], rows[row]["max"])), (signal, row)


@pytest.mark.parametrize("args,needle", [
    (["run", "--scenario", "walk", "--transport", "inprocess", "--out", "OUT", "--set", "zmp_comp.k_gain=inf"],
     "needs a finite number"),
    (["param", "set", "zmp_comp.k_gain", "inf", "--key", "KEY"], "VALUE needs a finite number"),
    (["param", "set", "zmp_comp.k_gain", "1e31", "--key", "KEY"], "VALUE needs a finite number"),
    (["param", "get"], "list | get NAME | set NAME VALUE"),
    (["param", "set", "zmp_comp.k_gain", "5"], "PARAM_SET needs the node's key"),
])
def test_the_harness_refuses_a_bad_row_value_in_one_line(built, tmp_path, args, needle):
    from biped_hil.bus import secoc
    secoc.keygen(tmp_path / "key")
    args = [str(tmp_path / "out") if a == "OUT" else str(tmp_path / "key") if a == "KEY" else a for a in args]
    r = run([HIL, *args])
    assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
