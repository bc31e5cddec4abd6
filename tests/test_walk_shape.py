"""Walks a user can shape, in-process: the controller's options from the
command line of `biped-hil run` (--steps, --mode, --modulation) and the
walk's shape from a scenario's [gait] section (step length, single and
double support, base height), each range checked with a one-line refusal."""
import json

import pytest

from conftest import ROOT, run

HIL = ROOT / ".venv" / "bin" / "biped-hil"


def _run(tmp_path, name, *args):
    out = tmp_path / name
    r = run([HIL, "run", "--out", out, "--transport", "inprocess", "--quiet", *args])
    return r, (json.loads((out / "summary.json").read_text()) if r.returncode in (0, 1) else None)


def test_a_30_s_walk_with_44_steps_walks_the_whole_time(tmp_path, built):
    r, s = _run(tmp_path, "w30", "--scenario", "walk", "--duration", "30", "--steps", "44")
    assert r.returncode == 0, r.stderr
    assert s["steps"] == 44 and not s["fell"] and s["model_valid"]
    assert s["distance_m"] > 44 * 0.11


def test_the_gait_section_shapes_the_walk(tmp_path, built):
    sc = tmp_path / "short.toml"
    sc.write_text('format = 1\n[session]\nduration_s = 8.0\n[controller]\nmode = "walk"\n'
                  "[gait]\nstep_length_m = 0.08\nsingle_support_s = 0.6\ndouble_support_s = 0.15\n"
                  "base_height_m = 0.56\n")
    r, s = _run(tmp_path, "short", "--scenario", sc)
    assert r.returncode == 0, r.stderr
    # A step every 0.75 s after the walk's 1 s start: 9 have landed by 8 s.
    assert s["steps"] == 9 and not s["fell"]
    assert s["distance_m"] == pytest.approx(9 * 0.08, abs=0.02)
    base = json.loads((tmp_path / "short" / "plant.json").read_text())
    assert base["model_valid"] is True


@pytest.mark.parametrize("text,needle", [
    ("format = 1\n[gait]\nbase_height_m = 0.75\n", "'gait.base_height_m' = 0.75 is outside [0.4, 0.7]"),
    ("format = 1\n[gait]\nstep_length_m = -0.1\n", "'gait.step_length_m' = -0.1 is outside"),
    ("format = 1\n[gait]\nsingle_support_s = 0.1\n", "'gait.single_support_s' = 0.1 is outside"),
    ("format = 1\n[gait]\ndouble_support_s = 1.0\n", "'gait.double_support_s' = 1.0 is outside"),
    ("format = 1\n[gait]\nstride_m = 0.1\n", "unknown key 'gait.stride_m'"),
])
def test_bad_gait_keys_exit_2_with_one_line(tmp_path, built, text, needle):
    sc = tmp_path / "bad.toml"
    sc.write_text(text)
    r, _ = _run(tmp_path, "bad", "--scenario", sc)
    assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("args,needle", [
    (["--mode", "run"], "--mode must be one of stand, walk"),
    (["--steps", "2000"], "'--steps' = 2000 is outside [0, 1000]"),
    (["--steps", "x"], "--steps (gait.n_steps) needs an integer"),
    (["--modulation", "maybe"], "--modulation"),
])
def test_bad_controller_options_exit_2(tmp_path, built, args, needle):
    r, _ = _run(tmp_path, "bad", "--scenario", "walk", "--duration", "0.1", *args)
    assert r.returncode == 2 and needle in r.stderr


def test_the_binaries_refuse_a_gait_out_of_range(tmp_path, built):
    r = run([built.INPROC_BIN, "--out", tmp_path, "--duration", "0.01", "--base-height", "0.75"])
    assert r.returncode == 2 and "--base-height (gait.base_z_m) needs 0.4..0.7 m" in r.stderr


def test_the_base_impedance_options_name_the_defaults_exactly(tmp_path, built):
    """--base-omega-x 8 --base-zeta 1 is the default base impedance to the
    byte (K0 = M0·8², exact in floating point); a value out of range is refused."""
    outs = []
    for name, extra in (("default", []), ("named", ["--base-omega-x", "8", "--base-zeta", "1"])):
        out = tmp_path / name
        out.mkdir()
        r = run([built.INPROC_BIN, "--out", out, "--duration", "3", "--mode", "walk", "--quiet", *extra])
        assert r.returncode == 0, r.stderr
        outs.append((out / "truth.csv").read_bytes())
    assert outs[0] == outs[1]
    r = run([built.INPROC_BIN, "--out", tmp_path, "--duration", "0.01", "--base-omega-x", "30"])
    assert r.returncode == 2 and "--base-omega-x (walk_ctrl.base_omega_rad_s.x) needs 0.5..20 rad/s" in r.stderr
