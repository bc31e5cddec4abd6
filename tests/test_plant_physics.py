"""The plant against independent calculations, in-process (docs/plant.md):
weight, energy, momentum, planarity, sub-step convergence, joint
stops, seeded sensor noise, and impossible parameters. Body masses and
inertias are restated here from docs/plant.md, not read from the plant."""
import csv
import json

import numpy as np
import pytest

from biped_hil.studies import convergence
from conftest import ROOT, run

HIL = ROOT / ".venv" / "bin" / "biped-hil"
G = 9.81
MASS = {"base": 10.0, "thigh_l": 1.0, "shank_l": 1.0, "foot_l": 1.0, "thigh_r": 1.0, "shank_r": 1.0, "foot_r": 1.0}
INERTIA = {"base": 10.0 * (0.2 ** 2 + 0.3 ** 2) / 12, "foot_l": (0.1 ** 2 + 0.04 ** 2) / 12,
           "foot_r": (0.1 ** 2 + 0.04 ** 2) / 12,
           **{b: 0.3 ** 2 / 12 for b in ("thigh_l", "shank_l", "thigh_r", "shank_r")}}
WEIGHT = sum(MASS.values()) * G


def session(tmp_path, name, *args):
    out = tmp_path / name
    r = run([HIL, "run", "--out", out, "--transport", "inprocess", "--quiet", *args])
    assert r.returncode in (0, 1), r.stderr
    rows = list(csv.DictReader(open(out / "truth.csv")))
    truth = {k: np.array([float(row[k]) for row in rows]) for k in rows[0]}
    return truth, json.loads((out / "summary.json").read_text()), out


def test_standing_weight_and_planarity(tmp_path, built):
    d, s, _ = session(tmp_path, "stand", "--scenario", "stand", "--duration", 5)
    last = slice(-1000, None)
    assert np.mean(d["fz_l"][last] + d["fz_r"][last]) == pytest.approx(WEIGHT, rel=0.005)
    assert s["max_out_of_plane_m"] < 1e-9


def test_energy_is_conserved_without_contact_or_damping(tmp_path, built):
    d, s, _ = session(tmp_path, "hang", "--scenario", "hang")
    assert d["t"][-1] == pytest.approx(5.0)
    energy = sum(MASS[b] * (0.5 * (d[f"{b}_vx"] ** 2 + d[f"{b}_vz"] ** 2) + G * d[f"{b}_z"]) +
                 0.5 * INERTIA[b] * d[f"{b}_wy"] ** 2 for b in MASS)
    kinetic = sum(0.5 * MASS[b] * (d[f"{b}_vx"] ** 2 + d[f"{b}_vz"] ** 2) + 0.5 * INERTIA[b] * d[f"{b}_wy"] ** 2
                  for b in MASS)
    assert kinetic.max() > 1.0                       # the legs really swing
    assert np.all(d["fz_l"] == 0) and np.all(d["tau_knee_l"] == 0)
    drift = np.max(np.abs(energy - energy[0]))
    assert drift < 1e-3 * energy[0]
    # Stricter: against the swing's own kinetic energy, not the potential offset.
    assert drift < 1e-3 * kinetic.max()


def test_momentum_follows_the_logged_external_forces(tmp_path, built):
    # 8 N at the base CoM stays below the static tipping limit of the feet side by side.
    d, s, _ = session(tmp_path, "push", "--scenario", "stand", "--duration", 3, "--push", 8)
    assert s["fell"] is False and np.max(d["push_fx"]) == pytest.approx(8.0)
    momentum = np.stack([sum(MASS[b] * d[f"{b}_vx"] for b in MASS), sum(MASS[b] * d[f"{b}_vz"] for b in MASS)])
    force = np.stack([d["fx_l"] + d["fx_r"] + d["push_fx"], d["fz_l"] + d["fz_r"] - WEIGHT])
    rate = np.diff(momentum, axis=1) / 1e-3
    err = rate - force[:, 1:]
    assert np.sqrt(np.mean(err ** 2)) < 0.01 * WEIGHT
    assert np.max(np.abs(rate[0])) > 5.0            # the push did move the robot


def test_substep_is_converged(built):
    """The plant's default sub-step against a 0.05 ms reference through a
    hard landing, the 10 s walk and the +20 N push both ways: the same
    outcomes, the same validity, within docs/plant.md's bounds."""
    bounds = convergence.BOUNDS
    n = 5   # plant::Config's default, 0.2 ms
    for case in ("drop", "walk", "push20_on", "push20_off"):
        row = convergence.compare(case, convergence.run_case(case, n),
                                  convergence.run_case(case, convergence.REF_SUBSTEPS))
        assert row["fell"] == row["ref_fell"], case
        assert row["model_valid"], case
        if case == "drop":
            assert row["base_z_mm"] < bounds["drop_base_z_mm"] and row["fz_pct"] < bounds["drop_fz_pct"]
        if case == "walk":
            assert row["base_z_mm"] < bounds["walk_base_z_mm"]
        if "distance_mm" in row:
            assert row["steps"] == row["ref_steps"] and row["distance_mm"] < bounds["distance_mm"], case
        if "fall_time_ms" in row:
            assert row["fall_time_ms"] < bounds["fall_time_ms"], case


def test_the_default_substep_is_the_plants(tmp_path, built):
    out = tmp_path / "s"
    out.mkdir()
    r = run([built.INPROC_BIN, "--out", out, "--duration", "0.01", "--quiet"])
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "plant.json").read_text())["substeps"] == 5


def test_joint_stops_hold(tmp_path, built):
    free, _, _ = session(tmp_path, "free", "--scenario", "hang")
    held, _, _ = session(tmp_path, "held", "--scenario", "hang", "--param", "joint_limits=1")
    assert free["q_knee_r"].min() < -0.5               # without stops the knee bends backwards
    for leg in ("l", "r"):
        assert held[f"q_knee_{leg}"].min() > -0.05 - 0.002
        assert held[f"q_hip_{leg}"].max() < 0.7 + 0.002
        assert held[f"q_ankle_{leg}"].min() > -0.8 - 0.002


def test_noise_is_seeded(tmp_path, built):
    a, _, _ = session(tmp_path, "a", "--scenario", "stand_noisy", "--duration", 1)
    b, _, _ = session(tmp_path, "b", "--scenario", "stand_noisy", "--duration", 1)
    c, _, _ = session(tmp_path, "c", "--scenario", "stand_noisy", "--duration", 1, "--param", "noise_seed=2")
    clean, _, _ = session(tmp_path, "clean", "--scenario", "stand", "--duration", 1)
    assert (tmp_path / "a" / "truth.csv").read_bytes() == (tmp_path / "b" / "truth.csv").read_bytes()
    assert (tmp_path / "a" / "truth.csv").read_bytes() != (tmp_path / "c" / "truth.csv").read_bytes()
    assert not np.array_equal(a["tau_knee_l"], clean["tau_knee_l"])


@pytest.mark.parametrize("text,needle", [
    ("format = 1\n[model]\nbase_mass_kg = -1.0\n", "'model.base_mass_kg' = -1.0 is outside"),
    ("format = 1\n[pad]\npad_thickness_m = 0.0\n", "'pad.pad_thickness_m' = 0.0 is outside"),
    ("format = 1\n[pad]\ncontact_points = 1\n", "'pad.contact_points' = 1 is outside"),
    ("format = 1\n[pad]\nbase_mass_kg = 3.0\n", "unknown key 'pad.base_mass_kg'"),
    ("format = 1\n[sensors]\nnoise_seed = 1.5\n", "'sensors.noise_seed' must be int"),
    ("format = 1\n[initial]\nhang_base = 1\n", "'initial.hang_base' must be bool"),
])
def test_impossible_parameters_in_scenarios(tmp_path, built, text, needle):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    r = run([HIL, "run", "--scenario", path, "--out", tmp_path / "o", "--transport", "inprocess"])
    assert r.returncode == 2 and needle in r.stderr and str(path) in r.stderr


@pytest.mark.parametrize("param,needle", [
    ("base_mass_kg=-1", "is impossible: it needs a value in"),
    ("pad_thickness_m=0", "is impossible"),
    ("q0_knee_l_rad=2.9", "initial knee_l outside its joint stops"),
    ("nosuch=1", "unknown parameter 'nosuch'"),
    ("base_mass_kg", "needs NAME=VALUE"),
])
def test_impossible_parameters_on_the_binaries(tmp_path, built, param, needle):
    for binary in ("biped-inproc", "biped-sim"):
        # biped-sim checks its parameters before it opens the bus, so this
        # holds with or without CAN.
        r = run([built.BUILD / binary, "--out", tmp_path, "--duration", "0.01", "--param", param])
        assert r.returncode == 2, (binary, r.stderr)
        assert needle in r.stderr


def test_true_zmp_recomputed_from_the_logged_wrenches(tmp_path, built):
    """docs/truth.md: a foot's centre of pressure is x_a - (my + z_a·fx)/fz with
    the ankle 0.02 m above the foot's CoM along its up axis."""
    d, _, _ = session(tmp_path, "zmp", "--scenario", "stand", "--duration", 3, "--push", 6)
    cop_sum, fz_sum = 0.0, 0.0
    for leg in ("l", "r"):
        th = d[f"foot_{leg}_pitch"]
        xa = d[f"foot_{leg}_x"] + 0.02 * np.sin(th)
        za = d[f"foot_{leg}_z"] + 0.02 * np.cos(th)
        fz = d[f"fz_{leg}"]
        cop_sum = cop_sum + (xa * fz - (d[f"my_{leg}"] + za * d[f"fx_{leg}"]))
        fz_sum = fz_sum + fz
    loaded = fz_sum > 1.0
    zmp = cop_sum[loaded] / fz_sum[loaded]
    # Each wrench is an average over the cycle's sub-steps, taken about the
    # moving ankle: the recomputation agrees to a fraction of a millimetre.
    assert np.max(np.abs(zmp - d["zmp_x_true"][loaded])) < 2e-4
    assert np.ptp(d["zmp_x_true"][loaded]) > 0.005     # the push moved it


def test_a_body_below_the_ground_is_a_fall(tmp_path, built):
    # Released with the base 0.2 m up, the shanks start inside the floor.
    _, s, _ = session(tmp_path, "sunk", "--scenario", "stand", "--duration", 0.05,
                      "--param", "start_on_ground=0", "--param", "base_z0_m=0.2")
    assert s["fell"] is True and s["fall_reason"].startswith("body_contact:")
    assert s["fall_time_s"] == pytest.approx(0.001)


def test_model_validity_flags(tmp_path, built):
    """plant.json and summary.json say whether the run stayed inside the
    plant's model (docs/plant.md): a 1 cm drop does, an 8 cm drop bottoms
    the pad out, legs swinging freely into their stops crash them."""
    _, soft, _ = session(tmp_path, "drop", "--scenario", "drop", "--duration", 1)
    assert soft["model_valid"] is True and soft["model_invalid_reasons"] == []
    assert 0.009 < max(soft["pad_max_penetration_m"].values()) < 0.997 * 0.01
    assert soft["pad_bottomed_s"] == {"l": 0.0, "r": 0.0}

    d, hard, out = session(tmp_path, "drop_hard", "--scenario", "drop_hard")
    assert hard["model_valid"] is False and hard["model_invalid_reasons"] == ["pad_bottomed"]
    assert min(hard["pad_bottomed_s"].values()) > 0 and max(hard["pad_max_penetration_m"].values()) > 0.00997
    assert d["pad_bottomed"][-1] == 1
    assert json.loads((out / "plant.json").read_text())["model_valid"] is False

    _, swing, _ = session(tmp_path, "stops", "--scenario", "hang", "--param", "joint_limits=1")
    assert swing["model_invalid_reasons"] == ["joint_stop_torque"] and swing["joint_stop_max_torque_nm"] > 100
