"""The ZMP compensator and the touchdown impedance law in Q16.16 (make q16:
the same sources with REAL_Q16, firmware/core/qreal.h) against their float
build. A Q16.16 result may differ from the float one by what its
quantization propagates to, and no more: the bounds below are first-order
error propagation of 2^-16 on each rounded input and intermediate, not
widened tolerances. In closed loop the paper's five cases must end the
same way with ZMP peaks within 1 mm."""
import json
import os
import subprocess

import numpy as np
import pytest

from bindings import zmp_comp as zc
from biped_hil import paths

from conftest import run

LSB = 2.0 ** -16
M0, DEN_MIN = 13.0, 0.01          # zc_params_default: m0 and the denominators' floor
CAP, DT = 0.1, 0.001              # walk_params_default: the damping cap and the period
D_MAX = CAP / DT                  # the capped damping rate D


def _q16_rel_error(x: float) -> float:
    """The relative error of a parameter rounded to Q16.16."""
    return abs(round(x / LSB) * LSB - x) / x


# A floored denominator is the floor as Q16.16 rounds it, and e_acc scales
# with its inverse; the damping cap likewise scales a capped damping.
REL_DEN = 2 * _q16_rel_error(DEN_MIN)
REL_CAP = 2 * _q16_rel_error(CAP)


@pytest.fixture(scope="module")
def q16():
    if not (paths.BUILD / "q16" / "libfwapp.so").exists():
        pytest.fail("build/q16 is missing: run 'make q16'")
    assert zc.is_q16(True) and not zc.is_q16(False)


def _random_state(rng, singular):
    kw = dict(zmp_rel=rng.uniform(-0.08, 0.08), base_rel=rng.uniform(-0.06, 0.06), base_xdd=rng.uniform(-5, 5),
              base_z=rng.uniform(0.5, 0.62), swing_rel=rng.uniform(-0.2, 0.2), swing_z=rng.uniform(0.3, 0.6),
              swing_xdd=rng.uniform(-20, 20), swing_zdd=rng.uniform(-10, 10), fz_total=rng.uniform(0, 400),
              single_support=1)
    b = 0.035 if kw["zmp_rel"] > 0 else -0.035
    if singular == "base_at_boundary":
        kw["base_rel"] = b + rng.uniform(-0.004, 0.004)
    elif singular == "zmp_at_base":
        kw["base_rel"] = kw["zmp_rel"] + rng.uniform(-0.004, 0.004)
    elif singular == "unloaded":
        kw["fz_total"] = rng.uniform(0.0, 1e-3)
    return kw, b


def _both_builds(form, seed, singular, n=2000):
    """Random states through e_acc of both builds: (state, boundary,
    (e, flags) of float, (e, flags) of Q16.16)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        kw, b = _random_state(rng, singular)
        yield kw, b, zc.e_acc(form, b, **kw), zc.e_acc(form, b, q16=True, **kw)


@pytest.mark.parametrize("singular", [None, "base_at_boundary", "zmp_at_base", "unloaded"])
def test_e_acc_of_the_force_form_is_the_float_one_within_its_quantization(q16, singular):
    for kw, b, (ef, ff), (eq, fq) in _both_builds(zc.FORCE, 16, singular):
        d = max(abs(b - kw["base_rel"]), DEN_MIN)
        # e = F (x_z - x_b) / (m0 d): two rounded positions in the numerator,
        # two in d, the rounded product (over m0 d) and quotient.
        tol = 3 * LSB * ((kw["fz_total"] + 1) / (M0 * d) + abs(ef) / d) + REL_DEN * abs(ef) + 4 * LSB
        if abs(b - kw["base_rel"]) < 2 * LSB:
            # At the singularity to within Q16.16's resolution the floor's
            # sign is the sign of a rounding: the magnitude is defined.
            ef, eq = abs(ef), abs(eq)
        assert abs(eq - ef) <= tol, (kw, ef, eq)
        if abs(abs(b - kw["base_rel"]) - DEN_MIN) > 4 * LSB:     # not at the floor's edge
            assert fq == ff


@pytest.mark.parametrize("singular", [None, "base_at_boundary", "zmp_at_base"])
def test_e_acc_of_eq12_is_the_float_one_within_its_quantization(q16, singular):
    for kw, b, (ef, _), (eq, _) in _both_builds(zc.EQ12, 12, singular):
        d_b = max(abs(b - kw["base_rel"]), DEN_MIN)
        d_z = max(abs(kw["zmp_rel"] - kw["base_rel"]), DEN_MIN)
        den = M0 * d_b * d_z
        if abs(ef) > 3e4:
            assert eq == pytest.approx(np.sign(ef) * 32768.0, rel=1e-3)   # saturated, same sign
            continue
        # e = N / D, N = (x_b - x_z) num, D = m0 d_b d_z: every rounded
        # input and product (LSB / 2 each) through first-order propagation.
        num = (M0 * kw["base_xdd"] * kw["base_z"] +
               3.0 * ((kw["swing_zdd"] + 9.81) * (kw["base_rel"] - kw["swing_rel"]) + kw["swing_xdd"] * kw["swing_z"]))
        d_num = 2 * LSB * (M0 * (abs(kw["base_xdd"]) + kw["base_z"]) +
                           3.0 * (abs(kw["swing_zdd"] + 9.81) + abs(kw["base_rel"] - kw["swing_rel"]) +
                                  abs(kw["swing_xdd"]) + kw["swing_z"]) + 8)
        d_n = 2 * LSB * abs(num) + abs(b - kw["zmp_rel"]) * d_num + LSB
        tol = d_n / den + abs(ef) * (2 * LSB / d_b + 2 * LSB / d_z + 2 * LSB / den) + 2 * REL_DEN * abs(ef) \
            + 4 * LSB
        if min(abs(b - kw["base_rel"]), abs(kw["zmp_rel"] - kw["base_rel"])) < 2 * LSB:
            ef, eq = abs(ef), abs(eq)          # a floored sign, as above
        assert abs(eq - ef) <= tol, (kw, ef, eq)


def test_the_compensators_offset_in_q16_follows_the_float_one(q16):
    """Out of the band and back, five times: the offset both builds
    integrate stays within 0.1 mm; a ZMP within a step of the band's edge
    may switch one cycle apart, which moves dz'' for that cycle only."""
    cf, cq = zc.Compensator(), zc.Compensator(q16=True)
    t = np.arange(4000) * 1e-3
    zmp = 0.03 + 0.02 * np.sin(2 * np.pi * 1.3 * t)
    switched_apart = 0
    for k in range(t.size):
        kw = dict(zmp_rel=zmp[k], base_rel=0.01 + 0.01 * np.sin(2 * np.pi * 0.9 * t[k]), fz_total=160.0,
                  single_support=1)
        a, b = cf.step(**kw), cq.step(**kw)
        assert abs(a["dz"] - b["dz"]) < 1e-4, k
        assert abs(a["dzd"] - b["dzd"]) < 5e-3, k
        switched_apart += a["mode"] != b["mode"]
        # Braking into the height range, dz'' = (sqrt(2 a_max (dz_max - dz)) - dz') / T
        # turns one LSB of dz near the bound into m/s^2: there the offset
        # itself is what the two builds share.
        if a["mode"] == b["mode"] and not (a["flags"] | b["flags"]) & zc.REACH:
            assert abs(a["dzdd"] - b["dzdd"]) < 0.05 + 1e-3 * abs(a["dzdd"]), k
    assert switched_apart <= 6


def test_the_touchdown_impedance_law_in_q16_is_the_float_one(q16):
    """The x and z axes' mobilities (0.05..5 per kg). The pitch axis's
    K x mobility passes Q16.16's range (docs/fixed_point.md)."""
    rng = np.random.default_rng(4)
    for _ in range(2000):
        kw = dict(stiffness=rng.choice([2000.0, 20.0]), zeta=rng.choice([0.7, 50.0]), mobility=rng.uniform(0.05, 5),
                  damping_cap=0.1, dt=0.001, pressing=int(rng.integers(0, 2)), x=rng.uniform(-0.1, 0.1),
                  x_ref=rng.uniform(-0.1, 0.1), v=rng.uniform(-1, 1), v_ref=rng.uniform(-1, 1),
                  a_ref=rng.uniform(-10, 10), f0=rng.uniform(-50, 50))
        f, q = zc.foot_axis(**kw), zc.foot_axis(q16=True, **kw)
        mob = kw["mobility"]
        assert q["capped"] == f["capped"] or abs(2 * kw["zeta"] * np.sqrt(kw["stiffness"] * mob) - 100) < 0.5
        # Lambda = 1 / mobility: the rounded mobility (LSB / 2), and the quotient's rounding.
        assert q["mass"] == pytest.approx(f["mass"], rel=LSB / mob, abs=2 * LSB)
        assert q["damping"] == pytest.approx(f["damping"], rel=2 * LSB / mob + REL_CAP, abs=4 * LSB)
        # Positions to LSB / 2 times K (and K mobility), velocities times D
        # (at most D_MAX) and B, the products' and sums' roundings.
        tol = 3 * LSB * (kw["stiffness"] * (1 + mob) + f["damping"] + D_MAX) + REL_CAP * abs(f["acc"] + f["force"])
        assert abs(q["acc"] - f["acc"]) <= tol and abs(q["force"] - f["force"]) <= tol, (kw, f, q)


PAPER_CASES = [("walk", "on"), ("push15", "on"), ("push15", "off"), ("push20", "on"), ("push20", "off")]


def _paper_case(tmp_path, build, scenario, comp):
    out = tmp_path / f"{build}-{scenario}-{comp}"
    env = dict(os.environ, BIPED_HIL_INPROC=str(paths.BUILD / build / "biped-inproc"))
    r = run([paths.VENV_BIN / "biped-hil", "run", "--scenario", scenario, "--comp", comp, "--transport",
             "inprocess", "--duration", "6", "--out", out, "--quiet"], env=env)
    assert r.returncode in (0, 1), r.stderr          # 1: the robot fell
    s = json.loads((out / "summary.json").read_text())
    assert r.returncode == int(s["fell"])
    return s


@pytest.mark.parametrize("scenario,comp", PAPER_CASES)
def test_the_paper_cases_in_q16_end_as_in_float_with_zmp_peaks_within_1mm(q16, tmp_path, scenario, comp):
    f = _paper_case(tmp_path, "", scenario, comp)
    q = _paper_case(tmp_path, "q16", scenario, comp)
    assert q["fell"] == f["fell"] and q["model_valid"] == f["model_valid"]
    assert q["steps_after_push"] == f["steps_after_push"]
    for key in ("zmp_max_m", "zmp_min_m", "zmp_true_max_m", "zmp_true_min_m"):
        assert abs(q[key] - f[key]) <= 0.001, (key, f[key], q[key])


def _div_round(n: int, d: int) -> int:
    """n / d rounded to nearest, halves away from zero, in exact integers."""
    mag = (2 * abs(n) + abs(d)) // (2 * abs(d))
    return mag if (n < 0) == (d < 0) else -mag


def test_the_q16_division_rounds_as_its_contract_says(built):
    """qr_div_round (qreal.h) against exact integer arithmetic, over each of
    its paths: both operands within 32 bits, a divisor below 2^16, and the
    shift and subtract for the rest; ties, signs, a dividend below the
    divisor and the callers' extremes (a Q16.16 times 2^16, times 2^31)."""
    import ctypes
    import random
    from bindings import lib
    f = lib(q16=True).qr_div_round
    f.restype, f.argtypes = ctypes.c_int64, [ctypes.c_int64, ctypes.c_int64]
    rng = random.Random(7)
    cases = [(5, 2), (-5, 2), (5, -2), (-5, -2), (7, 2), (3, 7), (0, 9), (1, 2 ** 31 - 1),
             ((2 ** 31 - 1) << 31, 1), (-(2 ** 31) << 31, 3), ((2 ** 31 - 1) << 16, -(2 ** 31)), (2 ** 40, 65535),
             (2 ** 48 - 1, 65535), (2 ** 48, 65535), (2 ** 32, 2 ** 32 - 1)]
    for _ in range(20000):
        n = rng.randrange(-2 ** 31, 2 ** 31) << rng.choice((0, 16, 31))
        d = rng.choice((rng.randrange(1, 2 ** 16), rng.randrange(1, 2 ** 31))) * rng.choice((1, -1))
        cases.append((n, d))
    for n, d in cases:
        assert f(n, d) == _div_round(n, d), (n, d)
