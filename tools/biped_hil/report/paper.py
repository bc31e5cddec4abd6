"""make paper: the paper's simulations (Section 5) as HIL sessions, the
equivalents of its Figures 4-9, and a report.

Five sessions, over SocketCAN by default (inside one VM boot on a host
without CAN): the walk without a push, +15 N with and without the
compensator, +20 N with and without it. The figures are drawn from what
the sessions recorded: the sensed ZMP and the compensator's command as
the controller reported them on the bus (FW_STATUS in bus.log), the base
and the feet from the plant's truth.csv.
"""
from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path

from ..judge import gait_metrics
from ..judge.trace import Trace, load_trace
from ..config import scenario
from ..run import session, vm
from ..config.foot import of_session
from ..paths import ROOT, VENV_BIN
from ..stamp import stamp

DURATION_S = 6.0          # the push ends at 2.0 s; 6 s leaves room for six steps after it


@dataclass(frozen=True)
class Case:
    key: str
    scenario: str
    comp: bool
    title: str
    push_n: float | None = None     # None: the scenario's
    lift: str | None = None         # the compensator's form, None: the scenario's


# The paper's cases, all on scenarios/paper.toml (the paper's foot, one base
# impedance and compensator setting), and the two pushed cases again with
# the compensator's form as the paper writes Eq. 13 (docs/compensator.md).
CASES = (
    Case("walk", "paper", True, "no disturbance", 0.0),
    Case("push15_on", "paper", True, "+15 N, compensation on", 15.0),
    Case("push15_off", "paper", False, "+15 N, compensation off", 15.0),
    Case("push20_on", "paper", True, "+20 N, compensation on", 20.0),
    Case("push20_off", "paper", False, "+20 N, compensation off", 20.0),
    Case("push15_on_eq13", "paper", True, "+15 N, compensation on, Eq. 13 as written", 15.0, "paper"),
    Case("push20_on_eq13", "paper", True, "+20 N, compensation on, Eq. 13 as written", 20.0, "paper"),
)

# The headline over the bus: the project's default robot (the centred foot),
# where +20 N fells the paper's controller without the compensator.
DEMO_CASES = (
    Case("push20_on", "push20", True, "+20 N, compensation on"),
    Case("push20_off", "push20", False, "+20 N, compensation off"),
)


def case_scenario(c: Case) -> scenario.Scenario:
    sc = scenario.load(c.scenario)
    if c.lift is not None:
        sc.comp_lift = c.lift
    return sc


def run_cases(out: Path, transport: str, duration_s: float = DURATION_S, quiet: bool = False,
              cases=CASES) -> dict:
    results = {}
    for i, c in enumerate(cases, 1):
        if not quiet:
            print(f"[{i}/{len(cases)}] {c.key}: {c.title} ({transport}, {duration_s:g} s)",
                  file=sys.stderr, flush=True)
        req = session.Request(scenario=case_scenario(c), out=out / c.key, transport=transport,
                              duration_s=duration_s, comp=c.comp, push_n=c.push_n, quiet=quiet)
        results[c.key] = session.run(req)
    return results


# --- what the figures read -------------------------------------------------

def _shade_phases(ax, tr: Trace, t0: float, t1: float):
    """Double supports grey: the band is the single support's."""
    import numpy as np
    ds = (tr.phase != gait_metrics.GAIT_SS)
    edges = np.flatnonzero(np.diff(ds.astype(int))) + 1
    starts = [0] + list(edges)
    for a, b in zip(starts, list(edges) + [len(ds)]):
        if ds[a] and tr.t[min(b, len(tr.t) - 1)] >= t0 and tr.t[a] <= t1:
            ax.axvspan(tr.t[a], tr.t[min(b, len(tr.t) - 1)], color="0.88", lw=0)


def _zmp_axes(ax, t0: float, t1: float, push: dict | None, foot):
    """The band's edges dashed and the sole's ends dotted, in cm from the ankle."""
    for edge in (foot.boundary_m, foot.rear_m):
        ax.axhline(edge * 100, color="tab:red", lw=0.8, ls="--")
    for end in (foot.toe_m, -foot.heel_m):
        ax.axhline(end * 100, color="0.4", lw=0.6, ls=":")
    if push and push.get("force_n"):
        ax.axvspan(push["start_s"], push["start_s"] + push["duration_s"], color="tab:orange", alpha=0.15, lw=0)
    ax.set_xlim(t0, t1)
    ax.set_ylim(-foot.heel_m * 100 - 3, foot.toe_m * 100 + 3)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("ZMP − supporting ankle (cm)")
    ax.grid(alpha=0.3)


def _foot_words(foot) -> str:
    return (f"the {foot.name} foot: sole {-foot.heel_m * 100:+.0f}..{foot.toe_m * 100:+.0f} cm, "
            f"band {foot.rear_m * 100:+.1f}..{foot.boundary_m * 100:+.1f} cm")


def ss_zmp_cm(tr: Trace):
    """The sensed ZMP in cm where the summary judges it: single support proper."""
    import numpy as np
    return np.where(tr.ss, tr.zmp_rel_m * 100, np.nan)


def ss_true_zmp_cm(tr: Trace):
    """The plant's true ZMP in cm over the same cycles."""
    import numpy as np
    return np.where(tr.ss, tr.true_zmp_rel_m * 100, np.nan)


def _two_rows(top, bottom, ylabels, title, xlim=None, push=None):
    """Two stacked panels over time; top and bottom are (t, y, style, label) lists."""
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, 1, figsize=(8, 4.8), sharex=True)
    for ax, curves, ylabel in zip(axes, (top, bottom), ylabels):
        for t, y, style, label in curves:
            ax.plot(t, y, style, lw=0.9, label=label)
        ax.set_ylabel(ylabel)
        if push:
            ax.axvspan(push[0], push[1], color="tab:orange", alpha=0.15, lw=0)
        if xlim:
            ax.set_xlim(*xlim)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[1].set_xlabel("time (s)")
    axes[0].set_title(title)
    axes[0].title.set_fontsize(9)
    return fig


def figures(out: Path, summaries: dict) -> list[tuple[str, str]]:
    """Draws the figures into out; returns (file name, caption) per figure."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = {c.key: load_trace(out / c.key) for c in CASES}
    foot = of_session(out / "walk")
    made = []

    def save(fig, name, caption):
        fig.tight_layout()
        fig.savefig(out / name, dpi=120)
        plt.close(fig)
        made.append((name, caption))

    _fig4(tr, foot, save)
    _fig5(tr, foot, summaries, save)
    _fig6(tr, save)
    _fig7_9(tr, foot, summaries, save)
    _fig8(tr, foot, summaries, save, out)
    return made


def _fig4(tr, foot, save):
    """Fig. 4: the walk without a disturbance, and its base trajectory."""
    import matplotlib.pyplot as plt
    w = tr["walk"]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    _shade_phases(ax, w, 0.3, DURATION_S)
    ax.plot(w.t, ss_zmp_cm(w), lw=0.9, label="sensed ZMP (single support)")
    ax.plot(w.t, ss_true_zmp_cm(w), lw=0.6, color="0.35", label="true ZMP (plant)")
    _zmp_axes(ax, 0.3, w.t[-1], None, foot)
    ax.set_title(f"Fig. 4: ZMP without disturbance ({_foot_words(foot)}; band dashed, sole dotted, "
                 "double supports grey)")
    ax.title.set_fontsize(8)
    ax.legend(fontsize=8, loc="lower right")
    save(fig, "fig4_zmp_walk.png", "ZMP without disturbance (the paper's Fig. 4).")
    curves = [(tr[key].truth, key, style) for key, style in (("walk", "-"), ("push15_on", "-"), ("push15_off", "--"))]
    fig = _two_rows([(d["t"], d["base_x"], style, key) for d, key, style in curves],
                    [(d["t"], d["base_z"] * 100, style, key) for d, key, style in curves],
                    ("base x (m)", "base z (cm)"),
                    "Base trajectory (truth): no push, and +15 N with and without compensation")
    save(fig, "fig4b_base_trajectory.png", "The base trajectory, x and z (the paper's Fig. 4, lower part).")


def _fig5(tr, foot, summaries, save):
    """Fig. 5: +15 N, with and without compensation (both forms), a closer view."""
    import matplotlib.pyplot as plt
    t0, t1 = 1.5, 3.2
    fig, ax = plt.subplots(figsize=(8, 3.6))
    _shade_phases(ax, tr["push15_on"], t0, t1)
    for key, style, what in (("push15_off", "--", "without compensation"), ("push15_on", "-", "planned lift"),
                             ("push15_on_eq13", ":", "Eq. 13 as written")):
        line, = ax.plot(tr[key].t, ss_zmp_cm(tr[key]), style, lw=1.0, label=f"sensed, {what}")
        ax.plot(tr[key].t, ss_true_zmp_cm(tr[key]), style, lw=0.6, color=line.get_color(), alpha=0.6,
                label=f"true, {what}")
    _zmp_axes(ax, t0, t1, summaries["push15_on"]["push"], foot)
    ax.set_title(f"Fig. 5: ZMP with +15 N at 1.8-2.0 s (orange), with and without compensation ({foot.name} foot)")
    ax.title.set_fontsize(9)
    ax.legend(fontsize=7, loc="lower left", ncol=2)
    save(fig, "fig5_zmp_15n.png", "ZMP with +15 N, with and without compensation (the paper's Fig. 5).")


def _fig6(tr, save):
    """Fig. 6: the compensator's desired base acceleration and its offset."""
    import matplotlib.pyplot as plt
    c = tr["push15_on"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 4.6), sharex=True)
    a1.plot(c.t, c.zdd_des, lw=0.9)
    a1.fill_between(c.t, 0, 1, where=c.comp_active > 0, transform=a1.get_xaxis_transform(),
                    color="tab:green", alpha=0.12, lw=0)
    a1.set_ylabel("desired base z̈ (m/s²)")
    a1.set_title("Fig. 6: the compensator's desired base acceleration, +15 N (green: ZMP outside, active)")
    a1.title.set_fontsize(9)
    a2.plot(c.t, c.dz * 100, lw=0.9)
    a2.set_ylabel("base height offset (cm)")
    a2.set_xlabel("time (s)")
    for a in (a1, a2):
        a.axvspan(1.8, 2.0, color="tab:orange", alpha=0.15, lw=0)
        a.grid(alpha=0.3)
        a.set_xlim(1.5, 3.5)
    save(fig, "fig6_zdd_desired_15n.png", "The desired base acceleration from the compensator and the offset it "
         "integrates, +15 N (the paper's Fig. 6).")


def _fig7_9(tr, foot, summaries, save):
    """Figs. 7 and 9: +20 N without and with compensation."""
    import matplotlib.pyplot as plt
    for key, name, num, what in (("push20_off", "fig7_zmp_20n_off.png", 7, "without"),
                                 ("push20_on", "fig9_zmp_20n_on.png", 9, "with")):
        x = tr[key]
        s = summaries[key]
        end = s["fall_time_s"] if s["fell"] else x.t[-1]
        fig, ax = plt.subplots(figsize=(8, 3.6))
        _shade_phases(ax, x, 1.5, end)
        ax.plot(x.t, ss_zmp_cm(x), lw=1.0, label="sensed ZMP")
        ax.plot(x.t, ss_true_zmp_cm(x), lw=0.6, color="0.35", label="true ZMP (plant)")
        ax.legend(fontsize=8, loc="lower left")
        _zmp_axes(ax, 1.5, max(end, 2.5), s["push"], foot)
        outcome = f"fell at {s['fall_time_s']:.2f} s ({s['fall_reason']})" if s["fell"] else "no fall"
        ax.set_title(f"Fig. {num}: ZMP with +20 N, {what} compensation: {outcome} ({foot.name} foot)")
        ax.title.set_fontsize(9)
        save(fig, name, f"ZMP with +20 N, {what} compensation (the paper's Fig. {num}).")


def _fig8(tr, foot, summaries, save, out_dir):
    """Fig. 8: the feet at +20 N without compensation: heights, pitch, and
    the supporting heel's depth in the pad (tipping: it leaves the pad)."""
    import json
    import numpy as np
    from ..judge.truth_judge import support
    d = tr["push20_off"].truth
    s = summaries["push20_off"]
    end = (s["fall_time_s"] + 0.1) if s["fell"] else d["t"][-1]
    sel = d["t"] <= end
    sides = (("l", "left"), ("r", "right"))
    fig = _two_rows([(d["t"][sel], d[f"foot_{k}_z"][sel] * 100, "-", f"{name} foot") for k, name in sides],
                    [(d["t"][sel], np.degrees(d[f"foot_{k}_pitch"][sel]), "-", f"{name} foot") for k, name in sides],
                    ("foot CoM height (cm)", "foot pitch (deg)"),
                    "Fig. 8: the feet with +20 N, without compensation (shaded: the supporting heel unloaded, "
                    "the toe carrying)", xlim=(1.5, min(max(end, 2.5), 3.5)), push=(1.8, 2.0))
    pad_m = json.loads((out_dir / "push20_off" / "plant.json").read_text())["geometry"]["pad_thickness_m"]
    sup = support(d, foot, pad_m)
    for ax in fig.axes:
        ax.fill_between(d["t"], 0, 1, where=sup.heel_lifted, transform=ax.get_xaxis_transform(),
                        color="tab:red", alpha=0.15, lw=0)
    fig.axes[1].axhline(10, color="tab:red", lw=0.8, ls="--")
    save(fig, "fig8_feet_20n_off.png", "The feet with +20 N, without compensation (the paper's Fig. 8).")


SUMMARY_KEYS = ("fell", "fall_reason", "fall_time_s", "steps", "steps_after_push", "zmp_max_m", "zmp_min_m",
                "zmp_true_max_m", "zmp_true_min_m",
                "time_outside_boundary_s", "compensation_active_s", "model_valid", "pad_max_penetration_m")


def model_cell(s: dict) -> str:
    """The plant's word on whether the case stayed inside its model, and the deepest pad point."""
    pen = s.get("pad_max_penetration_m") or {}
    deepest = f", pad {max(pen.values()) * 1e3:.2f} mm" if pen else ""
    if s.get("model_valid") is None:
        return "—"
    return ("yes" if s["model_valid"] else "NO (" + ", ".join(s.get("model_invalid_reasons") or []) + ")") + deepest


def summary_table(summaries: dict) -> str:
    head = "| case | transport | fell | fall | steps | steps after push | ZMP max (cm) | ZMP min (cm) | " \
           "true ZMP max (cm) | true ZMP min (cm) | outside band (s) | compensator active (s) | " \
           "inside the plant's model |"
    lines = [head, "|" + "---|" * 13]
    for c in CASES:
        s = summaries[c.key]
        fall = f"{s['fall_reason']} at {s['fall_time_s']:.2f} s" if s["fell"] else "—"
        sap = "—" if s.get("steps_after_push") is None else s["steps_after_push"]
        cm = (lambda v: "—" if v is None else f"{v * 100:+.1f}")
        lines.append(f"| {c.title} | {s['transport']} | {'yes' if s['fell'] else 'no'} | {fall} | {s['steps']} | "
                     f"{sap} | {cm(s['zmp_max_m'])} | {cm(s['zmp_min_m'])} | {cm(s.get('zmp_true_max_m'))} | "
                     f"{cm(s.get('zmp_true_min_m'))} | {s['time_outside_boundary_s']} | "
                     f"{s['compensation_active_s']} | {model_cell(s)} |")
    return "\n".join(lines) + "\n"


def report(out: Path, summaries: dict, made: list[tuple[str, str]]) -> Path:
    from dataclasses import asdict
    from ..studies import lift_height, lift_tradeoff, toe_window
    from . import paper_verdict as pv
    foot = of_session(out / "walk")
    titles = {c.key: c.title for c in CASES}
    judged = pv.judge_all(out, titles)
    traces = {k: load_trace(out / k) for k in ("push15_on", "push15_on_eq13")}
    heights = lift_height.run()
    window = toe_window.run()
    md = ["# The paper's simulations as HIL sessions", "", stamp("make paper") + " Each case is one session of "
          f"{DURATION_S:g} s on scenarios/paper.toml: {_foot_words(foot)} (docs/model.md, \"The foot\"); one base "
          "impedance and compensator setting for all of them. The summary's sensed ZMP is the controller's own "
          "(FW_STATUS on the bus), relative to the supporting ankle, in single support.", "",
          summary_table(summaries), "",
          "## The figures' claims, judged on the plant's truth", "",
          "Re-measured from truth.csv alone (tools/biped_hil/judge/truth_judge.py): the true ZMP over true single "
          "support, the push's step and the next; the toe point is the sole's toe where the foot's pose puts it.",
          "", pv.claims_table(pv.claims(judged, traces)), "", pv.judge_table(judged, titles), "",
          "## The bound", "",
          "The lowest true peak any vertical-base compensator could reach on the uncompensated run's horizontal "
          "demand, within the compensator's stroke, acceleration and load limits (tools/biped_hil/studies/lift_bound.py; "
          "docs/compensator.md, \"The bound\"); the causal bound starts at the ZMP's first exit and never brakes "
          "while it is out.", "", pv.bound_table(out, judged), "",
          "## The knobs", "", "The compensator's form and setting on the paper's robot over a family of pushes "
          "around the named case (tools/biped_hil/studies/lift_tradeoff.py), in-process.", "",
          lift_tradeoff.table(lift_tradeoff.run()), "",
          "## The walking height", "", "What a lift is worth against how bent the knees walk: raising the hip "
          "over a fixed stance foot straightens its knee, whose links then accelerate backwards and move the ZMP "
          "forwards, the more so the nearer straight the leg (tools/biped_hil/studies/lift_height.py; "
          "docs/compensator.md, \"What takes the lift back\"), in-process.", "",
          lift_height.table(heights, scenario.load("paper").base_height_m), "",
          "## Fig. 9 around its push", "", "Pushes around the named +20 N at onsets around 1.8 s "
          "(tools/biped_hil/studies/toe_window.py; docs/compensator.md, \"At the sole limit a lift buys "
          "braking\"), in-process: where both feet reach their sole limit, and where only the uncompensated one "
          "does.", "", toe_window.table(window), ""]
    for name, caption in made:
        md += [f"![{caption}]({name})", "", caption, ""]
    path = out / "report.md"
    path.write_text("\n".join(md))
    (out / "summaries.json").write_text(json.dumps(summaries, indent=1) + "\n")
    (out / "judged.json").write_text(json.dumps({k: v.as_dict() for k, v in judged.items()}, indent=1) + "\n")
    (out / "heights.json").write_text(json.dumps([asdict(r) for r in heights], indent=1) + "\n")
    (out / "toe_window.json").write_text(json.dumps([{"push_n": p, "onset_s": o, "off": a, "on": b}
                                                     for (p, o), (a, b) in window.items()], indent=1) + "\n")
    return path


def load_summaries(out: Path, cases=CASES) -> dict:
    return {c.key: json.loads((out / c.key / "summary.json").read_text()) for c in cases}


def _sessions(cmd_name: str, out: Path, transport: str, quiet: bool, cases) -> int:
    """Runs the cases; over SocketCAN on a host without CAN, inside one VM boot."""
    if transport == "socketcan" and not vm.host_can_run() and not vm.in_vm():
        cmd = [str(VENV_BIN / "biped-hil"), cmd_name, "--out", str(out), "--runs-only",
               "--transport", "socketcan"] + (["--quiet"] if quiet else [])
        try:
            rc = vm.run_in_vm(cmd, [out, ROOT / "build"])
        except vm.VmError as e:
            print(f"biped-hil: {e}", file=sys.stderr)
            return 3
        if rc != 0:
            print(f"biped-hil: the sessions in the VM failed (exit {rc})", file=sys.stderr)
            return 4
        return 0
    try:
        run_cases(out, transport, quiet=quiet, cases=cases)
    except session.SessionError as e:
        print(f"biped-hil: session failed: {e}", file=sys.stderr)
        return 4
    return 0


def _run_or_load(args, cmd_name: str, cases) -> tuple[Path, dict | None, int]:
    """The sessions (unless --draw-only), then their summaries (unless
    --runs-only): (out, summaries or None, exit code when None)."""
    out: Path = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    if not args.draw_only:
        rc = _sessions(cmd_name, out, args.transport, args.quiet, cases)
        if rc or args.runs_only:
            return out, None, rc
    try:
        summaries = load_summaries(out, cases)
        for c in cases:
            for name in ("bus.log", "truth.csv"):
                if not (out / c.key / name).is_file() or (out / c.key / name).stat().st_size == 0:
                    raise FileNotFoundError(2, "missing or empty", str(out / c.key / name))
        return out, summaries, 0
    except FileNotFoundError as e:
        print(f"biped-hil: no session in {out}: {e.filename}; run without --draw-only first", file=sys.stderr)
        return out, None, 2
    except (ValueError, KeyError) as e:
        print(f"biped-hil: a session in {out} is unreadable ({e}); run without --draw-only", file=sys.stderr)
        return out, None, 2


def demo_main(args) -> int:
    """make demo: +20 N with and without compensation over the bus."""
    out, summaries, rc = _run_or_load(args, "demo", DEMO_CASES)
    if summaries is None:
        return rc
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for c, style in zip(DEMO_CASES, ("-", "--")):
        tr = load_trace(out / c.key)
        s = summaries[c.key]
        outcome = f"fell at {s['fall_time_s']:.2f} s" if s["fell"] else "no fall"
        z, zt = ss_zmp_cm(tr), ss_true_zmp_cm(tr)
        if s["fell"]:
            z[tr.t > s["fall_time_s"]] = zt[tr.t > s["fall_time_s"]] = float("nan")   # on the ground: no ZMP to judge
        line, = ax.plot(tr.t, z, style, lw=1.0, label=f"{c.title}: {outcome} (sensed)")
        ax.plot(tr.t, zt, style, lw=0.6, color=line.get_color(), alpha=0.6, label=f"{c.title} (true)")
    foot = of_session(out / DEMO_CASES[0].key)
    _zmp_axes(ax, 1.5, DURATION_S, summaries[DEMO_CASES[0].key]["push"], foot)
    ax.set_title("+20 N at 1.8-2.0 s over SocketCAN: sensed and true ZMP in single support, with and without "
                 f"compensation ({foot.name} foot)")
    ax.title.set_fontsize(9)
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig_path = out / "demo_zmp_20n.png"
    fig.savefig(fig_path, dpi=120)
    plt.close(fig)
    for c in DEMO_CASES:
        s = summaries[c.key]
        what = (f"FELL ({s['fall_reason']} at {s['fall_time_s']:.2f} s)" if s["fell"]
                else f"walked on: {s['steps_after_push']} steps after the push")
        zmp = ("no single-support ZMP" if s["zmp_min_m"] is None or s["zmp_max_m"] is None
               else f"ZMP {s['zmp_min_m'] * 100:+.1f}..{s['zmp_max_m'] * 100:+.1f} cm sensed"
               + ("" if s.get("zmp_true_max_m") is None else
                  f", {s['zmp_true_min_m'] * 100:+.1f}..{s['zmp_true_max_m'] * 100:+.1f} cm true"))
        print(f"demo: {c.title} [{s['transport']}]: {what}; {zmp}, {s['time_outside_boundary_s']} s outside the band; "
              f"inside the plant's model: {model_cell(s)}")
    print(f"demo: figure {fig_path}")
    from . import animate
    for c in DEMO_CASES:
        path = out / c.key / f"walk.{animate.encoder('auto')}"
        n = animate.write(animate.load(out / c.key), path, title=c.title, quiet=args.quiet)
        print(f"demo: animation {path} ({n} frames)")
    return 0


def main(args) -> int:
    out, summaries, rc = _run_or_load(args, "paper", CASES)
    if summaries is None:
        return rc
    made = figures(out, summaries)
    path = report(out, summaries, made)
    print(summary_table(summaries), end="")
    outside = [c.title for c in CASES if summaries[c.key].get("model_valid") is False]
    print("paper: every case stayed inside the plant's model" if not outside else
          f"paper: OUTSIDE the plant's model, so they count for nothing: {'; '.join(outside)}")
    print(f"report: {path}")
    print(f"figures: {', '.join(str(out / n) for n, _ in made)}")
    return 0
