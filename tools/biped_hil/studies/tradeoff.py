"""biped-hil tradeoff: how the paper's four push outcomes depend on the
walking controller's fixed base impedance in x (biped-inproc
--base-omega-x W, --base-zeta Z; K0 = M0 W^2, B0 = 2 Z sqrt(M0 K0)).

Per grid point five in-process walking sessions, all pushed at the paper's
onset for the paper's duration: +6 N with compensation, +15 N with and
without, +20 N with and without. The outcomes, judged from the plant's
truth (never from the controller's word):

  (i)   +6 N, comp on: the true ZMP stays inside the band (max <= BAND_M).
  (ii)  +15 N, comp on and off: both survive; both true ZMP maxima leave the
        band but stay off the toe (BAND_M < max < TOE_M); the compensated
        peak is the lower.
  (iii) +20 N, comp off: the true ZMP reaches the toe (max >= TOE_M) and the
        robot falls or its support foot tips (|pitch| > TIP_RAD in single
        support, before any fall).
  (iv)  +20 N, comp on: survives, with at least MIN_STEPS_AFTER steps landed
        after the push.

"Survived" is sweep.outcome's: no fall and the plant inside its model; a
fall is a fall even where the model gave way on the way down.

The setting closest to the paper (choose()): the most outcomes met; among
equals the one nearest the default (W, Z) = (8, 1) in log distance,
sqrt(ln(W/8)^2 + ln(Z/1)^2), since both are scale factors and halving one
is as far from the default as doubling it; then the lower W, then the lower
Z, so the choice never depends on the order the points finished in.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from ..run import executor
from ..config.foot import FEET
from ..paths import INPROC_BIN
from .sweep import PAPER_ONSET_S, _check, _session_cmd, outcome, robot_args
from ..config.programs import node_params
from ..stamp import stamp

PUSH_S = 0.2
DURATION_S = 6.0
TIP_RAD = 0.05
MIN_STEPS_AFTER = 5
OMEGA_RANGE, ZETA_RANGE = (0.5, 20.0), (0.1, 5.0)   # biped-inproc's own ranges
DEFAULT_OMEGAS = (3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 12.0)
DEFAULT_ZETAS = (0.5, 1.0, 2.0, 3.0)
OUTCOMES = ("i", "ii", "iii", "iv")
# name -> (force N, compensation)
RUNS = {"6_on": (6.0, True), "15_on": (15.0, True), "15_off": (15.0, False),
        "20_off": (20.0, False), "20_on": (20.0, True)}
EXIT_USAGE, EXIT_NO_BINARY, EXIT_SESSION = 2, 3, 4


@dataclass
class RunFigures:
    force_n: float
    comp: bool
    outcome: str                      # survived, fell or invalid (sweep.outcome)
    fell: bool
    fall_time_s: float | None
    model_valid: bool
    model_invalid_reasons: list[str]
    zmp_max_m: float | None           # sensed (FW_STATUS), single support proper, up to a fall
    zmp_true_max_m: float | None      # the plant's, over the same cycles
    steps_after_push: int             # touchdowns after the push ended, up to a fall
    support_pitch_max_rad: float | None   # the support foot's largest |pitch| in single support, before a fall


def _row(name: str) -> float:
    """A node row's default (build/biped-fw --list-params), never a copy."""
    return node_params()[name]["default"]


def m0_x_kg() -> float:
    return _row("walk_ctrl.base_mass.x")


def k0(omega: float) -> float:
    return m0_x_kg() * omega ** 2


def b0(omega: float, zeta: float) -> float:
    return 2.0 * zeta * math.sqrt(m0_x_kg() * k0(omega))


# ---- one session -----------------------------------------------------------------

def support_pitch_max(truth, bus_log: Path, until_s: float | None) -> float | None:
    """The largest |pitch| of whichever foot supports, over single support
    proper (gait_metrics.single_support), up to until_s; bus_log a path or
    a read candump.Record."""
    import numpy as np
    from ..judge import gait_metrics
    c = gait_metrics.cycles(bus_log)
    n = min(len(c["support"]), len(truth))
    support = c["support"][:n]
    ss = gait_metrics.single_support(support, c["phase"][:n], c["fz_l"][:n], c["fz_r"][:n])
    if until_s is not None:
        # A foot tipping as the robot goes down is the fall itself, not the tip that precedes it.
        ss &= truth["t"][:n] <= until_s
    pitch = np.where(support == 1, truth["foot_l_pitch"][:n], truth["foot_r_pitch"][:n])[ss]
    return round(float(np.max(np.abs(pitch))), 4) if len(pitch) else None


def figures(out: Path, force_n: float, comp: bool, push_end_s: float, foot: str = "centred") -> RunFigures:
    """One finished session's figures from its plant.json, truth.csv and
    bus.log, each read once."""
    from ..bus import candump
    from ..judge import gait_metrics
    rep = json.loads((out / "plant.json").read_text())
    fall_t = rep["fall_time_s"] if rep["fell"] else None
    truth = gait_metrics.load_truth(out / "truth.csv")
    record = candump.read(out / "bus.log")
    z = gait_metrics.zmp_from_bus_log(record, fall_t, truth, FEET[foot])
    steps = [t for t in gait_metrics.step_times(truth) if t > push_end_s and (fall_t is None or t <= fall_t)]
    return RunFigures(force_n=force_n, comp=comp, outcome=outcome(rep), fell=bool(rep["fell"]),
                      fall_time_s=fall_t, model_valid=bool(rep.get("model_valid", True)),
                      model_invalid_reasons=list(rep.get("model_invalid_reasons", [])),
                      zmp_max_m=z.zmp_max_m, zmp_true_max_m=z.zmp_true_max_m, steps_after_push=len(steps),
                      support_pitch_max_rad=support_pitch_max(truth, record, fall_t))


def run_session(binary: Path, omega: float, zeta: float, force_n: float, comp: bool,
                onset_s: float = PAPER_ONSET_S, push_s: float = PUSH_S,
                duration_s: float = DURATION_S, foot: str = "centred") -> RunFigures:
    with tempfile.TemporaryDirectory(prefix="tradeoff-") as tmp:
        out = Path(tmp)
        # The sweep's own session on the foot's robot, then the base impedance (the later option wins).
        cmd = _session_cmd(binary, out, onset_s, duration_s, push_s, truth=True, robot=robot_args(foot))
        cmd += ["--push", repr(force_n), "--comp", "on" if comp else "off", "--base-omega-x", repr(omega),
                "--base-zeta", repr(zeta), "--bus-log", str(out / "bus.log")]
        _check(cmd, subprocess.run(cmd, capture_output=True, text=True))
        return figures(out, force_n, comp, onset_s + push_s, foot)


# ---- the judge -------------------------------------------------------------------

def _survived(r: dict) -> bool:
    return not r["fell"] and r["model_valid"]


def _state(r: dict) -> str:
    return "fell" if r["fell"] else ("invalid" if not r["model_valid"] else "survived")


def limits(foot: str = "centred") -> tuple[float, float]:
    """The band's front edge and the toe limit of the foot's outcomes."""
    f = FEET[foot]
    # The controller keeps the supporting CoP cop_margin_m inside the toe;
    # rounded: 0.05 - 0.005 is not 0.045 in binary.
    return f.boundary_m, round(f.toe_m - _row("walk_ctrl.cop_margin_m"), 6)


def judge(runs: dict[str, dict], foot: str = "centred") -> dict:
    """The four outcomes from the five runs' figures (RUNS' keys, each a
    RunFigures as a dict). Pure: no files, no sessions.

    Returns {"outcomes": {i..iv: bool}, "why": {i..iv: text of the deciding
    figures}, "figures": {run: the figures the outcomes rest on}}."""
    def zt(name):
        return runs[name]["zmp_true_max_m"]

    def cm(v):
        return "—" if v is None else f"{v * 100:.2f}"

    BAND_M, TOE_M = limits(foot)
    ok, why = {}, {}
    z6 = zt("6_on")
    # A fall inside the band is no outcome (i): the paper's robot walks on.
    ok["i"] = z6 is not None and z6 <= BAND_M and _survived(runs["6_on"])
    why["i"] = cm(z6) + ("" if _survived(runs["6_on"]) else f", {_state(runs['6_on'])}")

    on, off = runs["15_on"], runs["15_off"]
    zon, zoff = zt("15_on"), zt("15_off")

    def off_band_on_sole(v):
        return v is not None and BAND_M < v < TOE_M
    ok["ii"] = (_survived(on) and _survived(off) and off_band_on_sole(zon) and off_band_on_sole(zoff)
                and zon < zoff)
    why["ii"] = " / ".join(cm(zt(n)) if _survived(runs[n]) else _state(runs[n]) for n in ("15_on", "15_off"))
    if not ok["ii"] and _survived(on) and _survived(off):
        def where(v):
            return ("no single support" if v is None else "in the band" if v <= BAND_M else
                    "at the toe" if v >= TOE_M else None)
        w_on, w_off = where(zon), where(zoff)
        faults = ([f"both {w_on}"] if w_on and w_on == w_off else
                  [f"{word} {w}" for word, w in (("on", w_on), ("off", w_off)) if w])
        if zon is not None and zoff is not None and zon >= zoff:
            faults.append("on ≥ off")
        why["ii"] += ": " + ", ".join(faults)

    r20 = runs["20_off"]
    z20 = zt("20_off")
    pitch = r20["support_pitch_max_rad"]
    tipped = pitch is not None and pitch > TIP_RAD
    ok["iii"] = z20 is not None and z20 >= TOE_M and (r20["fell"] or tipped)
    why["iii"] = cm(z20) + (", fell" if r20["fell"] else (f", tip {pitch:.3f} rad" if tipped else
                            f", no fall, pitch {pitch:.3f} rad" if pitch is not None else ", no fall"))

    r = runs["20_on"]
    ok["iv"] = _survived(r) and r["steps_after_push"] >= MIN_STEPS_AFTER
    why["iv"] = (f"{r['steps_after_push']} steps" if _survived(r) else
                 f"fell at {r['fall_time_s']:.2f} s" if r["fell"] else
                 f"invalid ({', '.join(r['model_invalid_reasons']) or 'model left'})")

    figs = {n: {k: runs[n][k] for k in ("zmp_max_m", "zmp_true_max_m", "fell", "model_valid",
                                        "steps_after_push", "support_pitch_max_rad")} for n in RUNS}
    return {"outcomes": ok, "why": why, "figures": figs}


# ---- the grid --------------------------------------------------------------------

def run_point(omega: float, zeta: float, binary: Path = INPROC_BIN, foot: str = "centred") -> dict:
    """One grid point: its five sessions, judged."""
    runs = {name: asdict(run_session(binary, omega, zeta, f, comp, foot=foot)) for name, (f, comp) in RUNS.items()}
    j = judge(runs, foot)
    return {"omega_x": omega, "zeta": zeta, "k0_n_m": round(k0(omega), 2), "b0_ns_m": round(b0(omega, zeta), 2),
            "met": sum(j["outcomes"].values()), **j, "runs": runs}


def _marks(p: dict) -> str:
    return ", ".join(f"{o} {'✓' if p['outcomes'][o] else '✗'}" for o in OUTCOMES)


def grid(omegas: list[float], zetas: list[float], binary: Path = INPROC_BIN, jobs: int = 0,
         progress=sys.stderr, foot: str = "centred") -> list[dict]:
    """Every (W, Z), one pool task per point; sorted by W then Z."""
    calls = [(w, z, binary, foot) for w in omegas for z in zetas]
    points, t0 = [], time.monotonic()
    with executor.Pool(jobs) as pool:
        for done, (_, p) in enumerate(pool.run(run_point, calls), 1):
            points.append(p)
            if progress is not None:
                print(f"tradeoff [{done}/{len(calls)}] W {p['omega_x']:g} rad/s, Z {p['zeta']:g}: "
                      f"{p['met']}/4 ({_marks(p)})  [{time.monotonic() - t0:.0f} s]", file=progress, flush=True)
    return sorted(points, key=lambda p: (p["omega_x"], p["zeta"]))


def distance_to_default(omega: float, zeta: float) -> float:
    return math.hypot(math.log(omega / _row("walk_ctrl.base_omega_rad_s.x")),
                      math.log(zeta / _row("walk_ctrl.base_zeta")))


def choose(points: list[dict]) -> dict:
    """The point closest to the paper (the module's docstring says how)."""
    return min(points, key=lambda p: (-p["met"], distance_to_default(p["omega_x"], p["zeta"]),
                                      p["omega_x"], p["zeta"]))


# ---- the outputs -----------------------------------------------------------------

OUTCOME_TEXT = {
    "i": "(i) +6 N with compensation: the true ZMP inside the band",
    "ii": "(ii) +15 N: both survive, off the band but not on the toe, the compensated peak lower",
    "iii": "(iii) +20 N without compensation: the ZMP on the toe and a fall or a tip",
    "iv": f"(iv) +20 N with compensation: survives, {MIN_STEPS_AFTER} steps or more after the push",
}


# What the deciding figures of a cell are, for the closing paragraph.
OUTCOME_FIGURE = {"i": "true ZMP max, cm: ", "ii": "true ZMP max on / off, cm: ", "iii": "true ZMP max, cm: ",
                  "iv": ""}


def _cell(p: dict, o: str) -> str:
    return f"{'✓' if p['outcomes'][o] else '✗'} {p['why'][o]}"


def _setting(p: dict) -> str:
    return (f"W = {p['omega_x']:g} rad/s, Z = {p['zeta']:g} (K0 = {p['k0_n_m']:.0f} N/m, "
            f"B0 = {p['b0_ns_m']:.0f} N·s/m)")


def markdown(points: list[dict], chosen: dict, foot: str = "centred") -> str:
    BAND_M, TOE_M = limits(foot)
    f = FEET[foot]
    lines = ["| W (rad/s) | Z | K0 (N/m) | B0 (N·s/m) | (i) 6 N on: true ZMP max (cm) "
             "| (ii) 15 N on / off: true ZMP max (cm) | (iii) 20 N off: true ZMP max (cm) "
             "| (iv) 20 N on: steps after the push | met |",
             "|---:|---:|---:|---:|---|---|---|---|---:|"]
    for p in points:
        star = " **←**" if p is chosen else ""
        lines.append(f"| {p['omega_x']:g} | {p['zeta']:g} | {p['k0_n_m']:.0f} | {p['b0_ns_m']:.0f} | "
                     + " | ".join(_cell(p, o) for o in OUTCOMES) + f" | {p['met']}/4{star} |")
    missed = [o for o in OUTCOMES if not chosen["outcomes"][o]]
    if missed:
        miss_text = "; it misses " + "; ".join(f"{OUTCOME_TEXT[o]} ({OUTCOME_FIGURE[o]}{chosen['why'][o]})"
                                          for o in missed)
    else:
        miss_text = "; it meets all four"
    lines += [
        "",
        f"M0 = {m0_x_kg():g} kg in x: K0 = M0·W², B0 = 2·Z·√(M0·K0). Every run walks (biped-inproc --mode walk, "
        f"{DURATION_S:g} s) and is pushed at {PAPER_ONSET_S} s for {PUSH_S} s. ZMP figures are the plant's true "
        f"ZMP relative to the supporting ankle, maximum over single support up to a fall; on the {foot} foot "
        f"the band is {f.rear_m * 100:+.1f}..{BAND_M * 100:+.1f} cm, the toe limit {TOE_M * 100:.1f} cm, a tip a support-foot pitch over "
        f"{TIP_RAD} rad. \"invalid\": the plant left its model without falling (not survived).",
        "",
        f"Closest to the paper: {_setting(chosen)}, meeting {chosen['met']} of 4 outcomes{miss_text}. "
        f"Chosen as the setting meeting the most outcomes; among those meeting as many, the one nearest the "
        f"default W = {_row('walk_ctrl.base_omega_rad_s.x'):g} rad/s, Z = {_row('walk_ctrl.base_zeta'):g} by "
        f"sqrt(ln(W/W0)² + ln(Z/Z0)²).",
    ]
    return "\n".join(lines) + "\n"


def plot(points: list[dict], chosen: dict, omegas: list[float], zetas: list[float], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.patches import Rectangle
    met = np.full((len(zetas), len(omegas)), np.nan)
    by = {(p["omega_x"], p["zeta"]): p for p in points}
    for i, z in enumerate(zetas):
        for j, w in enumerate(omegas):
            if (w, z) in by:
                met[i, j] = by[(w, z)]["met"]
    fig, ax = plt.subplots(figsize=(1.0 * len(omegas) + 2.6, 0.8 * len(zetas) + 1.8))
    # Grid positions, not values: the W and Z lists need not be evenly spaced.
    im = ax.imshow(met, origin="lower", cmap=plt.get_cmap("viridis", 5), vmin=-0.5, vmax=4.5, aspect="auto")
    for i, z in enumerate(zetas):
        for j, w in enumerate(omegas):
            p = by.get((w, z))
            if p is not None:
                text = f"{p['met']}\n" + "".join("●" if p["outcomes"][o] else "○" for o in OUTCOMES)
                ax.text(j, i, text, ha="center", va="center", fontsize=9,
                        color="black" if p["met"] >= 3 else "white")
    j, i = omegas.index(chosen["omega_x"]), zetas.index(chosen["zeta"])
    ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=2.5))
    ax.set_xticks(range(len(omegas)), [f"{w:g}" for w in omegas])
    ax.set_yticks(range(len(zetas)), [f"{z:g}" for z in zetas])
    ax.set_xlabel("W, base impedance natural frequency in x (rad/s)")
    ax.set_ylabel("Z, damping ratio")
    ax.set_title(f"Paper outcomes met (of 4; ● i ii iii iv); red: closest to the paper "
                 f"(W {chosen['omega_x']:g}, Z {chosen['zeta']:g})", fontsize=8)
    fig.colorbar(im, ax=ax, ticks=range(5), label="outcomes met")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---- the command -----------------------------------------------------------------

def parse_list(text: str, option: str, lo: float, hi: float, unit: str = "") -> list[float]:
    """A comma list of numbers in lo..hi, sorted, without repeats; ValueError
    (a one-line message naming the option and the range) otherwise."""
    need = f"{option} needs a comma list of numbers in {lo:g}..{hi:g}{unit}"
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"{need}, got '{text}'") from None
    bad = [v for v in values if not (math.isfinite(v) and lo <= v <= hi)]
    if bad:
        raise ValueError(f"{need}, got {bad[0]:g}")
    return sorted(set(values))


def usage(args) -> str | None:
    """Why the arguments cannot run, or None; sets args.omegas and args.zetas."""
    try:
        args.omegas = parse_list(args.omega, "--omega", *OMEGA_RANGE, " rad/s")
        args.zetas = parse_list(args.zeta, "--zeta", *ZETA_RANGE)
    except ValueError as e:
        return str(e)
    if args.jobs < 0:
        return "--jobs needs N >= 0 (0: the cores)"
    if args.out.exists() and not args.out.is_dir():
        return f"--out {args.out} is a file, not a directory"
    return None


def main(args) -> int:
    bad = usage(args)
    if bad:
        print(f"biped-hil: {bad}", file=sys.stderr)
        return EXIT_USAGE
    binary = Path(args.binary) if args.binary is not None else INPROC_BIN
    if not binary.is_file():
        print(f"biped-hil: {binary} is missing; run make first", file=sys.stderr)
        return EXIT_NO_BINARY
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    progress = None if args.quiet else sys.stderr
    t0 = time.monotonic()
    if progress:
        print(f"tradeoff: {len(args.omegas)} W x {len(args.zetas)} Z = {len(args.omegas) * len(args.zetas)} "
              f"points x {len(RUNS)} sessions, {binary}; results in {out}", file=progress, flush=True)
    try:
        points = grid(args.omegas, args.zetas, binary, args.jobs, progress, args.foot)
    except executor.TaskError as e:
        print(f"biped-hil: tradeoff failed: {e}", file=sys.stderr)
        return EXIT_SESSION
    except KeyboardInterrupt:
        print("biped-hil: tradeoff interrupted; nothing written", file=sys.stderr)
        return 130
    chosen = choose(points)
    wall = round(time.monotonic() - t0, 1)
    doc = {"binary": str(binary), "omegas": args.omegas, "zetas": args.zetas, "m0_x_kg": m0_x_kg(),
           "push_start_s": PAPER_ONSET_S, "push_duration_s": PUSH_S, "duration_s": DURATION_S,
           "foot": args.foot, "band_m": limits(args.foot)[0], "toe_m": limits(args.foot)[1], "tip_rad": TIP_RAD, "min_steps_after": MIN_STEPS_AFTER,
           "runs": {n: {"force_n": f, "comp": c} for n, (f, c) in RUNS.items()},
           "wall_s": wall, "chosen": {"omega_x": chosen["omega_x"], "zeta": chosen["zeta"],
                                      "met": chosen["met"], "outcomes": chosen["outcomes"]},
           "points": points}
    (out / "tradeoff.json").write_text(json.dumps(doc, indent=1, ensure_ascii=False) + "\n")
    md = markdown(points, chosen, args.foot)
    (out / "tradeoff.md").write_text(f"# Base impedance trade-off\n\n{stamp('make tradeoff')}\n\n{md}")
    plot(points, chosen, args.omegas, args.zetas, out / "tradeoff.png")
    print(md, end="")
    print(f"files: {out / 'tradeoff.json'}, tradeoff.md, tradeoff.png ({wall:.0f} s)")
    return 0
