"""The physics sub-step against a fine reference: the evidence behind the
plant's default step (docs/plant.md, "The sub-step").

Each case runs in-process at the reference step and at the steps under
test; every figure compares a step's run with the reference run of the
same case, judged on the plant's truth. `make bench` writes the whole
table; tests/test_plant_physics.py holds the default step to the bounds.
"""
from __future__ import annotations

import json
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..judge import gait_metrics
from ..paths import INPROC_BIN

REF_SUBSTEPS = 20                     # 0.05 ms
STEPS_UNDER_TEST = (10, 5, 4, 3, 2)   # 0.1 .. 0.5 ms

# The bounds the default step must meet (docs/plant.md, "The sub-step").
BOUNDS = {
    "drop_base_z_mm": 0.050,          # a 1 cm drop of the standing robot: the landing's base height
    "drop_fz_pct": 1.5,               # ... and the foot force, of its peak
    "walk_base_z_mm": 0.05,           # the 10 s walk's base height, whole run
    "distance_mm": 1.0,               # any unfallen walk's travel
    "fall_time_ms": 5.0,              # when a pushed run falls
}

CASES = {
    # name: (biped-inproc arguments, duration s)
    "drop": (["--param", "start_on_ground=0", "--param", "base_z0_m=0.633"], 1.0),
    "walk": (["--mode", "walk"], 10.0),
    "push15_on": (["--mode", "walk", "--push", "15", "--comp", "on"], 6.0),
    "push15_off": (["--mode", "walk", "--push", "15", "--comp", "off"], 6.0),
    "push20_on": (["--mode", "walk", "--push", "20", "--comp", "on"], 6.0),
    "push20_off": (["--mode", "walk", "--push", "20", "--comp", "off"], 6.0),
}


@dataclass
class Run:
    plant: dict
    truth: dict


def run_case(case: str, substeps: int, binary: Path = INPROC_BIN) -> Run:
    args, duration = CASES[case]
    with tempfile.TemporaryDirectory(prefix="conv-") as tmp:
        cmd = [str(binary), "--out", tmp, "--quiet", "--duration", repr(duration), "--substeps", str(substeps),
               *args]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")
        return Run(json.loads((Path(tmp) / "plant.json").read_text()),
                   gait_metrics.load_truth(Path(tmp) / "truth.csv"))


def compare(case: str, run: Run, ref: Run) -> dict:
    """A step's run against the reference, up to the reference's fall."""
    p, t, rp, rt = run.plant, run.truth, ref.plant, ref.truth
    n = min(len(t["t"]), len(rt["t"]))
    if rp["fell"]:
        n = min(n, int(round(rp["fall_time_s"] * 1000)))
    row = {"fell": p["fell"], "ref_fell": rp["fell"], "model_valid": p["model_valid"],
           "pen_max_mm": 1e3 * max(p["pad_max_penetration_m"].values()),
           "base_z_mm": 1e3 * float(np.max(np.abs(t["base_z"][:n] - rt["base_z"][:n])))}
    if case == "drop":
        peak = float(np.max(rt["fz_l"][:n]))
        row["fz_pct"] = 100.0 * float(np.max(np.abs(t["fz_l"][:n] - rt["fz_l"][:n]))) / peak
    if p["fell"] and rp["fell"]:
        row["fall_time_ms"] = 1e3 * abs(p["fall_time_s"] - rp["fall_time_s"])
    if not rp["fell"] and case != "drop":
        steps, dist = gait_metrics.steps_from_truth(t, None)
        rsteps, rdist = gait_metrics.steps_from_truth(rt, None)
        row.update(steps=steps, ref_steps=rsteps, distance_mm=1e3 * abs(dist - rdist))
    return row


def study(substeps=STEPS_UNDER_TEST, cases=tuple(CASES), progress=None) -> dict:
    """{case: {substeps: row}} for every case and step under test."""
    out: dict = {}
    for case in cases:
        ref = run_case(case, REF_SUBSTEPS)
        out[case] = {}
        for n in substeps:
            out[case][n] = compare(case, run_case(case, n), ref)
            if progress:
                progress(f"convergence: {case} at {1.0 / n:.3g} ms")
    return out


def markdown(table: dict) -> list[str]:
    steps = sorted({n for rows in table.values() for n in rows}, reverse=True)
    lines = ["| case | figure (against 0.05 ms) | " + " | ".join(f"{1.0 / n:.3g} ms" for n in steps) + " |",
             "|---|---|" + "---|" * len(steps)]

    def cell(row, key, fmt):
        v = row.get(key)
        return "—" if v is None else format(v, fmt)

    for case, rows in table.items():
        figures = [("outcome", None), ("base_z_mm", ".3f"), ("pen_max_mm", ".3f")]
        if case == "drop":
            figures.append(("fz_pct", ".2f"))
        if any("fall_time_ms" in r for r in rows.values()):
            figures.append(("fall_time_ms", ".0f"))
        if any("distance_mm" in r for r in rows.values()):
            figures.append(("distance_mm", ".2f"))
        for key, fmt in figures:
            if key == "outcome":
                cells = [("fell" if r["fell"] else "stands") + ("" if r["fell"] == r["ref_fell"] else " (differs)")
                         + ("" if r["model_valid"] else ", invalid") for r in (rows[n] for n in steps)]
            else:
                cells = [cell(rows[n], key, fmt) for n in steps]
            lines.append(f"| {case} | {key} | " + " | ".join(cells) + " |")
    return lines
