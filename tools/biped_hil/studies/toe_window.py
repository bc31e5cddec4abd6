"""Fig. 9's window (make paper's "Fig. 9 around its push" table;
docs/compensator.md, "At the sole limit a lift buys braking").

Fig. 9 holds where the compensated push stays short of the sole limit that
the uncompensated one reaches. This study runs the paper's scenario
(scenarios/paper.toml, as it stands) with pushes around +20 N at onsets
around 1.8 s, with and without compensation, in-process, and gives the
least toe-point gap of each from truth.csv: where both reach the limit,
and where only the uncompensated one does, is the window the named case
falls in.
"""
from __future__ import annotations

from ..config import scenario
from ..judge import paper_figures
from ..run import executor
from . import lift_tradeoff as lt

PUSHES_N = (18.0, 19.0, 20.0, 21.0, 22.0)
ONSETS_S = (1.75, 1.8, 1.85)


def _judge(comp: bool, push_n: float, onset_s: float) -> dict:
    return lt.judge_session(scenario.load("paper"), comp, push_n, onset_s)


def run(jobs: int = 0) -> dict:
    """{(push, onset): (judged without, judged with)}."""
    calls = [(c, p, o) for p in PUSHES_N for o in ONSETS_S for c in (False, True)]
    got = {}
    with executor.Pool(jobs) as pool:
        for i, result in pool.run(_judge, calls):
            got[calls[i]] = result
    return {(p, o): (got[(False, p, o)], got[(True, p, o)]) for p in PUSHES_N for o in ONSETS_S}


def _cell(off: dict, on: dict) -> str:
    def mm(j):
        g = j["min_toe_point_gap_m"]
        return "—" if g is None else f"{g * 1000:.1f}" + (" (fell)" if j["fell"] else "")
    held = on["min_toe_point_gap_m"] is not None and on["min_toe_point_gap_m"] >= paper_figures.INSIDE_TOE_M
    reached = off["min_toe_point_gap_m"] is not None and off["min_toe_point_gap_m"] <= paper_figures.AT_TOE_M
    mark = " ✓" if held and reached else ""
    return f"{mm(off)} / {mm(on)}{mark}"


def table(got: dict) -> str:
    lines = ["| push | " + " | ".join(f"onset {o:g} s" for o in ONSETS_S) + " |",
             "|---|" + "---|" * len(ONSETS_S)]
    for p in PUSHES_N:
        lines.append(f"| {p:g} N | " + " | ".join(_cell(*got[(p, o)]) for o in ONSETS_S) + " |")
    head = ("The least toe-point gap over the push's step and the next, without / with compensation (mm, "
            "truth.csv), on the paper's scenario. ✓: the uncompensated foot reaches its toe point within "
            f"{paper_figures.AT_TOE_M * 1000:g} mm and the compensated one stays "
            f"{paper_figures.INSIDE_TOE_M * 1000:g} mm inside it, Figs. 7-9's pair.")
    return head + "\n\n" + "\n".join(lines) + "\n"
