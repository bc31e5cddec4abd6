"""The walking height against what a lift is worth on the paper's robot
(make paper's "The walking height" table; docs/compensator.md, "What takes
the lift back" and "The paper's robot").

Raising the hip over a fixed stance foot straightens the knee, and the
knee's backward travel per unit of lift grows without bound as the leg
nears straight (for a two-link leg of links L and hip-ankle distance d,
d(knee x)/dd = -d / (4 sqrt(L^2 - d^2/4))). The links' backward
acceleration moves the ZMP forwards, against the load the lift adds. The
walking height z0 decides how near straight the knees are, so this study
runs the paper's scenario (its foot and compensator setting) at several
heights, only the gait's z0 changed, in-process and judged on truth.csv:

- the figures' named cases (no push, +15 N and +20 N at 1.8 s), with and
  without compensation; without it, whether the robot shows what the
  paper shows of its own robot (Figs. 4, 5 and 7-8: paper_figures'
  uncompensated_figures_hold);
- the knobs' family of pushes (lift_tradeoff), with and without;
- a probe of the walk itself: a small push at onsets over one gait cycle,
  with and without, counting falls.

The paper gives no height. Its robot is taken at the lowest height of
the grid whose uncompensated robot shows the paper's uncompensated
figures (paper_height): the most bent knees the paper's own robot allows.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..config import scenario
from ..judge import paper_figures
from ..judge.truth_judge import Judgement
from ..run import executor
from . import lift_tradeoff as lt
from .sweep import onsets

HEIGHTS_M = (0.50, 0.51, 0.52, 0.53, 0.54, 0.56)   # below the gait's own z0, which the table adds
NAMED = ((0.0, 1.8), (15.0, 1.8), (20.0, 1.8))
PROBE_N = 10.0
PROBE_ONSETS = 8
PROBE_DURATION_S = 5.0           # the probe's last onset plus two steps


@dataclass
class Row:
    height_m: float
    uncompensated_figures: bool   # Figs. 4, 5 and 7-8 without compensation hold here
    fig5_lower_m: float        # +15 N: the peak without less the peak with
    fig5_longer_s: float       # +15 N: time past the band with less without
    fig9_toe_gap_m: tuple      # +20 N: the least toe-point gap (without, with)
    family_gain_m: float       # the family's mean peak lowering
    family_longer_s: float     # ... and its worst lengthening of the time past the band
    falls: tuple               # the family's and the probe's falls (without, with)
    probe_n: int               # the probe's runs per side


def _scenario(height_m: float):
    sc = scenario.load("paper")
    sc.base_height_m = height_m
    return sc


def _judge(height_m: float, comp: bool, push_n: float, onset_s: float, duration_s: float) -> dict:
    return lt.judge_session(_scenario(height_m), comp, push_n, onset_s, duration_s)


def calls(height_m: float) -> list[tuple]:
    family = [(p, o, lt.DURATION_S) for p in lt.PUSHES_N for o in lt.ONSETS_S]
    named = [(p, o, lt.DURATION_S) for p, o in NAMED]
    probe = [(PROBE_N, o, PROBE_DURATION_S) for o in onsets(PROBE_ONSETS)]
    return [(height_m, comp, *c) for c in (*named, *family, *probe) for comp in (False, True)]


def heights() -> tuple:
    """The heights studied, the gait's own z0 last."""
    from ..config.programs import node_params
    return (*HEIGHTS_M, float(node_params()["gait.base_z_m"]["default"]))


def run(jobs: int = 0) -> list[Row]:
    import numpy as np
    todo = [c for h in heights() for c in calls(h)]
    got = {}
    with executor.Pool(jobs) as pool:
        for i, result in pool.run(_judge, todo):
            got[todo[i]] = result
    rows = []
    for h in heights():
        def pair(p, o, d=lt.DURATION_S):
            return got[(h, False, p, o, d)], got[(h, True, p, o, d)]
        walk, f5, f9 = (pair(p, o) for p, o in NAMED)
        figs = paper_figures.uncompensated_figures_hold(*(Judgement(**r[0]) for r in (walk, f5, f9)))
        fam = [pair(p, o) for p in lt.PUSHES_N for o in lt.ONSETS_S]
        probe = [pair(PROBE_N, o, PROBE_DURATION_S) for o in onsets(PROBE_ONSETS)]
        rows.append(Row(
            height_m=h, uncompensated_figures=figs, fig5_lower_m=f5[0]["peak_m"] - f5[1]["peak_m"],
            fig5_longer_s=f5[1]["outside_s"] - f5[0]["outside_s"],
            fig9_toe_gap_m=(f9[0]["min_toe_point_gap_m"], f9[1]["min_toe_point_gap_m"]),
            family_gain_m=float(np.mean([a["peak_m"] - b["peak_m"] for a, b in fam])),
            family_longer_s=float(max(b["outside_s"] - a["outside_s"] for a, b in fam)),
            falls=tuple(sum(bool(r[k]["fell"]) for r in runs) for runs in (fam, probe) for k in (0, 1)),
            probe_n=len(probe)))
    return rows


def paper_height(rows: list[Row]) -> float | None:
    """The lowest height whose uncompensated robot shows the paper's uncompensated figures."""
    fit = [r.height_m for r in rows if r.uncompensated_figures]
    return min(fit) if fit else None


def _mm(v: float | None) -> str:
    return "—" if v is None else f"{v * 1000:.1f} mm"


def table(rows: list[Row], scenario_height_m: float | None = None) -> str:
    lines = ["| z0 | Figs. 4, 5, 7-8 without compensation | +15 N: peak lower | +15 N: longer past the band | "
             "+20 N: toe-point gap, off / on | family: peak lower, mean | family: longer, worst | "
             f"family falls, off / on | {PROBE_N:g} N probe falls, off / on |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        gap = " / ".join(_mm(g) for g in r.fig9_toe_gap_m)
        mark = " (paper.toml)" if scenario_height_m is not None and abs(r.height_m - scenario_height_m) < 1e-9 else ""
        lines.append(f"| {r.height_m:g} m{mark} | {'yes' if r.uncompensated_figures else 'no'} | "
                     f"{r.fig5_lower_m * 1000:+.1f} mm | {r.fig5_longer_s * 1000:+.0f} ms | "
                     f"{gap} | {r.family_gain_m * 1000:+.1f} mm | {r.family_longer_s * 1000:+.0f} ms | "
                     f"{r.falls[0]} / {r.falls[1]} | {r.falls[2]} / {r.falls[3]} of {r.probe_n} |")
    chosen = paper_height(rows)
    head = (f"The paper's scenario at each walking height z0 (the gait's base_z_m; the last row is the gait's own), "
            "nothing else changed. The named pushes at 1.8 s; the family is the knobs' "
            f"({len(lt.PUSHES_N) * len(lt.ONSETS_S)} pushes); the probe is {PROBE_N:g} N at {PROBE_ONSETS} onsets "
            f"over one gait cycle, {PROBE_DURATION_S:g} s sessions. All on truth.csv. The lowest height whose robot "
            "shows the paper's figures without compensation: "
            + ("none" if chosen is None else f"{chosen:g} m") + ".")
    return head + "\n\n" + "\n".join(lines) + "\n"
