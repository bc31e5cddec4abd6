"""The pad model against independent calculations (paper Eq. 14, Table 2),
on build/pad-rig: one foot block on the plant's own PadContact and ODE
stepping. Static penetration against the analytic root of k(p)·p = load,
a drop against a separate numerical integration of the 1-DOF Hunt-Crossley
model, the horizontal spring against F/k_h, and slip above mu·f_z."""
import csv
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from conftest import ROOT, run

RIG = ROOT / "build" / "pad-rig"
G = 9.81
K0, ALPHA, T_PAD, KH, MU = 2.0e4, 0.5, 0.01, 1.5e5, 0.8


def k_of_p(p):
    return K0 * (1.0 + 0.1 * math.tan(math.pi * p / (2.0 * T_PAD)))


def static_penetration(load_n):
    """The secant reading of Eq. 14: k(p)·p = load."""
    return brentq(lambda p: k_of_p(p) * p - load_n, 0.0, 0.999 * T_PAD)


def rig(tmp_path, name, *args):
    out = tmp_path / f"{name}.csv"
    r = run([RIG, "--out", out, *args])
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(out)))
    return {k: np.array([float(row[k]) for row in rows]) for k in rows[0]}


def test_analytic_values_of_the_design():
    # docs/plant.md, "Validation": 16 kg on one foot 6.68 mm, half of it 3.68 mm.
    assert static_penetration(16 * G) == pytest.approx(6.68e-3, abs=0.01e-3)
    assert static_penetration(8 * G) == pytest.approx(3.68e-3, abs=0.01e-3)


@pytest.mark.parametrize("mass_kg", [16.0, 8.0])
@pytest.mark.parametrize("points", [2, 3, 5])
def test_static_penetration_and_weight(tmp_path, built, mass_kg, points):
    # Start inside the pad (5 mm) so the settling overshoot stays clear of the clamp.
    d = rig(tmp_path, "static", "--mass", mass_kg, "--points", points, "--z0", T_PAD - 5e-3,
            "--duration", 4, "--lock-pitch")
    last = slice(-5000, None)   # the last 0.5 s
    expected = static_penetration(mass_kg * G)
    assert np.mean(d["pen"][last]) == pytest.approx(expected, rel=0.02)
    assert np.mean(d["fz"][last]) == pytest.approx(mass_kg * G, rel=0.005)
    assert d["bottomed"][-1] == 0


def hunt_crossley_drop(mass_kg, v0, duration_s):
    """1-DOF reference: a block at the pad surface moving down at v0; all
    the load on one level sole, so the N points act as one of stiffness k0."""
    def rhs(t, y):
        z, vz = y                      # z: rigid sole height above the ground
        p = T_PAD - z
        f = 0.0
        if p > 0.0:
            f = max(0.0, k_of_p(p) * p * (1.0 + 1.5 * ALPHA * (-vz)))
        return [vz, -G + f / mass_kg]
    sol = solve_ivp(rhs, (0.0, duration_s), [T_PAD, v0], method="LSODA", rtol=1e-10, atol=1e-12,
                    max_step=1e-5, dense_output=True)
    t = np.arange(0.0, duration_s, 1e-5)
    return t, sol.sol(t)


def bounce(t, z, vz, t_pad=T_PAD):
    """Rebound velocity at separation and the apex after it."""
    in_contact = z < t_pad
    first = np.argmax(in_contact)
    leave = first + np.argmax(~in_contact[first:])
    apex = np.max(z[leave:])
    return vz[leave], apex - t_pad


@pytest.mark.parametrize("v0", [-0.3, -0.6])
def test_drop_bounce_matches_hunt_crossley(tmp_path, built, v0):
    d = rig(tmp_path, "drop", "--mass", 1.0, "--z0", T_PAD, "--vz0", v0, "--duration", 0.3,
            "--lock-pitch", "--dt", 1e-5)
    sole = d["z"] - 0.02       # the block's CoM is half its 4 cm height above the sole
    v_rig, apex_rig = bounce(d["t"], sole, d["vz"])
    t, (z_ref, vz_ref) = hunt_crossley_drop(1.0, v0, 0.3)
    v_ref, apex_ref = bounce(t, z_ref, vz_ref)
    assert 0 < v_ref < -v0            # it bounces, and the pad dissipates
    assert v_rig == pytest.approx(v_ref, rel=0.03)
    assert apex_rig == pytest.approx(apex_ref, rel=0.03)


def test_horizontal_spring_holds_by_friction(tmp_path, built):
    force = 30.0          # well below mu * 16 kg * g = 126 N
    d = rig(tmp_path, "spring", "--mass", 16.0, "--z0", T_PAD - 6.6e-3, "--force-x", force,
            "--force-start", 1.0, "--duration", 2.5, "--lock-pitch")
    before = np.mean(d["x"][(d["t"] > 0.8) & (d["t"] < 1.0)])
    after = np.mean(d["x"][d["t"] > 2.0])
    assert after - before == pytest.approx(force / KH, rel=0.03)


def test_slips_above_the_friction_limit(tmp_path, built):
    limit = MU * 16.0 * G
    d = rig(tmp_path, "slip", "--mass", 16.0, "--z0", T_PAD - 6.6e-3, "--force-x", 1.3 * limit,
            "--force-start", 1.0, "--duration", 1.5, "--lock-pitch")
    late = d["t"] > 1.2
    # Sliding: the friction force sits at mu*f_z (to the CSV's 9 digits) and the block accelerates.
    assert np.abs(d["fx"][late]) == pytest.approx(MU * d["fz"][late], rel=1e-7)
    assert d["x"][-1] > 0.05 and d["vx"][-1] > 0.5


def test_300_n_pressed_onto_one_point_stays_inside_the_pad(tmp_path, built):
    """A 1 kg foot on one point of the robot's two (k0/2), pressed with
    300 N in all (weight included) ramped over 0.1 s: it stays inside Eq.
    14's range at every step and settles at the law's static root. (The old
    clamp held the force at about 233 N, and the foot sank through.)"""
    press = 300.0 - 1.0 * G
    d = rig(tmp_path, "press", "--mass", 1.0, "--points", 1, "--k0", K0 / 2, "--force-z", -press,
            "--force-ramp", 0.1, "--duration", 0.6, "--lock-pitch", "--dt", 2e-4)
    assert np.max(d["pen"]) < 0.997 * T_PAD and d["bottomed"][-1] == 0
    expected = brentq(lambda p: k_of_p(p) / 2 * p - 300.0, 0.0, 0.9999 * T_PAD)
    assert np.mean(d["pen"][-500:]) == pytest.approx(expected, rel=0.002)
    assert np.mean(d["fz"][-500:]) == pytest.approx(300.0, rel=0.002)


def test_a_point_past_the_law_is_flagged_and_stays_finite(tmp_path, built):
    """The same 300 N applied at once does more work than Eq. 14 can store
    short of t_pad: the point goes past the law's range, which is flagged,
    and the held force keeps every number finite."""
    d = rig(tmp_path, "slam", "--mass", 1.0, "--points", 1, "--k0", K0 / 2, "--force-z", -(300.0 - G),
            "--duration", 0.3, "--lock-pitch", "--dt", 2e-4)
    assert d["bottomed"][-1] == 1 and np.max(d["pen"]) > 0.997 * T_PAD
    assert np.all(np.isfinite(d["pen"])) and np.max(d["pen"]) < 2 * T_PAD
