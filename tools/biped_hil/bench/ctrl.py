"""The controller's cost per control cycle (part of make bench).

A recorded in-process walk's bus.log is replayed through the node
(build/walk-cost) under valgrind --tool=callgrind, one profile dump per
control cycle: the instructions of fw_app_end_cycle, i.e. the estimator,
the gait, the walking controller, the sensed ZMP and the frame packing of
one cycle. The counts are x86-64 instructions of the float build: a proxy
for a Cortex-M4F, whose single-precision FPU makes the float build the one
that would run there; the budget assumes about 1.25 cycles per instruction
at 170 MHz and 1 kHz (170,000 cycles per control period).
"""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from ..judge import gait_metrics
from ..bus import protocol
from ..config import scenario
from ..run import session
from ..paths import BUILD

M4_HZ = 170e6
CPI = 1.25
PERIOD_S = protocol.CYCLE_S
FW_STATE_WALK = 3          # FW_STATUS st_state (protocol/biped.dbc)
SEGMENTS = {0: "initial double support", 1: "single support", 2: "double support", 3: "final double support",
            4: "at rest", 15: "not walking"}


def touchdown_cycles(truth: Path) -> set[int]:
    """The cycles from 2 before to 20 after each touchdown in the plant's truth."""
    import numpy as np
    d = gait_metrics.load_truth(truth)
    cycles = set()
    for side in ("l", "r"):
        fz = d[f"fz_{side}"]
        down = np.where((fz[1:] > 8.0) & (fz[:-1] <= 8.0))[0] + 1
        for k in down:
            cycles.update(range(k - 2, k + 20))     # the first 20 ms of a touchdown
    return cycles


def _profile(valgrind: str, out: Path, name: str, duration_s: float) -> dict:
    """One scenario's walk, recorded in-process and replayed through the node
    under callgrind: the instructions of each walking cycle, and where."""
    rec = out / name
    sc = scenario.load(name)
    s = session.run(session.Request(scenario=sc, out=rec, transport="inprocess", duration_s=duration_s,
                                    quiet=True))
    dumps = out / "callgrind"
    shutil.rmtree(dumps, ignore_errors=True)
    dumps.mkdir(parents=True)
    cmd = [valgrind, "--tool=callgrind", "--collect-atstart=no", f"--callgrind-out-file={dumps / 'cg'}",
           str(BUILD / "walk-cost"), str(rec / "bus.log"), *sc.controller_args()]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    counts = {}
    for f in dumps.glob("cg.*"):
        text = f.read_text()
        part = re.search(r"^part: (\d+)", text, re.M)
        summ = re.search(r"^summary: (\d+)", text, re.M)
        if part and summ:
            counts[int(part.group(1)) - 1] = int(summ.group(1))   # part 1 is cycle 0
    shutil.rmtree(dumps)
    statuses = gait_metrics.statuses(rec / "bus.log")
    walking = [k for k in sorted(counts) if k < len(statuses["cycle"]) and statuses["st_state"][k] == FW_STATE_WALK]
    return {"counts": counts, "walking": walking, "statuses": statuses, "rec": rec, "fell": s["fell"]}


def _share(n: int) -> float:
    return 100.0 * n * CPI / (M4_HZ * PERIOD_S)


# The modes beyond the paper, each where it does its most: stepping under a push.
MODE_CASES = (("paper (the walk)", "walk"), ("paper + comp, +20 N", "push20"),
              ("dcm + stepping + comp, +20 N", "push20_step"))


def controller_section(out: Path, duration_s: float = 10.0) -> tuple[list[str], dict]:
    valgrind = shutil.which("valgrind")
    if not valgrind:
        return (["## Controller cost per cycle", "",
                 "valgrind is not installed ('make setup' installs it); section skipped.", ""], {})
    prof = _profile(valgrind, out, "walk", duration_s)
    counts, walking, statuses = prof["counts"], prof["walking"], prof["statuses"]
    ir = sorted(counts[k] for k in walking)
    median = ir[len(ir) // 2]
    start_k = walking[0]                       # gait_plan_place: the plan's start
    steady = walking[1:]
    worst_k = max(steady, key=lambda k: counts[k])
    touch = touchdown_cycles(prof["rec"] / "truth.csv")
    td = [counts[k] for k in walking if k in touch]
    td_worst = max(td) if td else None
    share = _share
    seg = SEGMENTS.get(int(statuses["st_gait_phase"][worst_k]), "?")
    figs = {"cycles": len(walking), "median_ir": median, "p99_ir": ir[int(0.99 * (len(ir) - 1))],
            "worst_ir": counts[worst_k], "worst_cycle": worst_k, "worst_segment": seg,
            "start_cycle_ir": counts[start_k], "m4_start_pct": round(share(counts[start_k]), 1),
            "touchdown_worst_ir": td_worst, "m4_median_pct": round(share(median), 1),
            "m4_worst_pct": round(share(counts[worst_k]), 1), "walk_fell": prof["fell"]}
    md = [
        "## Controller cost per control cycle",
        "",
        f"Instructions of one `fw_app_end_cycle` (estimator, gait, walking controller, ZMP, frames), counted "
        f"by callgrind over the {len(walking)} walking cycles of a {duration_s:g} s in-process walk replayed "
        "through the node (`build/walk-cost`). x86-64 instructions of the float build; the Cortex-M4F "
        f"share assumes {CPI} cycles per instruction at {M4_HZ / 1e6:g} MHz, 1 kHz.",
        "",
        "| cycle | instructions | share of a 170 MHz M4F at 1 kHz |",
        "|---|---|---|",
        f"| median | {median:,} | {share(median):.1f} % |",
        f"| 99th percentile | {figs['p99_ir']:,} | {share(figs['p99_ir']):.1f} % |",
        f"| worst (cycle {worst_k}, {seg}) | {counts[worst_k]:,} | {share(counts[worst_k]):.1f} % |",
    ]
    if td_worst:
        md.append(f"| worst within 20 ms of a touchdown | {td_worst:,} | {share(td_worst):.1f} % |")
    md.append(f"| the walk's first cycle (cycle {start_k}: `gait_plan_place`, the plan's start) | "
              f"{counts[start_k]:,} | {share(counts[start_k]):.1f} % |")
    md += ["", "### By balance mode", "",
           "The same count for each mode, where it works hardest; the walk's first cycle (the plan's start) left "
           "out of the worst.", "",
           "| mode | cycles | median | 99th percentile | worst | worst share of the M4F |",
           "|---|---|---|---|---|---|"]
    figs["modes"] = {}
    for label, name in MODE_CASES:
        p = prof if name == "walk" else _profile(valgrind, out, name, duration_s)
        vals = sorted(p["counts"][k] for k in p["walking"][1:])
        row = {"median_ir": vals[len(vals) // 2], "p99_ir": vals[int(0.99 * (len(vals) - 1))],
               "worst_ir": vals[-1], "fell": p["fell"]}
        figs["modes"][label] = row
        md.append(f"| {label} | {len(vals)} | {row['median_ir']:,} | {row['p99_ir']:,} | {row['worst_ir']:,} | "
                  f"{share(row['worst_ir']):.1f} % |")
    md.append("")
    return md, figs
