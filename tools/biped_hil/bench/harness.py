"""The harness's own cost: `biped-hil run --transport inprocess` of the 10 s
walk, timed from outside as a user meets it (interpreter, checks, the
runner, the summary), beside the runner alone on the same walk writing
the same files (truth.csv, bus.log; speed.walk_wall_s). Interleaved runs, the fastest of each:
background load only ever slows a run down."""
from __future__ import annotations

import subprocess
import time
from pathlib import Path

from ..paths import INPROC_BIN, VENV_BIN
from .speed import WALK_S, walk_wall_s

REPEATS = 5


def _run_wall_s(out: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run([str(VENV_BIN / "biped-hil"), "run", "--scenario", "walk", "--out", str(out),
                    "--transport", "inprocess", "--duration", repr(WALK_S), "--quiet"],
                   check=True, capture_output=True)
    return time.perf_counter() - t0


def harness_section(out: Path, repeats: int = REPEATS) -> tuple[list[str], dict]:
    out.mkdir(parents=True, exist_ok=True)
    runs = {"hil": [], "runner": []}
    for _ in range(repeats):
        runs["hil"].append(_run_wall_s(out / "run"))
        runs["runner"].append(walk_wall_s(INPROC_BIN, outputs=True))
    hil_s, runner_s = min(runs["hil"]), min(runs["runner"])
    figs = {"walk_s": WALK_S, "repeats": repeats, "biped_hil_run_s": round(hil_s, 3),
            "runner_alone_s": round(runner_s, 3), "run_over_runner": round(hil_s / runner_s, 2)}
    md = [
        "## The harness's own cost",
        "",
        f"The {WALK_S:g} s walk, in-process, timed from outside; fastest of {repeats} interleaved runs. "
        "`biped-hil run` includes the interpreter, the checks of its options against the programs' ranges, "
        "the runner, and the summary (bus.log and truth.csv read once each). The runner alone runs the same "
        "walk and writes the same truth.csv and bus.log (`speed.walk_wall_s`).",
        "",
        "| run | wall s |",
        "|---|---|",
        f"| `biped-hil run --transport inprocess` | {hil_s:.3f} |",
        f"| `build/biped-inproc` alone | {runner_s:.3f} |",
        "",
        f"`biped-hil run` / runner alone: **{hil_s / runner_s:.2f}x**.",
        "",
    ]
    return md, figs
