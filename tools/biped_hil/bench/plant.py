"""The plant alone: physics speed, the pad model's cost, and ODE next to MuJoCo.

Part of `make bench` (bench.py calls plant_section). Three figures, each
measured here and never asserted:

a. build/plant-bench runs the ODE plant with no controller and no bus, so its
   real-time factor is the ceiling any session can reach on this machine.
b. The pad contact model's share of a physics sub-step, from instruction
   counts under callgrind. Instruction counts do not depend on machine load,
   so unlike a wall-clock profile this share is reproducible run to run.
c. The same 7-body planar robot in MuJoCo, timed in the same call as the ODE
   plant, as a yardstick for what the physics costs elsewhere. MuJoCo is an
   optional, benchmark-only dependency: without it the section says how to
   install it and the rest of the bench is unaffected.
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import time
from pathlib import Path

# The version this module was checked with (model semantics of solref/solimp
# and the nstep argument of mj_step). Other 3.x versions are likely to work.
MUJOCO_PIN = "3.17.0"

# Mirrors of the plant::Config defaults (sim/plant/plant.hpp). The C++ side
# is the authority; these are only needed to build the MuJoCo twin and must
# be kept in step with it by hand.
BASE_MASS, BASE_LEN, BASE_HEIGHT = 10.0, 0.20, 0.30
LINK_MASS, LINK_LEN = 1.0, 0.30            # thigh and shank: uniform rods
FOOT_MASS, SOLE_HALF, ANKLE_HEIGHT = 1.0, 0.05, 0.04
PAD_THICKNESS = 0.01
PAD_K0, PAD_ALPHA = 2.0e4, 0.5             # per foot, Eq. 14
PAD_BH = 1000.0                            # horizontal damper, per foot
FRICTION_MU = 0.8
CONTACT_POINTS = 2                         # per sole: heel and toe
Q0 = (-0.3, 0.6, -0.3)                     # hip, knee, ankle, both legs
Q_MIN = (-1.7, -0.05, -0.8)                # joint stops (joint_limits, on by default)
Q_MAX = (0.7, 2.4, 0.8)
GRAVITY = 9.81
PHYSICS_DT = 2.0e-4                        # 5 sub-steps per 1 ms period (the plant default)
SUBSTEPS = 5
# Out-of-plane extent used for the 3x3 inertias, as in plant.cpp. Planar
# motion never sees it; it only keeps the tensors physically valid.
OUT_OF_PLANE_R = 0.02

PAD_FN = "plant::Plant::Impl::apply_contact"
STEP_FN = "plant::Plant::step"


# --------------------------------------------------------------------------
# a. ODE plant alone

# The mirrors above, by the plant's own parameter names.
_MIRRORED = {"base_mass_kg": BASE_MASS, "base_length_m": BASE_LEN, "base_height_m": BASE_HEIGHT,
             "thigh_mass_kg": LINK_MASS, "thigh_len_m": LINK_LEN, "shank_mass_kg": LINK_MASS,
             "shank_len_m": LINK_LEN, "foot_mass_kg": FOOT_MASS, "sole_toe_m": SOLE_HALF,
             "sole_heel_m": SOLE_HALF, "ankle_height_m": ANKLE_HEIGHT, "pad_thickness_m": PAD_THICKNESS,
             "pad_k0_n_per_m": PAD_K0, "pad_alpha_s_per_m": PAD_ALPHA, "pad_bh_ns_per_m": PAD_BH,
             "friction_mu": FRICTION_MU, "contact_points": CONTACT_POINTS, "gravity_m_s2": GRAVITY,
             "q0_hip_l_rad": Q0[0], "q0_knee_l_rad": Q0[1], "q0_ankle_l_rad": Q0[2]}


def mirror_mismatches() -> list[str]:
    """Where the MuJoCo twin's constants no longer match the plant's
    defaults (biped-sim --list-params), so a stale twin is reported, not
    silently benchmarked."""
    from ..config.programs import plant_params
    table = plant_params()
    return [f"{k}: twin {v!r}, plant {table[k]['default']!r}" for k, v in _MIRRORED.items()
            if abs(table[k]["default"] - v) > 1e-12]


def run_plant_bench(plant_bench: Path, duration_s: float, substeps: int = SUBSTEPS,
                    wrapper: list[str] | None = None) -> dict:
    """One plant-bench run; its JSON line as a dict. `wrapper` prefixes the
    command (used for valgrind)."""
    cmd = list(wrapper or []) + [str(plant_bench), "--duration", f"{duration_s:g}",
                                 "--substeps", str(substeps)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}: {p.stderr.strip()}")
    # The JSON is the last stdout line; valgrind writes only to stderr.
    return json.loads(p.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------
# b. pad share from callgrind

_ANNOTATE_LINE = re.compile(r"^\s*([\d,]+)\s+(?:\(\s*[\d.]+%\)\s+)?(.*?)\s*$")


def parse_callgrind_inclusive(text: str) -> dict[str, int]:
    """Inclusive Ir per function from `callgrind_annotate --inclusive=yes`.

    Keys are demangled names without the argument list ("ns::Cls::fn"), so
    they survive signature changes. A function appears once per source file
    that contributed code to it (inlined headers get their own rows); the row
    of its own file carries the whole inclusive cost and the others are
    subsets, so the largest row is the function's total (summing would count
    the inlined parts twice).
    """
    out: dict[str, int] = {}
    for line in text.splitlines():
        m = _ANNOTATE_LINE.match(line)
        if not m or ":" not in m.group(2):
            continue
        rest = re.sub(r"\s+\[[^\]]*\]$", "", m.group(2))   # drop " [/path/to/object]"
        # "file:function"; Linux source paths have no ':', C++ names do.
        _, fn = rest.split(":", 1)
        name = fn.split("(", 1)[0].strip()
        if not name:
            continue
        ir = int(m.group(1).replace(",", ""))
        out[name] = max(out.get(name, 0), ir)
    return out


def pad_share(out_dir: Path, plant_bench: Path, duration_s: float = 0.5) -> dict:
    """Instruction counts of the pad model and of the whole step under callgrind."""
    valgrind, annotate = shutil.which("valgrind"), shutil.which("callgrind_annotate")
    if not valgrind or not annotate:
        raise RuntimeError("valgrind is not installed (apt-get install valgrind)")
    out_dir.mkdir(parents=True, exist_ok=True)
    cg_file = out_dir / "plant_callgrind.out"
    run = run_plant_bench(plant_bench, duration_s, wrapper=[
        valgrind, "--tool=callgrind", f"--callgrind-out-file={cg_file}"])
    ann = subprocess.run([annotate, "--inclusive=yes", "--threshold=100", "--auto=no", str(cg_file)],
                         capture_output=True, text=True, check=True, timeout=300).stdout
    (out_dir / "plant_callgrind.txt").write_text(ann)
    incl = parse_callgrind_inclusive(ann)
    missing = [f for f in (PAD_FN, STEP_FN) if f not in incl]
    if missing:
        # E.g. the compiler inlined apply_contact into step(): then its cost is
        # not separable by function and no share is better than a wrong one.
        raise RuntimeError(f"callgrind shows no {', '.join(missing)} (inlined or renamed?)")
    n_sub = round(run["duration_s"] * 1000) * run["substeps"]
    return {
        "pad_share_pct": 100.0 * incl[PAD_FN] / incl[STEP_FN],
        "pad_instructions_per_substep": incl[PAD_FN] / n_sub,
        "step_instructions_per_substep": incl[STEP_FN] / n_sub,
        "callgrind_duration_s": run["duration_s"],
    }


# --------------------------------------------------------------------------
# c. the MuJoCo twin

def _weight() -> float:
    return (BASE_MASS + 2 * (2 * LINK_MASS + FOOT_MASS)) * GRAVITY


def _pad_point_params() -> tuple[float, float, float]:
    """(vertical stiffness, vertical damping, horizontal damping) per sole point.

    Stiffness: k0 split over the points, the small-penetration limit of Eq. 14
    (k(p) -> k0/N). Damping: Eq. 14's Hunt-Crossley term is 1.5*alpha*k(p)*p*pdot,
    i.e. a damping coefficient 1.5*alpha*f_z; taken at the standing load
    (the full weight on all points), where the robot spends its time.
    """
    k = PAD_K0 / CONTACT_POINTS
    b = 1.5 * PAD_ALPHA * _weight() / (2 * CONTACT_POINTS)
    return k, b, PAD_BH / CONTACT_POINTS


def mujoco_xml(contact_invweight: float = 1.0) -> str:
    """MJCF of the planar biped. `contact_invweight` is MuJoCo's inverse mass
    estimate for a sole contact (see _build_mujoco); 1.0 gives a provisional
    model to read it from."""
    k, b, bh = _pad_point_params()
    # MuJoCo's direct (negative) solref is mass-normalised: times its
    # inverse-mass estimate it asks for k N/m and b N*s/m; a small constant
    # impedance d makes the constraint a spring-damper, k*pen - b*v.
    d = 0.001
    # Elliptic cones let impratio scale the tangential regulariser: friction
    # below the cone limit acts as a viscous damper impratio*b, which is set
    # to the pad's horizontal b_h per point (MuJoCo has no anchored spring).
    impratio = bh / b
    r = OUT_OF_PLANE_R

    def rod(m: float, L: float) -> str:      # along body z; y is the pitch axis
        return f"{m * (3 * r * r + L * L) / 12:.6g} {m * L * L / 12:.6g} {m * r * r / 2:.6g}"

    def box(m: float, a: float, h: float) -> str:   # a along x, h along z, depth 2r along y
        dd = 2 * r
        return f"{m * (h * h + dd * dd) / 12:.6g} {m * (a * a + h * h) / 12:.6g} {m * (a * a + dd * dd) / 12:.6g}"

    sphere_r = 0.005
    sole_z = -ANKLE_HEIGHT + sphere_r        # sphere bottoms on the sole line

    def stop(j: int) -> str:   # the plant's hinge stops; MuJoCo's are soft, ODE's nearly hard
        return f'limited="true" range="{Q_MIN[j]} {Q_MAX[j]}"'

    def leg(s: str) -> str:
        return f"""
      <body name="thigh_{s}">
        <joint name="hip_{s}" type="hinge" axis="0 1 0" {stop(0)}/>
        <inertial pos="0 0 {-LINK_LEN / 2}" mass="{LINK_MASS}" diaginertia="{rod(LINK_MASS, LINK_LEN)}"/>
        <body name="shank_{s}" pos="0 0 {-LINK_LEN}">
          <joint name="knee_{s}" type="hinge" axis="0 1 0" {stop(1)}/>
          <inertial pos="0 0 {-LINK_LEN / 2}" mass="{LINK_MASS}" diaginertia="{rod(LINK_MASS, LINK_LEN)}"/>
          <body name="foot_{s}" pos="0 0 {-LINK_LEN}">
            <joint name="ankle_{s}" type="hinge" axis="0 1 0" {stop(2)}/>
            <inertial pos="0 0 {-ANKLE_HEIGHT / 2}" mass="{FOOT_MASS}" diaginertia="{box(FOOT_MASS, 2 * SOLE_HALF, ANKLE_HEIGHT)}"/>
            <geom name="heel_{s}" class="sole" pos="{-SOLE_HALF} 0 {sole_z}"/>
            <geom name="toe_{s}" class="sole" pos="{SOLE_HALF} 0 {sole_z}"/>
          </body>
        </body>
      </body>"""

    # The x-z plane is sagittal, hinges about +y pitch as the project's do.
    # Only the sole spheres collide, with a plane at the pad surface (heights
    # read as in the ODE plant); their priority keeps their contact unmixed.
    return f"""<mujoco model="biped_planar">
  <compiler angle="radian"/>
  <option timestep="{PHYSICS_DT}" gravity="0 0 {-GRAVITY}" cone="elliptic" impratio="{impratio:.6g}"/>
  <default>
    <default class="sole">
      <geom type="sphere" size="{sphere_r}" contype="1" conaffinity="0" priority="1"
            friction="{FRICTION_MU} 0.005 0.0001"
            solref="{-k * contact_invweight:.9g} {-b * contact_invweight:.9g}"
            solimp="{d} {d} 0.001 0.5 2"/>
    </default>
  </default>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" pos="0 0 {PAD_THICKNESS}" contype="0" conaffinity="1"/>
    <body name="base">
      <joint name="base_x" type="slide" axis="1 0 0"/>
      <joint name="base_z" type="slide" axis="0 0 1"/>
      <joint name="base_pitch" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0" mass="{BASE_MASS}" diaginertia="{box(BASE_MASS, BASE_LEN, BASE_HEIGHT)}"/>{leg("l")}{leg("r")}
    </body>
  </worldbody>
</mujoco>
"""


def _build_mujoco(mujoco):
    """Compile the twin with its contact stiffness in physical units."""
    # body_invweight0 is fixed at compile time (MuJoCo's diagonal estimate of
    # the contact's inverse mass, the quantity solref is normalised by), and
    # does not depend on solref, so a provisional model yields it.
    m0 = mujoco.MjModel.from_xml_string(mujoco_xml())
    foot = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_BODY, "foot_l")
    xml = mujoco_xml(float(m0.body_invweight0[foot, 0]))   # the world adds nothing
    return mujoco.MjModel.from_xml_string(xml), xml


def _mujoco_initial(mujoco, m):
    """Default posture, soles exactly on the ground plane (p = 0), at rest."""
    d = mujoco.MjData(m)
    # qpos: base_x, base_z, base_pitch, then hip/knee/ankle left, right.
    d.qpos[3:6] = Q0
    d.qpos[6:9] = Q0
    mujoco.mj_kinematics(m, d)
    sole = [i for i in range(m.ngeom) if m.geom_type[i] == mujoco.mjtGeom.mjGEOM_SPHERE]
    lowest = min(d.geom_xpos[i][2] - m.geom_size[i][0] for i in sole)
    d.qpos[1] = PAD_THICKNESS - lowest
    mujoco.mj_forward(m, d)
    return d


def mujoco_run(mujoco, m, duration_s: float) -> dict:
    """Time mj_step over duration_s of simulated time, zero actuation."""
    d = _mujoco_initial(mujoco, m)
    n = round(duration_s / m.opt.timestep)
    chunk = round(0.1 / m.opt.timestep)   # sample contacts every 100 ms; 50 calls, negligible overhead
    ncon = []
    t0 = time.perf_counter()
    done = 0
    while done < n:
        k = min(chunk, n - done)
        mujoco.mj_step(m, d, nstep=k)   # the steps themselves loop in C
        done += k
        ncon.append(d.ncon)
    wall = time.perf_counter() - t0
    # Effective vertical stiffness at the end of the run, a check that the
    # solref conversion gave ~k per point: every point is the same spring, so
    # total normal force over total penetration is k (damping adds a little).
    import numpy as np   # a mujoco dependency, so present whenever mujoco is
    f = np.zeros(6)
    fn = pen = 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, f)   # contact frame: f[0] is the normal force
        fn += f[0]
        pen += max(0.0, -d.contact[i].dist)
    return {"wall_s": wall, "steps": n, "mean_contacts": sum(ncon) / len(ncon),
            "k_end": fn / pen if pen > 0 else None,
            "base_z_end": float(d.qpos[1])}


# --------------------------------------------------------------------------

def _fmt(v, spec: str, none: str = "n/a") -> str:
    return none if v is None else format(v, spec)


def _mujoco_model(out_dir: Path, figs: dict):
    """MuJoCo and its twin of the plant (written beside the report), or
    (None, None) where the optional dependency is not installed."""
    try:
        import mujoco
    except ImportError:
        figs["mujoco_version"] = None
        return None, None
    m, xml = _build_mujoco(mujoco)
    (out_dir / "plant_mujoco.xml").write_text(xml)
    figs["mujoco_version"] = mujoco.__version__
    return mujoco, m


def _time_engines(plant_bench: Path, duration_s: float, repeats: int, mujoco, m, figs: dict):
    """The fastest of `repeats` interleaved runs of each engine: (ODE, MuJoCo or None)."""
    ode_runs, mj_runs = [], []
    for _ in range(repeats):
        ode_runs.append(run_plant_bench(plant_bench, duration_s))
        if mujoco is not None:
            mj_runs.append(mujoco_run(mujoco, m, duration_s))
    ode = min(ode_runs, key=lambda r: r["wall_s"])
    figs.update(ode_substeps_per_s=ode["substeps_per_s"], ode_realtime_factor=ode["realtime_factor"],
                ode_us_per_substep=ode["us_per_substep"], ode_wall_s=ode["wall_s"],
                ode_fell=ode["fell"], ode_fall_time_s=ode["fall_time_s"], ode_fall_reason=ode["fall_reason"],
                ode_feet_fz_end_n=ode["feet_fz_end_n"])
    if not mj_runs:
        figs.update(mujoco_realtime_factor=None, mujoco_us_per_step=None, ode_over_mujoco_time_ratio=None)
        return ode, None
    mj = min(mj_runs, key=lambda r: r["wall_s"])
    figs.update(mujoco_realtime_factor=duration_s / mj["wall_s"],
                mujoco_us_per_step=1e6 * mj["wall_s"] / mj["steps"],
                mujoco_wall_s=mj["wall_s"], mujoco_mean_contacts=mj["mean_contacts"],
                mujoco_contact_k_end_n_per_m=mj["k_end"], mujoco_base_z_end_m=mj["base_z_end"],
                # Both wall times cover the same simulated time at the same step.
                ode_over_mujoco_time_ratio=ode["wall_s"] / mj["wall_s"])
    return ode, mj


def _pad_figures(out_dir: Path, plant_bench: Path, callgrind_duration_s: float, figs: dict) -> str | None:
    """The pad's share of a sub-step (callgrind); the reason where it could not be measured."""
    try:
        figs.update(pad_share(out_dir, plant_bench, callgrind_duration_s))
        return None
    except (RuntimeError, subprocess.SubprocessError, OSError) as e:
        figs.update(pad_share_pct=None, pad_instructions_per_substep=None, step_instructions_per_substep=None)
        return str(e)


def _md_plant_alone(ode: dict, duration_s: float, runs: str) -> list[str]:
    return [
        "## The plant alone",
        "",
        f"`build/plant-bench`: the ODE plant with no controller and no bus, {duration_s:g} s of simulated "
        f"time in 1 ms periods of {SUBSTEPS} sub-steps ({PHYSICS_DT * 1e3:g} ms), zero joint torques from the "
        f"default standing posture; {runs}. With no torques the legs fold"
        + (f" (fall latched at {ode['fall_time_s']:g} s, `{ode['fall_reason']}`)" if ode["fell"] else "")
        + " and, as only the soles touch the ground, the rest of the robot drops through the floor "
        "and ends hanging from the feet, which stay on the pad: they carry "
        f"{ode['feet_fz_end_n']:.0f} N at the end (weight {_weight():.0f} N), so the pad model is at "
        "work throughout.",
        "",
        "| figure | value |",
        "|---|---|",
        f"| sub-steps per second | {ode['substeps_per_s']:,.0f} |",
        f"| µs per sub-step | {ode['us_per_substep']:.2f} |",
        f"| real-time factor, plant alone | {ode['realtime_factor']:.1f} |",
        "",
    ]


def _md_pad(figs: dict, pad_err: str | None) -> list[str]:
    md = ["### Cost of the pad contact model", ""]
    if pad_err is not None:
        return md + [f"Not measured: {pad_err}.", ""]
    return md + [
        f"Instruction counts (callgrind, {figs['callgrind_duration_s']:g} s run, deterministic): "
        f"`{PAD_FN}` (Eq. 14, both feet, including the force application) against "
        f"`{STEP_FN}`, both inclusive.",
        "",
        "| figure | value |",
        "|---|---|",
        f"| pad share of a sub-step | {figs['pad_share_pct']:.2f} % |",
        f"| pad instructions per sub-step | {figs['pad_instructions_per_substep']:,.0f} |",
        f"| all instructions per sub-step | {figs['step_instructions_per_substep']:,.0f} |",
        "",
        "A share of instructions, not of time: the two track each other closely for "
        "straight-line arithmetic like this, less so for code that misses the cache.",
        "",
    ]


def _md_mujoco_absent() -> list[str]:
    return [
        "### ODE next to MuJoCo",
        "",
        "MuJoCo is not installed, so there is no comparison. It is an optional, benchmark-only "
        f"dependency: `.venv/bin/pip install mujoco=={MUJOCO_PIN}`, then `make bench` again.",
        "",
    ]


def _md_mujoco(ode: dict, mj: dict, figs: dict, duration_s: float, runs: str) -> list[str]:
    k, b, bh = _pad_point_params()
    return [
        "### ODE next to MuJoCo",
        "",
        f"The same robot in MuJoCo {figs['mujoco_version']} (model: `plant_mujoco.xml` beside this "
        f"report), timed in the same call as the ODE runs (interleaved with them), {runs}:",
        "",
        f"| engine | µs per {PHYSICS_DT * 1e3:g} ms step | real-time factor | wall s per simulated s |",
        "|---|---|---|---|",
        f"| ODE `dWorldStep` + pad (plant-bench) | {ode['us_per_substep']:.2f} | "
        f"{ode['realtime_factor']:.1f} | {ode['wall_s'] / duration_s:.4f} |",
        f"| MuJoCo `mj_step` | {figs['mujoco_us_per_step']:.2f} | {figs['mujoco_realtime_factor']:.1f} | "
        f"{mj['wall_s'] / duration_s:.4f} |",
        "",
        f"ODE / MuJoCo wall time per simulated second: **{figs['ode_over_mujoco_time_ratio']:.2f}** "
        "(above 1: ODE is slower).",
        "",
        "\"Comparable\" means the same problem, not the same trajectory: the same 7 bodies with the "
        "same masses and pitch inertias (base 10 kg, box 0.20 × 0.30 m; thigh and shank 0.3 m / 1 kg "
        "rods; foot 1 kg box 0.10 × 0.04 m, ankle 0.04 m above the sole), the same initial posture "
        "(q0 = -0.3, 0.6, -0.3, soles on the ground), the same joint stops, zero actuation, the same "
        f"{PHYSICS_DT * 1e3:g} ms step and "
        "duration, and two contact points per sole of similar stiffness and damping: "
        f"k = k0/2 = {k:.0f} N/m and b ≈ {b:.0f} N·s/m per point vertically (the Hunt–Crossley "
        f"damping 1.5·α·f_z of Eq. 14 at the standing load), friction μ = {FRICTION_MU}. "
        "The contact laws differ: MuJoCo's is its own soft constraint (direct solref with a small "
        "constant impedance, i.e. a linear spring-damper per point), not Eq. 14 — no tan() "
        "stiffening and no penetration clamp — and it has no anchored horizontal spring: "
        f"below the friction cone it is a viscous damper (set to b_h/2 = {bh:.0f} N·s/m per point "
        "through impratio). The trajectories after the legs fold therefore differ in detail. "
        f"Measured check: MuJoCo had {figs['mujoco_mean_contacts']:.1f} of 4 contacts active on average "
        "(sampled every 0.1 s); its "
        f"effective vertical stiffness at the end was {_fmt(figs['mujoco_contact_k_end_n_per_m'], ',.0f')} N/m "
        f"per point, and its base ended at z = {figs['mujoco_base_z_end_m']:.2f} m (below the feet, "
        "hanging, as in ODE).",
        "",
        "The engines also solve different problems per step: ODE integrates 7 free bodies (42 "
        "coordinates) held together by 6 ball joints (the stops as angular motors) through an LCP, MuJoCo 9 "
        "generalized coordinates with only the contacts as constraints.",
        "",
    ]


def plant_section(out_dir: Path, plant_bench: Path, duration_s: float = 5.0, *,
                  repeats: int = 3, callgrind_duration_s: float = 0.5) -> tuple[list[str], dict]:
    """Markdown lines and figures for the plant-alone part of the bench report.

    ODE and MuJoCo runs are interleaved `repeats` times and the fastest of
    each is kept: background load only ever slows a run down, so the minimum
    is the least noisy estimate of the cost itself.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    figs: dict = {"duration_s": duration_s, "substeps": SUBSTEPS, "repeats": repeats,
                  "mujoco_twin_mismatches": mirror_mismatches()}
    mujoco, m = _mujoco_model(out_dir, figs)
    ode, mj = _time_engines(plant_bench, duration_s, repeats, mujoco, m, figs)
    pad_err = _pad_figures(out_dir, plant_bench, callgrind_duration_s, figs)
    runs = f"fastest of {repeats} runs" if repeats > 1 else "one run"
    md = _md_plant_alone(ode, duration_s, runs) + _md_pad(figs, pad_err)
    md += _md_mujoco_absent() if mj is None else _md_mujoco(ode, mj, figs, duration_s, runs)
    if figs["mujoco_twin_mismatches"]:
        md += ["", "**The MuJoCo twin is out of date with the plant's defaults:** "
               + "; ".join(figs["mujoco_twin_mismatches"]) + "."]
    return md, figs


if __name__ == "__main__":
    # Stand-alone use: python -m biped_hil.bench.plant [plant-bench] [out-dir]
    import sys

    from ..paths import BUILD

    exe = Path(sys.argv[1]) if len(sys.argv) > 1 else BUILD / "plant-bench"
    out = Path(sys.argv[2]) if len(sys.argv) > 2 else BUILD / "bench" / "plant"
    lines, figures = plant_section(out, exe)
    print("\n".join(lines))
    print(json.dumps(figures, indent=2))
