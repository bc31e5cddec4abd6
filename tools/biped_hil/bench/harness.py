"""The harness's own cost: `biped-hil run --transport inprocess` of the 10 s
walk, timed from outside as a user meets it (interpreter, checks, the
runner, the summary), beside the runner alone with the same options and
the same files (truth.csv, bus.log). Interleaved runs, the fastest of each:
background load only ever slows a run down."""
from __future__ import annotations

import subprocess
import time
from pathlib import Path

from ..config import scenario
from ..paths import INPROC_BIN, VENV_BIN
from ..run import session

WALK_S = 10.0
REPEATS = 5


def _timed(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


def harness_section(out: Path, repeats: int = REPEATS) -> tuple[list[str], dict]:
    out.mkdir(parents=True, exist_ok=True)
    req = session.Request(scenario=scenario.load("walk"), out=out / "run", transport="inprocess",
                          duration_s=WALK_S, quiet=True)
    hil = [str(VENV_BIN / "biped-hil"), "run", "--scenario", "walk", "--out", str(out / "run"),
           "--transport", "inprocess", "--duration", repr(WALK_S), "--quiet"]
    alone_dir = out / "alone"
    alone_dir.mkdir(exist_ok=True)
    runner = [str(INPROC_BIN), "--out", str(alone_dir), *session.inproc_args(req),
              "--bus-log", str(alone_dir / "bus.log"), "--quiet"]
    runs = {"hil": [], "runner": []}
    for _ in range(repeats):
        runs["hil"].append(_timed(hil))
        runs["runner"].append(_timed(runner))
    hil_s, runner_s = min(runs["hil"]), min(runs["runner"])
    figs = {"walk_s": WALK_S, "repeats": repeats, "biped_hil_run_s": round(hil_s, 3),
            "runner_alone_s": round(runner_s, 3), "run_over_runner": round(hil_s / runner_s, 2)}
    md = [
        "## The harness's own cost",
        "",
        f"The {WALK_S:g} s walk, in-process, timed from outside; fastest of {repeats} interleaved runs. "
        "`biped-hil run` includes the interpreter, the checks of its options against the programs' ranges, "
        "the runner, and the summary (bus.log and truth.csv read once each). The runner alone writes the "
        "same truth.csv and bus.log.",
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
