"""Session speed against the plant as it was, measured side by side.

Part of `make bench` (bench.py calls speed_section). The "before" is a
build of BASELINE_COMMIT, the last commit with the old plant (0.1 ms steps,
hinges and a Plane2D joint, printf output, a pad force held from 0.95
t_pad), made from this repository's own history into build/bench/baseline.
Each figure is the fastest of `repeats` runs, the two builds interleaved:
load only ever slows a run down. Nothing here is asserted.
"""
from __future__ import annotations

import json
import subprocess
import tempfile
import time
from pathlib import Path

from ..studies import convergence
from .plant import run_plant_bench
from ..paths import BUILD, INPROC_BIN, ROOT, VENV_BIN

BASELINE_COMMIT = "353347f"
WALK_S = 10.0
SWEEP_ARGS = ["--no-pulls", "--max-force", "40"]   # 8 onsets, pushes, with and without compensation


def build_baseline(out: Path) -> Path:
    """The baseline's build directory, made once from `git archive` of it."""
    src = out / "src"
    if not (src / "build" / "biped-inproc").exists():
        src.mkdir(parents=True, exist_ok=True)
        tree = subprocess.run(["git", "-C", str(ROOT), "archive", BASELINE_COMMIT], check=True,
                              capture_output=True).stdout
        subprocess.run(["tar", "-x", "-C", str(src)], input=tree, check=True)
        subprocess.run(["make", "-C", str(src), f"VENV={ROOT / '.venv'}", "-j2", "build/biped-inproc",
                        "build/plant-bench"], check=True, capture_output=True, text=True)
    return src / "build"


def walk_wall_s(binary: Path, outputs: bool, substeps: int | None = None) -> float:
    """Wall time of the 10 s in-process walk, with truth.csv and bus.log or without."""
    with tempfile.TemporaryDirectory(prefix="bench-") as tmp:
        cmd = [str(binary), "--out", tmp, "--duration", repr(WALK_S), "--mode", "walk", "--quiet"]
        if substeps:
            cmd += ["--substeps", str(substeps)]
        if outputs:
            cmd += ["--bus-log", str(Path(tmp) / "bus.log")]
        else:
            cmd += ["--no-truth"]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        return time.perf_counter() - t0


def sweep_wall_s(jobs: int, out: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run([str(VENV_BIN / "biped-hil"), "sweep", "--out", str(out / f"sweep-{jobs}"), "--jobs",
                    str(jobs), *SWEEP_ARGS], check=True, capture_output=True)
    return time.perf_counter() - t0


def measure(out: Path, repeats: int = 3) -> dict:
    base = build_baseline(out / "baseline")
    before, after, after_quiet = [], [], []
    for _ in range(repeats):
        before.append(walk_wall_s(base / "biped-inproc", True))
        after.append(walk_wall_s(INPROC_BIN, True))
        after_quiet.append(walk_wall_s(INPROC_BIN, False))
    old_plant = [run_plant_bench(base / "plant-bench", 5.0, 10) for _ in range(repeats)]
    new_plant = [run_plant_bench(BUILD / "plant-bench", 5.0, 5) for _ in range(repeats)]
    figs = {
        "baseline_commit": BASELINE_COMMIT,
        "walk_rtf_before": WALK_S / min(before), "walk_rtf_after": WALK_S / min(after),
        "walk_rtf_after_no_output": WALK_S / min(after_quiet),
        "us_per_substep_before": min(r["us_per_substep"] for r in old_plant),
        "us_per_substep_after": min(r["us_per_substep"] for r in new_plant),
        "sweep_wall_s_1_worker": sweep_wall_s(1, out), "sweep_wall_s_2_workers": sweep_wall_s(2, out),
    }
    figs["walk_rtf_ratio"] = figs["walk_rtf_after"] / figs["walk_rtf_before"]
    figs["output_share_pct"] = 100.0 * (1.0 - min(after_quiet) / min(after))
    figs["sweep_speedup_2_workers"] = figs["sweep_wall_s_1_worker"] / figs["sweep_wall_s_2_workers"]
    figs["convergence"] = {c: {str(n): r for n, r in rows.items()} for c, rows in convergence.study().items()}
    (out / "speed.json").write_text(json.dumps(figs, indent=1) + "\n")
    return figs


def speed_section(out: Path) -> tuple[list[str], dict]:
    out.mkdir(parents=True, exist_ok=True)
    f = measure(out)
    table = convergence.markdown({c: {int(n): r for n, r in rows.items()} for c, rows in f["convergence"].items()})
    md = [
        "## Session speed, before and after",
        "",
        f"The 10 s walk in-process on one core, this build against a build of `{BASELINE_COMMIT}` (the plant "
        "before its speed work: 0.1 ms steps, hinges and a Plane2D joint, printf output), interleaved, fastest "
        "of 3 each:",
        "",
        "| figure | before | after |",
        "|---|---|---|",
        f"| real-time factor, with truth.csv and bus.log | {f['walk_rtf_before']:.1f} | {f['walk_rtf_after']:.1f} |",
        f"| real-time factor, no output | — | {f['walk_rtf_after_no_output']:.1f} |",
        f"| µs per physics sub-step (plant-bench, plant alone) | {f['us_per_substep_before']:.2f} (0.1 ms) | "
        f"{f['us_per_substep_after']:.2f} (0.2 ms) |",
        "",
        f"After / before: **{f['walk_rtf_ratio']:.2f}×**. Share of the loop spent writing truth.csv and bus.log: "
        f"{f['output_share_pct']:.0f} %.",
        "",
        f"The sweep (`biped-hil sweep {' '.join(SWEEP_ARGS)}`: 8 onsets × comp on/off, pushes): "
        f"{f['sweep_wall_s_1_worker']:.1f} s on 1 worker, {f['sweep_wall_s_2_workers']:.1f} s on 2 "
        f"({f['sweep_speedup_2_workers']:.2f}×).",
        "",
        "### The sub-step against a 0.05 ms reference (docs/plant.md, \"The sub-step\")",
        "",
        *table,
        "",
    ]
    return md, f
