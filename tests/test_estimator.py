"""The firmware's sensed ZMP (firmware/core/zmp.c) and base state estimator
(firmware/core/estimator.c) against the plant's ground truth.

In-process sessions give truth.csv (body states, foot wrenches, zmp_x_true,
joint states; docs/truth.md) and bus.log (the sensor frames the firmware
receives). The references are the plant's own numbers, never the C code:
- the sensed ZMP from the truth wrenches and the true ankles against
  zmp_x_true, which the plant computes from its contact points;
- the estimator fed the truth joints, the truth base pitch and rate and an
  IMU specific force made here from the truth base velocity, against the
  truth base state; its error is then split into the one thing its model
  leaves out, the stance ankle's motion on the pad;
- the same from the quantised bus frames, the firmware's real inputs.

Geometry restated from docs/plant.md: the ankle is 0.02 m above the foot's
CoM along the foot's up axis (sin th, cos th), the rigid sole 0.04 m below
the ankle, the unloaded pad's surface at z = 0.01 m."""
import csv
import math

import numpy as np
import pytest

from bindings import estimator as est
from conftest import ROOT, run

HIL = ROOT / ".venv" / "bin" / "biped-hil"
G = 9.81
DT = 1e-3
POSTURE = [-0.3, 0.6, -0.3] * 2          # the plant's default q0 (docs/plant.md, stand_ctrl)
ANKLE_ABOVE_FOOT_COM = 0.02
ANKLE_HEIGHT = 0.04
PAD = 0.01
ANKLE_REST_Z = PAD + ANKLE_HEIGHT       # the ankle of a flat foot on the unloaded pad
JOINTS = ("hip_l", "knee_l", "ankle_l", "hip_r", "knee_r", "ankle_r")
HALF_WEIGHT_SINK = 3.68e-3              # docs/plant.md: static pad compression under 8 kg
SETTLED = 0.3                           # s: the start-up settle onto the pad is over (docs/plant.md: ~50 ms)
BUS_IDS = {0x181, 0x182, 0x191, 0x192, 0x1A0}   # LEG_FB_L/R, FOOT_FT_L/R, IMU_DATA


# ---------------------------------------------------------------- sessions

def _session(tmp_path_factory, name, *args):
    out = tmp_path_factory.mktemp(name)
    r = run([HIL, "run", "--out", out, "--transport", "inprocess", "--quiet", *args])
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(out / "truth.csv")))
    truth = {k: np.array([float(row[k]) for row in rows]) for k in rows[0]}
    return truth, _bus_sensors(out / "bus.log")


def _bus_sensors(path):
    """The decoded feedback frames of each cycle (candump -L lines, one
    block per SYNC): block k carries the samples taken after the plant
    integrated cycle k, i.e. truth row k."""
    from biped_hil.bus import candump, protocol
    blocks = []
    for cid, data in candump.read(path).frames():
        if cid == 0x80:
            blocks.append({})
        elif cid in BUS_IDS:
            blocks[-1].update(protocol.decode(cid, data))
    return {k: np.array([b[k] for b in blocks], dtype=float) for k in blocks[0]}


@pytest.fixture(scope="module")
def stand(tmp_path_factory, built):
    """Standing, pushed with 6 N from 1.8 to 2.0 s (below the ~9 N tipping
    limit of docs/plant.md): the ZMP and the feet move."""
    return _session(tmp_path_factory, "stand", "--scenario", "stand", "--duration", 3, "--push", 6)


@pytest.fixture(scope="module")
def drop(tmp_path_factory, built):
    """Released 1 cm above the pad: 45 ms of flight, a landing that bottoms
    the pad, the settle."""
    return _session(tmp_path_factory, "drop", "--scenario", "drop", "--duration", 1.5)


# ---------------------------------------------------------------- helpers

def true_ankle(d, leg):
    th = d[f"foot_{leg}_pitch"]
    return (d[f"foot_{leg}_x"] + ANKLE_ABOVE_FOOT_COM * np.sin(th),
            d[f"foot_{leg}_z"] + ANKLE_ABOVE_FOOT_COM * np.cos(th))


def true_ankle_velocity(d, leg):
    """The foot's CoM velocity plus w x r, r the CoM-to-ankle offset."""
    th, w = d[f"foot_{leg}_pitch"], d[f"foot_{leg}_wy"]
    return (d[f"foot_{leg}_vx"] + w * ANKLE_ABOVE_FOOT_COM * np.cos(th),
            d[f"foot_{leg}_vz"] - w * ANKLE_ABOVE_FOOT_COM * np.sin(th))


def imu_from_truth(d):
    """Specific force a - g of the base over each cycle, from the finite
    difference of the truth velocity, in the base frame fwd = (cos, -sin),
    up = (sin, cos) at the end-of-cycle pitch: what the plant's IMU model
    does (the robot starts at rest, so the velocity before row 0 is 0)."""
    v = np.stack([d["base_vx"], d["base_vz"]], axis=1)
    a = np.diff(np.vstack([np.zeros(2), v]), axis=0) / DT
    sfx, sfz = a[:, 0], a[:, 1] + G
    th = d["base_pitch"]
    return sfx * np.cos(th) - sfz * np.sin(th), sfx * np.sin(th) + sfz * np.cos(th)


def inputs_from_truth(d):
    ax, az = imu_from_truth(d)
    return np.stack([d[f"q_{j}"] for j in JOINTS] + [d[f"qd_{j}"] for j in JOINTS] +
                    [d["base_pitch"], d["base_wy"], ax, az, d["fz_l"], d["fz_r"]], axis=1)


def inputs_from_bus(b):
    return np.stack([b[f"q_{j}"] for j in JOINTS] + [b[f"qd_{j}"] for j in JOINTS] +
                    [b["imu_pitch"], b["imu_pitch_rate"], b["imu_ax"], b["imu_az"], b["fz_l"], b["fz_r"]], axis=1)


def feet_from(d, ankles):
    """(n, 2, 5) zmp_sense input from the truth (or bus) wrenches and the given ankles."""
    return np.stack([np.stack([d[f"fx_{leg}"], d[f"fz_{leg}"], d[f"my_{leg}"], *ankles[leg]], axis=1)
                     for leg in "lr"], axis=1)


def run_estimator(inputs, support, **params):
    return est.Estimator(POSTURE, 0.0, **params).run(inputs, support)


def errors(o, d):
    return {"x": o["base_x"] - d["base_x"], "z": o["base_z"] - d["base_z"],
            "vx": o["vx"] - d["base_vx"], "vz": o["vz"] - d["base_vz"]}


def one_foot(fx, fz, my, xa, za):
    return [fx, fz, my, xa, za]


# ---------------------------------------------------------------- sensed ZMP

def test_sensed_zmp_is_the_plants_true_zmp(stand, drop):
    """zmp_sense on the truth wrenches and the true ankles against
    zmp_x_true. They differ only because each wrench is an average over the
    cycle's ten sub-steps, taken about the moving ankle, while the ankle
    position is the end-of-cycle one: measured 8.6e-5 m standing and
    1.6e-4 m on the drop's landing (the ankle moving fastest), so 2e-4 m,
    the bound tests/test_plant_physics.py puts on the same recomputation."""
    for d, _ in (stand, drop):
        z = est.zmp_sense(feet_from(d, {leg: true_ankle(d, leg) for leg in "lr"}))
        fz_total = d["fz_l"] + d["fz_r"]
        defined = ~np.isnan(d["zmp_x_true"])
        # Valid exactly where the load reaches the 20 N threshold; the plant
        # defines its ZMP from 1 N, so ours is never valid where it is not.
        assert np.array_equal(z["valid"], fz_total >= 20.0)
        assert not np.any(z["valid"] & ~defined)
        assert not np.any(z["saturated"]) and not np.any(z["bad_input"])
        err = z["x"][z["valid"]] - d["zmp_x_true"][z["valid"]]
        assert np.max(np.abs(err)) < 2e-4
        assert np.sqrt(np.mean(err ** 2)) < 5e-5
    d, _ = stand
    # The push really moved it: a few mm ahead of the ankles, 2 cm under the push.
    assert np.ptp(d["zmp_x_true"][d["t"] > SETTLED]) > 0.005


def test_sensed_zmp_in_the_firmware_pipeline(stand):
    """What the controller will compute: the bus's quantised wrenches with
    the estimator's ankles. Rigid-foot model: the estimated ankle is 3.7 mm
    too high (the pad's sink) and up to 3.3 mm off in x (the foot's tilt);
    the height enters only as dz * fx / fz, and the x error shifts the
    ankle and the ZMP alike, so the ZMP relative to the support ankle, what
    the compensator's band check uses, stays within a fraction of a mm."""
    d, b = stand
    o = run_estimator(inputs_from_bus(b), est.SUPPORT_BOTH)
    z = est.zmp_sense(feet_from(b, {leg: (o[f"ankle_x_{leg}"], o[f"ankle_z_{leg}"]) for leg in "lr"}))
    ok = z["valid"] & (d["t"] > SETTLED)
    assert np.all(z["valid"][d["t"] > SETTLED])
    xl_true, _ = true_ankle(d, "l")
    rel_true = d["zmp_x_true"] - xl_true
    rel = np.array([est.zmp_relative(x, v, a) for x, v, a in zip(z["x"], z["valid"], o["ankle_x_l"])])
    err_rel = rel[ok] - rel_true[ok]
    err_abs = z["x"][ok] - d["zmp_x_true"][ok]
    print(f"ZMP from the bus and the estimated ankles: relative {np.max(np.abs(err_rel)):.2e} m, "
          f"absolute {np.max(np.abs(err_abs)):.2e} m")
    # Measured 2.2e-4 m relative (F/T quantisation 2e-3 N.m / 78 N = 2.6e-5
    # per foot, and 3.7 mm * fx / fz), 3.2e-3 m absolute (the ankle's tilt
    # displacement, which the estimate does not see).
    assert np.max(np.abs(err_rel)) < 5e-4
    assert np.max(np.abs(err_abs)) < 4e-3
    # Past the centred foot's boundary (3.5 cm) as the truth is, wherever
    # the truth is not within the error of it: the push takes the ZMP up to
    # 4.8 cm ahead of the ankles.
    past, true_past = rel[ok] > 0.035, rel_true[ok] > 0.035
    clear = np.abs(rel_true[ok] - 0.035) > 5e-4
    assert np.array_equal(past[clear], true_past[clear])
    assert np.sum(past) > 50 and np.sum(~past) > 1000


def test_zmp_degenerate_cases_stay_bounded_and_flagged():
    xa_l, xa_r, za = 0.10, -0.10, 0.046
    # No load at all: undefined, the midpoint of the ankles as a placeholder.
    z = est.zmp_sense([one_foot(0, 0, 0, xa_l, za), one_foot(0, 0, 0, xa_r, za)])
    assert not z["valid"] and z["x"] == pytest.approx(0.0, abs=1e-7) and z["feet"] == 0
    # One foot in the air, its sensor reading a moment without load (an
    # offset): the ZMP is the other foot's CoP, exactly.
    z = est.zmp_sense([one_foot(3.0, 150.0, -1.5, xa_l, za), one_foot(0.5, 1.0, 0.7, xa_r, za)])
    cop_l = xa_l - (-1.5 + za * 3.0) / 150.0
    assert z["valid"] and z["feet"] == 1 and z["x"] == pytest.approx(cop_l, abs=1e-7)
    assert z["cop_r"] == pytest.approx(xa_r) and z["fz_total"] == pytest.approx(150.0)
    # Lift-off: 15 N in all is below the 20 N threshold.
    z = est.zmp_sense([one_foot(0, 10.0, 0.1, xa_l, za), one_foot(0, 5.0, 0.0, xa_r, za)])
    assert not z["valid"] and z["feet"] == 3 and abs(z["x"]) < 0.2
    # Just above the per-foot threshold the foot counts, just below it does
    # not: the jump is its load over the total times the ankles' distance.
    a = est.zmp_sense([one_foot(0, 100.0, 0, xa_l, za), one_foot(0, 2.1, 0, xa_r, za)])
    b = est.zmp_sense([one_foot(0, 100.0, 0, xa_l, za), one_foot(0, 1.9, 0, xa_r, za)])
    assert a["feet"] == 3 and b["feet"] == 1
    assert abs(a["x"] - b["x"]) <= 2.1 / 102.1 * (xa_l - xa_r) + 1e-6
    # A moment no unilateral contact can produce (its CoP 2 m behind the
    # heel): held at the sole's edge plus the 1 cm margin, flagged.
    z = est.zmp_sense([one_foot(0, 10.0, 20.0, xa_l, za), one_foot(0, 50.0, 0, xa_r, za)])
    assert z["saturated"] and z["cop_l"] == pytest.approx(xa_l - 0.06, abs=1e-6)
    assert z["x"] == pytest.approx((10 * (xa_l - 0.06) + 50 * xa_r) / 60, abs=1e-6)
    # A pulling (negative) load is no contact.
    z = est.zmp_sense([one_foot(0, -80.0, 3.0, xa_l, za), one_foot(0, 80.0, 0, xa_r, za)])
    assert z["feet"] == 2 and z["x"] == pytest.approx(xa_r, abs=1e-7)


def test_zmp_bad_inputs_stay_bounded():
    rng = np.random.default_rng(7)
    n = 20000
    feet = np.stack([rng.uniform(-2000, 2000, n), rng.uniform(-600, 2000, n), rng.uniform(-100, 100, n),
                     rng.uniform(-0.5, 0.5, n), rng.uniform(-0.2, 0.8, n)], axis=1)
    feet = np.stack([feet, np.roll(feet, 1, axis=0)], axis=1)
    # Sprinkle NaN, infinities and absurd values over every field.
    mask = rng.random(feet.shape) < 0.05
    feet[mask] = rng.choice([np.nan, np.inf, -np.inf, 1e30, -1e30], size=mask.sum())
    z = est.zmp_sense(feet)
    assert np.all(np.isfinite(z["x"])) and np.all(np.isfinite(z["fz_total"]))
    assert np.all(np.isfinite(z["cop_l"])) and np.all(np.isfinite(z["cop_r"]))
    # Flagged exactly where a field is NaN or outside its range (the F/T
    # frame's +-1500 N and +-60 N.m, the +-1000 m workspace, ankles within
    # 1 m of the ground); NaN fails every comparison.
    fx, fz, my, xa, za = (feet[:, :, i] for i in range(5))
    in_range = ((np.abs(fx) <= 1500) & (np.abs(fz) <= 1500) & (np.abs(my) <= 60) & (np.abs(xa) <= 1000) &
                (np.abs(za) <= 1)).all(axis=1)
    assert np.array_equal(z["bad_input"], ~in_range)
    # A load-weighted mean of CoPs within the soles (+-5 cm around the
    # ankle) plus the 1 cm margin: with the ankles within +-0.5 m it stays
    # within 0.56 m; a corrupted ankle is clamped to the workspace.
    clean = ~mask.reshape(n, -1).any(axis=1)
    assert np.all(np.abs(z["x"][clean]) <= 0.5 + 0.06 + 1e-6)
    assert np.all(np.abs(z["x"]) <= 1000.0 + 0.06)
    assert np.all(z["fz_total"] <= 2 * 1500.0)
    # A NaN anywhere in a foot drops that foot.
    f = [one_foot(0, 150.0, 0, 0.1, 0.05), one_foot(0, 150.0, np.nan, -0.1, 0.05)]
    z = est.zmp_sense(f)
    assert z["feet"] == 1 and z["bad_input"] and z["x"] == pytest.approx(0.1, abs=1e-7)


def test_zmp_relative_to_the_support_ankle():
    for x in (0.0, 0.0349, -0.0351, 0.2):
        assert est.zmp_relative(1.0 + x, True, 1.0) == pytest.approx(x, abs=1e-6)
    # Undefined ZMP: a neutral relative value; NaN in, a finite value out; held at +-1 m.
    assert est.zmp_relative(5.0, False, 1.0) == 0.0
    assert math.isfinite(est.zmp_relative(1.0, True, math.nan))
    assert est.zmp_relative(50.0, True, 1.0) == pytest.approx(1.0)


# ---------------------------------------------------------------- estimator

def test_estimator_starts_where_the_plant_places_the_robot(stand):
    """est_init at the standing posture: the base at x = 0, the lowest sole
    point on the unloaded pad (docs/plant.md), i.e. the flat feet's ankles
    at 0.05 m under the hips and the base 0.05 + 2 * 0.3 cos 0.3 up."""
    o = est.Estimator(POSTURE, 0.0).output()
    base_z = ANKLE_REST_Z + 2 * 0.3 * math.cos(0.3)
    assert o["base_x"] == 0.0 and o["base_z"] == pytest.approx(base_z, abs=1e-6)
    for leg in "lr":
        assert o[f"ankle_x_{leg}"] == pytest.approx(0.0, abs=1e-6)
        assert o[f"ankle_z_{leg}"] == pytest.approx(ANKLE_REST_Z, abs=1e-6)
    assert o["support"] == est.SUPPORT_BOTH and o["bad_inputs"] == 0
    # The plant's first row is that placement one cycle into the free fall
    # onto the pad (the pad pushes nothing at p = 0).
    d, _ = stand
    assert d["base_z"][0] == pytest.approx(base_z - 0.5 * G * DT ** 2, abs=1e-6)
    # A tilted foot rests on its lowest edge: pitched toe-down by 0.1 rad,
    # the toe (5 cm ahead, 4 cm below the ankle) touches first.
    q = list(POSTURE)
    q[2] += 0.1
    o = est.Estimator(q, 0.0).output()
    toe_below_ankle = 0.04 * math.cos(0.1) + 0.05 * math.sin(0.1)
    assert o["ankle_z_l"] == pytest.approx(PAD + toe_below_ankle, abs=1e-6)
    # The right foot, flat, hangs with its ankle at the same height, its
    # sole clear of the pad.
    assert o["ankle_z_r"] == pytest.approx(o["ankle_z_l"], abs=1e-6)


@pytest.mark.parametrize("support", [est.SUPPORT_BOTH, est.SUPPORT_LEFT, est.SUPPORT_RIGHT])
def test_estimator_error_is_the_stance_ankles_motion_on_the_pad(stand, support):
    """Fed the truth, the estimate differs from the truth only by what its
    model leaves out: the stance ankle moves on the pad while the estimator
    holds it at its latch (0, 0.05). Take that motion off and what is left
    is float32 rounding (measured 3e-8 m, 1e-7 m, 5e-7 m/s, 7e-6 m/s; the
    last is the hinges' slight softness between ODE's joint rates and body
    velocities)."""
    d, _ = stand
    o = run_estimator(inputs_from_truth(d), support)
    e = errors(o, d)
    legs = {est.SUPPORT_LEFT: ["l"], est.SUPPORT_RIGHT: ["r"], est.SUPPORT_BOTH: ["l", "r"]}[support]
    # The blend weights the feet by load; standing they carry it alike.
    share = {"l": d["fz_l"] / (d["fz_l"] + d["fz_r"]), "r": d["fz_r"] / (d["fz_l"] + d["fz_r"])}
    if len(legs) == 1:
        share = {legs[0]: np.ones_like(d["t"])}
    moved_x = sum(share[leg] * true_ankle(d, leg)[0] for leg in legs)   # from the latch at x = 0
    moved_z = sum(share[leg] * true_ankle(d, leg)[1] for leg in legs) - ANKLE_REST_Z
    moved_vx = sum(share[leg] * true_ankle_velocity(d, leg)[0] for leg in legs)
    moved_vz = sum(share[leg] * true_ankle_velocity(d, leg)[1] for leg in legs)
    assert np.max(np.abs(e["x"] + moved_x)) < 1e-6
    assert np.max(np.abs(e["z"] + moved_z)) < 1e-6
    assert np.max(np.abs(e["vx"] + moved_vx)) < 5e-6
    assert np.max(np.abs(e["vz"] + moved_vz)) < 3e-5
    # The acceleration: the IMU's specific force back into the world, less g.
    assert np.max(np.abs(o["ax"][1:] - np.diff(d["base_vx"]) / DT)) < 1e-4
    assert np.max(np.abs(o["az"][1:] - np.diff(d["base_vz"]) / DT)) < 1e-4
    assert np.array_equal(o["pitch"], d["base_pitch"].astype(np.float32).astype(float))
    # A swing ankle (single support) is the base estimate plus the leg: its
    # error is the base's.
    for leg in {"l", "r"} - set(legs):
        xa, za = true_ankle(d, leg)
        assert np.max(np.abs(o[f"ankle_x_{leg}"] - xa - e["x"])) < 1e-6
        assert np.max(np.abs(o[f"ankle_z_{leg}"] - za - e["z"])) < 1e-6


@pytest.mark.parametrize("support", [est.SUPPORT_BOTH, est.SUPPORT_LEFT])
def test_estimator_against_truth(stand, support):
    """The size of that error with the default rigid flat foot, standing
    with the 6 N push, after the start-up settle:
    - z: the pad's sink under the stance foot, 3.65 mm on average (the
      static 3.68 mm of half the weight), at most 3.9 mm;
    - x: the foot tilts on its pad (0.02 rad standing, the CoM being ahead
      of the ankles; 0.065 rad under the push), carrying the ankle about
      ankle_height * sin(tilt) along: 1.1 mm standing, 3.3 mm at the push;
    - vx, vz: the rate of that motion, at most 20 and 11 mm/s (RMS 5.4 and
      1.8 mm/s).
    The bounds keep 20-30 % over these measurements. During the settle
    itself (the first 50 ms) the pad sinks at up to 0.16 m/s, which a rigid
    foot takes for base motion."""
    d, _ = stand
    o = run_estimator(inputs_from_truth(d), support)
    e = errors(o, d)
    late = d["t"] > SETTLED
    for k, v in e.items():
        print(f"{k}: max {np.max(np.abs(v[late])):.2e} rms {np.sqrt(np.mean(v[late] ** 2)):.2e} "
              f"mean {np.mean(v[late]):.2e} (all: max {np.max(np.abs(v)):.2e})")
    assert np.max(np.abs(e["x"][late])) < 4e-3
    assert np.mean(e["z"][late]) == pytest.approx(HALF_WEIGHT_SINK, abs=3e-4)
    assert np.max(np.abs(e["z"][late])) < 4.5e-3
    assert np.max(np.abs(e["vx"][late])) < 0.025 and np.sqrt(np.mean(e["vx"][late] ** 2)) < 0.007
    assert np.max(np.abs(e["vz"][late])) < 0.015 and np.sqrt(np.mean(e["vz"][late] ** 2)) < 0.0025
    # The settle: bounded by the pad's own motion.
    assert np.max(np.abs(e["z"])) < 7e-3 and np.max(np.abs(e["vz"])) < 0.2
    # Without the push the tilt is the standing one (1.1 mm once settled,
    # 1.8 mm at the end of the settle).
    quiet = late & (d["t"] < 1.8)
    assert np.max(np.abs(e["x"][quiet])) < 2.2e-3
    assert np.mean(np.abs(e["x"][quiet])) < 1.5e-3


def test_pad_models_remove_most_of_the_error(stand):
    """The two optional refinements: pad_compliance_m_per_n = 4.4e-5 (the
    pad's secant compliance, 3.68 mm / 78.5 N = 4.7e-5 at half the weight,
    6.68 mm / 157 N = 4.3e-5 at all of it) models the sink, and
    pivot_on_sole latches the sole's centre instead of the ankle, so a foot
    rocking on its pad moves the ankle by ankle_height * sin(tilt). Measured
    after the settle: z 0.24 mm instead of 3.9, x 0.56 mm instead of 3.3,
    vx 3.6 mm/s instead of 20. What is left is the pad's shear and slip
    under the sole and the mismatch of a linear sink to Eq. 14's law."""
    d, _ = stand
    inputs = inputs_from_truth(d)
    late = d["t"] > SETTLED
    e = errors(run_estimator(inputs, est.SUPPORT_BOTH, pad_compliance_m_per_n=4.4e-5), d)
    assert np.max(np.abs(e["z"][late])) < 5e-4 and np.max(np.abs(e["z"])) < 1e-3
    e = errors(run_estimator(inputs, est.SUPPORT_BOTH, pivot_on_sole=1), d)
    assert np.max(np.abs(e["x"][late])) < 8e-4
    assert np.max(np.abs(e["vx"][late])) < 5e-3
    e = errors(run_estimator(inputs, est.SUPPORT_LEFT, pivot_on_sole=1, pad_compliance_m_per_n=4.4e-5), d)
    assert np.max(np.abs(e["x"][late])) < 8e-4 and np.max(np.abs(e["z"][late])) < 5e-4


def test_support_transfers_carry_the_estimate_over(stand):
    """Support switched every 150 ms through left, both, right, both, ...
    while the robot stands: each foot entering support is latched through
    the base estimate, so the estimate stays continuous and within the same
    bounds as with a fixed support (x drifts only by the tilt error carried
    at each latch; z is reset to the floor at each one)."""
    d, _ = stand
    pattern = [est.SUPPORT_LEFT, est.SUPPORT_BOTH, est.SUPPORT_RIGHT, est.SUPPORT_BOTH]
    support = np.array([pattern[(k // 150) % 4] for k in range(len(d["t"]))])
    o = run_estimator(inputs_from_truth(d), support)
    ref = run_estimator(inputs_from_truth(d), est.SUPPORT_BOTH)
    assert np.array_equal(o["support"], support)
    e = errors(o, d)
    late = d["t"] > SETTLED
    print("transfers: x max %.2e, z max %.2e" % (np.max(np.abs(e["x"][late])), np.max(np.abs(e["z"][late]))))
    assert np.max(np.abs(e["x"][late])) < 6e-3 and np.max(np.abs(e["z"][late])) < 4.5e-3
    # No step at a transfer beyond the truth's own motion over the cycle
    # and the fixed-support estimate's.
    step = np.abs(np.diff(o["base_x"]) - np.diff(ref["base_x"]))
    assert np.max(step) < 1e-5
    assert np.max(np.abs(np.diff(o["base_z"]) - np.diff(ref["base_z"]))) < 1e-5


def test_estimator_from_the_bus_frames(stand):
    """The firmware's real inputs: the quantised sensor frames of bus.log,
    including the plant's own IMU. Against the truth-fed estimate they add
    only quantisation: joints 1e-4 rad over the 0.6 m leg (measured 7e-5 m),
    rates 1e-3 rad/s (0.7 mm/s), the IMU's 0.01 m/s2 (5e-3 m/s2, half a
    step: the truth-made specific force is the plant's IMU model, unrounded)."""
    d, b = stand
    o = run_estimator(inputs_from_bus(b), est.SUPPORT_BOTH)
    ref = run_estimator(inputs_from_truth(d), est.SUPPORT_BOTH)
    dx = {k: np.max(np.abs(o[k] - ref[k])) for k in ("base_x", "base_z", "vx", "vz", "ax", "az")}
    print("bus against truth inputs:", {k: f"{v:.2e}" for k, v in dx.items()})
    assert dx["base_x"] < 2e-4 and dx["base_z"] < 2e-4
    assert dx["vx"] < 2e-3 and dx["vz"] < 2e-3
    assert dx["ax"] < 0.01 and dx["az"] < 0.01
    late = d["t"] > SETTLED
    e = errors(o, d)
    assert np.max(np.abs(e["x"][late])) < 4e-3 and np.max(np.abs(e["z"][late])) < 4.5e-3


def test_flight_and_landing(drop):
    """The drop: est_init assumes the robot stands (the firmware cannot
    know it was released 1 cm up), the support comes from the forces
    (est_contact_from_forces, 30 N on, 10 N off). In flight the base follows
    the IMU's free fall exactly, 1 cm low; at touchdown the feet latch on
    the floor and the height error becomes the pad's sink again."""
    d, b = drop
    fz = np.stack([b["fz_l"], b["fz_r"]], axis=1)
    support = est.contact_from_forces(fz, 30.0, 10.0, prev=est.SUPPORT_BOTH)
    o = run_estimator(inputs_from_bus(b), support)
    e = errors(o, d)
    flight = support == est.SUPPORT_NONE
    touchdown = int(np.argmax(~flight))
    assert 30 < touchdown < 60 and np.all(flight[:touchdown]) and np.all(support[touchdown:] == est.SUPPORT_BOTH)
    offset = est.Estimator(POSTURE, 0.0).output()["base_z"] - 0.633   # scenarios/drop.toml: base_z0_m
    assert np.max(np.abs(e["z"][flight] - offset)) < 5e-4
    assert np.max(np.abs(e["vz"][flight])) < 5e-3
    late = d["t"] > 0.6
    assert np.mean(e["z"][late]) == pytest.approx(HALF_WEIGHT_SINK, abs=3e-4)
    assert np.max(np.abs(e["x"][late])) < 5e-3
    assert np.max(np.abs(e["vx"][late])) < 0.02 and np.max(np.abs(e["vz"][late])) < 0.02


def test_contact_hysteresis():
    fz = np.array([[0, 0], [25, 0], [31, 0], [15, 40], [11, 12], [9, 31], [9, 9], [np.nan, 50]])
    s = est.contact_from_forces(fz, 30.0, 10.0, prev=est.SUPPORT_NONE)
    assert list(s) == [0, 0, 1, 3, 3, 2, 0, 2]
    # off above on is taken as on: no band, no stuck state.
    assert list(est.contact_from_forces(np.array([[31, 0], [29, 0]]), 30.0, 50.0, prev=0)) == [1, 0]


def test_estimator_bad_inputs_give_bounded_outputs(stand):
    d, _ = stand
    good = inputs_from_truth(d)[:1000]
    # One bad value per input group at cycle 500: flagged, and the cycle
    # runs exactly as if that input had repeated its last good value.
    for col, bit in ((1, "q"), (8, "qd"), (12, "pitch"), (13, "pitch_rate"), (15, "accel"), (17, "force")):
        held = good.copy()
        held[500, col] = good[499, col]
        ref = run_estimator(held, est.SUPPORT_BOTH)
        for bad in (np.nan, np.inf, -1e9):
            x = good.copy()
            x[500, col] = bad
            o = run_estimator(x, est.SUPPORT_BOTH)
            assert o["bad_inputs"][500] == est.BAD[bit] and o["bad_inputs"][499] == 0
            assert np.all(o["bad_inputs"][501:] == 0)
            for k in est.EST_OUTPUTS:
                assert np.array_equal(o[k], ref[k]), (bit, bad, k)
    # A support word out of range is held.
    sup = np.full(1000, est.SUPPORT_LEFT)
    sup[500] = 7
    o = run_estimator(good, sup)
    assert o["support"][500] == est.SUPPORT_LEFT and o["bad_inputs"][500] == est.BAD["support"]

    # Garbage for 2000 cycles, in every field and every support: every
    # output stays finite and within its clamp.
    rng = np.random.default_rng(3)
    n = 2000
    junk = rng.uniform(-1e3, 1e3, (n, len(est.EST_INPUTS)))
    mask = rng.random(junk.shape) < 0.2
    junk[mask] = rng.choice([np.nan, np.inf, -np.inf, 1e30, -1e30], size=mask.sum())
    sup = rng.integers(-2, 8, n)
    E = est.Estimator(POSTURE, 0.0)
    o = E.run(junk, sup)
    for k in est.EST_OUTPUTS:
        assert np.all(np.isfinite(o[k])), k
    assert np.all(np.abs(o["base_x"]) <= 1000.0 + 1.0) and np.all((o["base_z"] >= -1.0) & (o["base_z"] <= 2.0))
    assert np.all(np.abs(o["vx"]) <= 10.0) and np.all(np.abs(o["vz"]) <= 10.0)
    assert np.all(np.abs(o["ax"]) <= 300.0) and np.all(np.abs(o["az"]) <= 300.0)
    assert np.all(np.abs(o["pitch"]) <= 3.2) and np.all(np.abs(o["wy"]) <= 50.0)
    assert np.all(np.abs(o["ankle_x_l"]) <= 1000.0 + 1.0) and np.all(np.abs(o["ankle_z_r"]) <= 3.0)
    # Good inputs again: the estimate is sane at once (in support the base
    # hangs off the latched feet, so it stays where the junk left it in x,
    # but its height is the floor's again after a touchdown).
    o = E.run(good[:10], [est.SUPPORT_NONE] * 5 + [est.SUPPORT_BOTH] * 5)
    assert o["bad_inputs"][-1] == 0
    assert o["base_z"][-1] == pytest.approx(d["base_z"][9] + (ANKLE_REST_Z - true_ankle(d, "l")[1][9]), abs=1e-5)


def test_complementary_velocity_filter(stand):
    """vel_blend = 0.9 (a 9 ms time constant): the integrated IMU over short
    times, the kinematics over long ones. Without sensor noise it can only
    smooth the pad's rocking a little (vx 20 -> 17 mm/s), and it must not
    drift or lag beyond that."""
    d, _ = stand
    late = d["t"] > SETTLED
    e0 = errors(run_estimator(inputs_from_truth(d), est.SUPPORT_BOTH), d)
    e1 = errors(run_estimator(inputs_from_truth(d), est.SUPPORT_BOTH, vel_blend=0.9), d)
    for k in ("vx", "vz"):
        assert np.max(np.abs(e1[k][late])) <= np.max(np.abs(e0[k][late])) * 1.05
        assert abs(np.mean(e1[k][late])) < 1e-3
    assert np.array_equal(e1["x"], e0["x"])
