"""The balance modes beyond the paper, in-process: DCM balance
(--balance dcm) and capture-point stepping (--stepping on), judged on the
plant's truth; and their refusals of bad input."""
import json
import re

import numpy as np
import pytest

from conftest import ROOT, run

HIL = ROOT / ".venv" / "bin" / "biped-hil"


def _inproc(built, out, *args):
    out.mkdir(parents=True, exist_ok=True)
    r = run([built.INPROC_BIN, "--out", out, "--mode", "walk", "--quiet", *args])
    assert r.returncode == 0, r.stderr
    return json.loads((out / "plant.json").read_text()), np.genfromtxt(out / "truth.csv", delimiter=",", names=True)


def test_stepping_without_a_push_keeps_the_walk_to_the_byte(tmp_path, built):
    """30 s, 44 steps: below its deadband the stepping changes nothing, so
    every foothold is the nominal one exactly (0 m from it)."""
    common = ["--duration", "30", "--steps", "44", "--balance", "dcm"]
    p_off, _ = _inproc(built, tmp_path / "off", *common)
    p_on, _ = _inproc(built, tmp_path / "on", *common, "--stepping", "on")
    assert not p_on["fell"] and p_on["model_valid"]
    assert (tmp_path / "on" / "truth.csv").read_bytes() == (tmp_path / "off" / "truth.csv").read_bytes()


def test_a_pushed_robot_steps_where_it_planned_and_walks_on(tmp_path, built):
    """+40 N (twice the paper's 20 N) at the paper's onset, DCM balance,
    stepping and compensation: the pushed swing lands ahead of its nominal
    place by the offset the controller planned from the DCM (within 1.5 cm,
    the landing foot's own settling on its pad), and the robot walks on for
    at least 5 steps."""
    args = ["--duration", "8", "--balance", "dcm", "--stepping", "on", "--comp", "on"]
    plant, pushed = _inproc(built, tmp_path / "pushed", *args, "--push", "40", "--trace",
                            tmp_path / "pushed" / "trace.csv")
    _, nominal = _inproc(built, tmp_path / "nominal", *args)
    assert not plant["fell"] and plant["model_valid"]
    trace = np.genfromtxt(tmp_path / "pushed" / "trace.csv", delimiter=",", names=True)
    # The pushed swing's last planned offset: the last single-support cycle
    # before the double support that follows the push (it may come early).
    k_ds = next(k for k in range(int(1.8 / 0.001), len(trace)) if trace["segment"][k] == 2)
    planned = float(trace["step_delta"][k_ds - 1])
    assert planned > 0.1
    # The landed (left) foot settled 0.1 s after landing, against the support
    # foot at the landing (a long step lifts it at once), both against the
    # unpushed walk's feet at the end of its own double support.
    after, nominal_k = k_ds + 100, int(round(2.3 / 0.001))
    moved = (pushed["foot_l_x"][after] - nominal["foot_l_x"][nominal_k]) - \
            (pushed["foot_r_x"][k_ds - 1] - nominal["foot_r_x"][nominal_k])
    assert moved == pytest.approx(planned, abs=0.015)
    from biped_hil.judge import gait_metrics
    steps_after = [t for t in gait_metrics.step_times(pushed) if t > 2.0]
    assert len(steps_after) >= 5


def test_dcm_balance_alone_keeps_the_true_zmp_off_the_toe_at_15n(tmp_path):
    """The paper's +15 N at its onset (1.8..2.0 s) under the DCM law alone:
    fixed footholds, no compensator. The robot walks on inside the plant's
    model, and the plant's true ZMP in single support proper stays off the
    toe (4.5 cm: the sole's 5 cm less its 5 mm margin), as the sensed one
    does."""
    out = tmp_path / "dcm15"
    r = run([HIL, "run", "--scenario", "push15", "--balance", "dcm", "--comp", "off", "--transport",
             "inprocess", "--out", out, "--quiet"])
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["balance"] == "dcm" and not s["stepping"] and not s["compensation"]
    assert not s["fell"] and s["model_valid"] and s["steps_after_push"] >= 5
    assert s["zmp_true_max_m"] < 0.045 and s["zmp_max_m"] < 0.045
    assert s["time_outside_boundary_s"] > 0.1        # the push took it past the band: the law acted


@pytest.mark.parametrize("args,needle", [
    (["--balance", "zmp"], "--balance must be one of paper, dcm"),
    (["--stepping", "maybe"], "--stepping"),
])
def test_bad_balance_options_exit_2(tmp_path, built, args, needle):
    r = run([HIL, "run", "--out", tmp_path / "bad", "--transport", "inprocess", "--quiet", "--scenario", "walk",
             "--duration", "0.1", *args])
    assert r.returncode == 2 and needle in r.stderr


def test_a_bad_balance_key_exits_2_with_one_line(tmp_path, built):
    sc = tmp_path / "bad.toml"
    sc.write_text('format = 1\n[controller]\nbalance = "lipm"\n')
    r = run([HIL, "run", "--out", tmp_path / "bad", "--transport", "inprocess", "--quiet", "--scenario", sc])
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "'controller.balance' must be one of paper, dcm" in r.stderr


def test_the_binaries_refuse_a_bad_balance(tmp_path, built):
    r = run([built.INPROC_BIN, "--out", tmp_path, "--duration", "0.01", "--balance", "lipm"])
    assert r.returncode == 2 and "--balance needs paper or dcm" in r.stderr
    r = run([built.INPROC_BIN, "--out", tmp_path, "--duration", "0.01", "--dcm-gain", "0.5"])
    assert r.returncode == 2 and "--dcm-gain (dcm.gain) needs 1..10" in r.stderr


def test_a_scenario_selects_the_modes(tmp_path, built):
    sc = tmp_path / "modes.toml"
    sc.write_text('format = 1\n[session]\nduration_s = 2.0\n[controller]\nmode = "walk"\nbalance = "dcm"\n'
                  "stepping = true\n")
    out = tmp_path / "modes"
    r = run([HIL, "run", "--out", out, "--transport", "inprocess", "--quiet", "--scenario", sc])
    assert r.returncode == 0, r.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["balance"] == "dcm" and s["stepping"] is True


@pytest.mark.parametrize("option,value", [
    ("--balance", "dcm"), ("--stepping", "on"), ("--step-timing", "off"), ("--step-gain", "1.2"),
    ("--dcm-gain", "2"), ("--step-length", "0.1"), ("--base-height", "0.56"), ("--base-omega-x", "6"),
])
def test_both_binaries_take_every_controller_option(tmp_path, built, option, value):
    """The controller's options have one home (fw_options.c, their rows): the SocketCAN
    binary takes each as the in-process one does, and refuses a bad value
    with the same line."""
    for binary in (built.FW_BIN, built.INPROC_BIN):
        ok = run([binary, option, value, "--help"])
        assert ok.returncode == 0, (binary, ok.stderr)
        bad = run([binary, option, "x", "--help"])
        assert bad.returncode == 2 and re.search(re.escape(option) + r"( \([\w.]+\))? needs", bad.stderr), \
            (binary, bad.stderr)
