"""The on-line ZMP compensator (firmware/core/zmp_comp.c), from pytest
through the bindings: its two forms of Eq. 12 agree where they must, its
command stays bounded at the singularities and never unloads the feet, the
base stays in its height range, and the cubic brings the base back."""
import numpy as np
import pytest

from bindings import zmp_comp as zc

G = 9.81
M0 = 13.0


@pytest.fixture(scope="module")
def lib(built):
    return built


def test_both_forms_agree_for_the_base_alone(lib):
    """With only the base moving (no swing terms) and F_z = m0 g, Eq. 12
    and the force form are the same balance."""
    rng = np.random.default_rng(4)
    for _ in range(200):
        x0 = rng.uniform(-0.03, 0.02)          # clear of the 1 cm floors
        xz = rng.uniform(0.036, 0.06)
        xdd = G * (x0 - xz) / 0.58          # the LIPM's ZMP at xz
        e_eq12, _ = zc.e_acc(zc.EQ12, base_rel=x0, zmp_rel=xz, base_xdd=xdd, fz_total=M0 * G)
        e_force, _ = zc.e_acc(zc.FORCE, base_rel=x0, zmp_rel=xz, fz_total=M0 * G)
        assert e_eq12 == pytest.approx(e_force, rel=1e-4, abs=1e-4)
        # Raising F_z by m0 e_acc puts the ZMP on the boundary: (F_z + m0 e)(xb - x0) = F_z (xz - x0).
        assert (M0 * G + M0 * e_force) * (0.035 - x0) == pytest.approx(M0 * G * (xz - x0), rel=1e-4)


def test_zmp_ahead_asks_the_base_up_behind_too(lib):
    assert zc.e_acc(zc.FORCE, 0.035, base_rel=0.0, zmp_rel=0.05)[0] > 0
    assert zc.e_acc(zc.FORCE, -0.035, base_rel=0.0, zmp_rel=-0.05)[0] > 0


@pytest.mark.parametrize("form", [zc.FORCE, zc.EQ12])
def test_singularities_and_random_states_stay_bounded(lib, form):
    """Near x_b = x0 and x_zmp = x0, and over random states, the command is
    finite, within zdd_max, never unloads the feet, and dz stays in range."""
    d = zc.defaults()
    rng = np.random.default_rng(7)
    c = zc.Compensator(form=form, k_gain=6.0, heel=True)    # both sides acted on: the property covers both
    for k in range(20000):
        side = 1 if rng.random() < 0.5 else -1
        near = rng.random() < 0.3
        base = side * 0.035 + rng.uniform(-1e-4, 1e-4) if near else rng.uniform(-0.1, 0.1)
        zmp = base + rng.uniform(-1e-4, 1e-4) if (near and rng.random() < 0.5) else side * rng.uniform(0.0, 0.08)
        fz = rng.uniform(0.0, 400.0)
        o = c.step(zmp_rel=zmp, base_rel=base, fz_total=fz, base_xdd=rng.uniform(-5, 5),
                   swing_rel=rng.uniform(-0.2, 0.2), swing_z=rng.uniform(0.0, 0.1),
                   swing_xdd=rng.uniform(-5, 5), swing_zdd=rng.uniform(-5, 5),
                   single_support=rng.random() < 0.5, zmp_valid=rng.random() < 0.95)
        assert np.isfinite([o["dz"], o["dzd"], o["dzdd"], o["e_acc"]]).all()
        assert abs(o["dzdd"]) <= d["zdd_max"] + 1e-4 or o["mode"] == zc.RETURN
        if o["mode"] == zc.ACTIVE:
            assert fz + d["m_total"] * o["dzdd"] >= min(fz, d["fz_min"]) - 1e-3
        assert d["dz_min"] - 1e-4 <= o["dz"] <= d["dz_max"] + 1e-4


def test_held_outside_the_base_stops_inside_its_range(lib):
    d = zc.defaults()
    c = zc.Compensator(k_gain=6.0)
    for _ in range(3000):
        o = c.step(zmp_rel=0.06, base_rel=0.0)
    assert o["mode"] == zc.ACTIVE and o["flags"] & zc.REACH
    assert o["dz"] == pytest.approx(d["dz_max"], abs=2e-3) and abs(o["dzd"]) < 0.05


def test_cubic_return_is_continuous_and_ends_at_rest(lib):
    d = zc.defaults()
    c = zc.Compensator()
    for _ in range(60):
        last = c.step(zmp_rel=0.05, base_rel=0.0)
    assert last["dz"] > 0 and last["dzd"] > 0
    first = c.step(zmp_rel=0.0, base_rel=0.0)        # back inside
    assert first["mode"] == zc.RETURN
    assert first["dz"] == pytest.approx(last["dz"], abs=2 * last["dzd"] * d["dt"] + 1e-6)
    assert first["dzd"] == pytest.approx(last["dzd"], abs=0.05 * abs(last["dzd"]) + 1e-6)
    n = int(round(d["return_s"] / d["dt"]))
    for _ in range(n):
        o = c.step(zmp_rel=0.0, base_rel=0.0)
    assert o["mode"] == zc.IDLE and o["dz"] == 0.0 and o["dzd"] == 0.0


def test_off_or_without_a_zmp_it_never_acts(lib):
    off = zc.Compensator(enabled=False)
    blind = zc.Compensator()
    for _ in range(100):
        assert off.step(zmp_rel=0.06, base_rel=0.0)["mode"] == zc.IDLE
        assert blind.step(zmp_rel=0.06, base_rel=0.0, zmp_valid=0)["mode"] == zc.IDLE


def test_inside_the_band_it_stays_idle(lib):
    c = zc.Compensator()
    for z in np.linspace(-0.035, 0.035, 71):
        assert c.step(zmp_rel=z, base_rel=0.0)["mode"] == zc.IDLE


def test_heel_side_is_watched_not_acted_on_by_default(lib):
    """A ZMP past the heel side of the band: idle by default (the sweep's
    pulls, docs/compensator.md), acted on (upwards, the base inside the ZMP)
    with act_on_heel; the toe side is acted on either way."""
    watch, act = zc.Compensator(), zc.Compensator(heel=True)
    for _ in range(50):
        w = watch.step(zmp_rel=-0.045, base_rel=-0.01)
        a = act.step(zmp_rel=-0.045, base_rel=-0.01)
    assert w["mode"] == zc.IDLE and w["dz"] == 0.0
    assert a["mode"] == zc.ACTIVE and a["dz"] > 0.0
    toe = zc.Compensator()
    for _ in range(50):
        t = toe.step(zmp_rel=0.045, base_rel=0.01)
    assert t["mode"] == zc.ACTIVE and t["dz"] > 0.0


@pytest.mark.parametrize("q16", [False, True])
def test_the_planned_lift_never_brakes_while_the_zmp_is_outside(lib, q16):
    """The planned lift (ZC_LIFT_PLANNED, docs/compensator.md): over random
    excursions past the boundary, loads and gains, no downward command
    while the ZMP is outside unless the unloading guard raised it, the base
    inside its stroke; back inside, it brakes and the cubic returns it to
    rest. The paper's form, on the same inputs, brakes while outside."""
    d = zc.defaults()
    rng = np.random.default_rng(7)
    paper_braked = 0
    for trial in range(40):
        k = float(rng.uniform(0.5, 8.0))
        planned, paper = zc.Compensator(k_gain=k, q16=q16, planned=True), zc.Compensator(k_gain=k, q16=q16)
        out_cycles = int(rng.integers(50, 600))
        load = float(rng.uniform(60.0, 250.0))
        for i in range(out_cycles):
            z = 0.035 + 0.03 * np.sin(np.pi * i / out_cycles) + 1e-3
            kw = dict(zmp_rel=z, base_rel=float(rng.uniform(-0.02, 0.02)), fz_total=load)
            o = planned.step(**kw)
            assert o["mode"] == zc.ACTIVE
            assert o["dzdd"] >= 0.0 or o["flags"] & zc.UNLOAD, (trial, i, o)
            assert d["dz_min"] - 1e-4 <= o["dz"] <= d["dz_max"] + 1e-4
            paper_braked += paper.step(**kw)["dzdd"] < 0.0
        back = [planned.step(zmp_rel=0.0, base_rel=0.0) for _ in range(int(3.0 / d["dt"]))]
        assert back[0]["mode"] == zc.RETURN
        assert back[-1]["mode"] == zc.IDLE and back[-1]["dz"] == 0.0 and back[-1]["dzd"] == 0.0
        assert max(b["dz"] for b in back) <= d["dz_max"] + 1e-4
    assert paper_braked > 0


def test_the_planned_lift_stops_its_rise_before_the_cubic(lib):
    """Back inside with the base still rising: first the braking, then the
    cubic from rest; the offset never jumps."""
    d = zc.defaults()
    c = zc.Compensator(k_gain=3.0, planned=True)
    for _ in range(60):
        last = c.step(zmp_rel=0.05, base_rel=0.0)
    assert last["dzd"] > 0.0
    prev = last
    rising_ended = False
    for _ in range(int(2.0 / d["dt"])):
        o = c.step(zmp_rel=0.0, base_rel=0.0)
        assert abs(o["dz"] - prev["dz"]) <= abs(prev["dzd"]) * d["dt"] + 1e-5
        rising_ended |= o["dzd"] <= 0.0
        assert not (rising_ended and o["dzd"] > 1e-6)
        prev = o
    assert o["mode"] == zc.IDLE


@pytest.mark.parametrize("q16", [False, True])
def test_a_lift_is_begun_only_with_time_to_rise_and_stop_before_the_touchdown(lib, q16):
    """zc_lift_fits against its float64 reference: a rise through dz_max at
    zdd_max and its stop take 2 sqrt(dz_max / zdd_max); a single support
    with less than that left begins no lift, and none at its end."""
    rng = np.random.default_rng(7)
    for _ in range(400):
        dz_max, zdd_max = rng.uniform(0.005, 0.1), rng.uniform(0.5, 20.0)
        need = 2.0 * np.sqrt(dz_max / zdd_max)
        left = need * rng.choice([rng.uniform(0.2, 0.97), rng.uniform(1.03, 3.0)])
        assert zc.lift_fits(dz_max, zdd_max, left, q16=q16) == (left > need), (dz_max, zdd_max, left)
    d = zc.defaults()
    assert not zc.lift_fits(d["dz_max"], d["zdd_max"], 0.0, q16=q16)
    assert not zc.lift_fits(d["dz_max"], d["zdd_max"], -0.1, q16=q16)


@pytest.mark.parametrize("q16", [False, True])
def test_the_compensator_yields_outside_a_single_support_and_to_the_other_laws(lib, q16):
    """zc_may_act, the rule the node asks each cycle: a single support of the
    plan, its swing foot up, no step being moved, and no DCM law holding its
    capture point inside the sole."""
    assert zc.may_act(q16=q16)
    assert not zc.may_act(planned_single=False, q16=q16)
    assert not zc.may_act(swing_down=True, q16=q16)
    assert not zc.may_act(stepping=True, q16=q16)
    assert not zc.may_act(balance_dcm=True, q16=q16)
    assert zc.may_act(balance_dcm=True, dcm_beyond=True, q16=q16)
    assert not zc.may_act(balance_dcm=True, dcm_beyond=True, stepping=True, q16=q16)
