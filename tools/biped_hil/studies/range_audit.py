"""make audit: the range audit of the core's state and outputs
(docs/fixed_point.md). The in-process runner records each quantity's
minimum, maximum and mean magnitude over the walking cycles
(biped-inproc --range-audit) for the paper's five cases and one onset of
the push sweep in two modes; the audit merges them and says, per
quantity, the Q format that would hold it and where Q16.16 would not.

    biped-hil audit [--out out/audit] [--binary build/q16/biped-inproc]
"""
from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

from .. import paths
from ..stamp import stamp

DURATION_S = 6.0
# The paper's five cases on the centred foot, then the sweep's onset 2.125 s
# (mid second single support) in the paper's mode and with every option;
# PAPER_FOOT_RUNS adds make paper's pushes on the paper's foot (the planned lift).
RUNS = (
    ("walk", ["--mode", "walk"]),
    ("push15_on", ["--mode", "walk", "--push", "15"]),
    ("push15_off", ["--mode", "walk", "--push", "15", "--comp", "off"]),
    ("push20_on", ["--mode", "walk", "--push", "20"]),
    ("push20_off", ["--mode", "walk", "--push", "20", "--comp", "off"]),
    ("sweep_paper_push", ["--mode", "walk", "--push", "20", "--push-start", "2.125"]),
    ("sweep_paper_pull", ["--mode", "walk", "--push", "-20", "--push-start", "2.125"]),
    ("sweep_dcm_step_push", ["--mode", "walk", "--push", "40", "--push-start", "2.125", "--balance", "dcm",
                             "--stepping", "on"]),
    ("sweep_dcm_step_pull", ["--mode", "walk", "--push", "-40", "--push-start", "2.125", "--balance", "dcm",
                             "--stepping", "on"]),
)
PAPER_FOOT_RUNS = (("paper_push15", ["--push", "15"]), ("paper_push20", ["--push", "20"]))
Q16_FRAC = 16
# Q16.16 is too coarse where the typical magnitude is under this many of
# its LSBs: 0.1 % resolution.
RESOLUTION_LSB = 1000


def record(binary: Path, out: Path, name: str, args: list[str]) -> Path:
    d = out / name
    d.mkdir(parents=True, exist_ok=True)
    csv_path = d / "ranges.csv"
    r = subprocess.run([str(binary), "--out", str(d), "--quiet", "--no-truth", "--duration", str(DURATION_S),
                        "--range-audit", str(csv_path), *args], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{binary.name} {' '.join(args)} exited {r.returncode}: {r.stderr.strip()}")
    return csv_path


def merge(csv_paths) -> dict:
    """quantity -> {unit, min, max, mean_abs, bound_lo, bound_hi} over the runs."""
    merged: dict[str, dict] = {}
    for p in csv_paths:
        for row in csv.DictReader(open(p)):
            n = int(row["cycles"])
            q = merged.setdefault(row["quantity"], {
                "unit": row["unit"], "min": math.inf, "max": -math.inf, "sum_abs": 0.0, "cycles": 0,
                "bound_lo": float(row["bound_lo"]), "bound_hi": float(row["bound_hi"])})
            if n:
                q["min"] = min(q["min"], float(row["min"]))
                q["max"] = max(q["max"], float(row["max"]))
                q["sum_abs"] += float(row["mean_abs"]) * n
                q["cycles"] += n
    for q in merged.values():
        q["mean_abs"] = q["sum_abs"] / q["cycles"] if q["cycles"] else 0.0
    return merged


def q_format(q: dict) -> tuple[int, int]:
    """(integer bits with the sign, fraction bits) of the int32 Q format
    that holds the documented bound, or twice the range seen where none is
    documented."""
    lo, hi = q["bound_lo"], q["bound_hi"]
    if math.isnan(lo) or math.isnan(hi):
        lo, hi = 2 * q["min"], 2 * q["max"]
    mag = max(abs(lo), abs(hi), 1e-12)
    # n integer bits with the sign hold [-2^(n-1), 2^(n-1)): +2^k needs k + 2.
    ibits = math.floor(math.log2(mag)) + 2 if mag >= 1 else 1
    return ibits, 32 - ibits


def q16_verdict(q: dict) -> str:
    lo, hi = q["bound_lo"], q["bound_hi"]
    bound = max(abs(lo), abs(hi)) if not (math.isnan(lo) or math.isnan(hi)) else 2 * max(abs(q["min"]), abs(q["max"]))
    if bound >= 2 ** 15:
        return "no: range"
    if q["mean_abs"] and q["mean_abs"] < RESOLUTION_LSB * 2.0 ** -Q16_FRAC:
        return f"coarse: {q['mean_abs'] / 2.0 ** -Q16_FRAC:.0f} LSB"
    if q["cycles"] == 0 or q["max"] == q["min"] == 0:
        return "not exercised"
    return "yes"


def within_bound(q: dict) -> bool | None:
    """None where no bound is documented."""
    if math.isnan(q["bound_lo"]) or math.isnan(q["bound_hi"]):
        return None
    return q["bound_lo"] <= q["min"] and q["max"] <= q["bound_hi"]


def _fmt(x: float) -> str:
    return "—" if math.isnan(x) else f"{x:.4g}"


def table(merged: dict) -> list[str]:
    md = ["| quantity | unit | range seen | mean magnitude | documented bound | Q format | Q16.16 |",
          "|---|---|---|---|---|---|---|"]
    mark = {None: "", True: "", False: " (**passed**)"}
    for name, q in merged.items():
        ib, fb = q_format(q)
        bound = "—" if math.isnan(q["bound_lo"]) else f"{_fmt(q['bound_lo'])} .. {_fmt(q['bound_hi'])}"
        md.append(f"| `{name}` | {q['unit']} | {_fmt(q['min'])} .. {_fmt(q['max'])} | {_fmt(q['mean_abs'])} | "
                  f"{bound}{mark[within_bound(q)]} | Q{ib - 1}.{fb} | {q16_verdict(q)} |")
    return md


def all_runs() -> list[tuple[str, list[str]]]:
    """RUNS, and the paper's foot's pushes with scenarios/paper.toml's options."""
    from ..config import scenario
    sc = scenario.load("paper")
    return [*RUNS, *((name, [*sc.plant_args(), *sc.controller_args(), *a]) for name, a in PAPER_FOOT_RUNS)]


def main(args) -> int:
    out: Path = args.out.resolve()
    binary = Path(args.binary) if args.binary else paths.INPROC_BIN
    if not binary.exists():
        print(f"biped-hil audit: {binary} is missing: run 'make'", file=sys.stderr)
        return 3
    csvs = []
    runs = all_runs()
    for i, (name, a) in enumerate(runs, 1):
        if not args.quiet:
            print(f"[{i}/{len(runs)}] {name}", file=sys.stderr, flush=True)
        try:
            csvs.append(record(binary, out, name, a))
        except RuntimeError as e:
            print(f"biped-hil audit: {e}", file=sys.stderr)
            return 4
    merged = merge(csvs)
    md = ["# Range audit", "", stamp("make range-audit"), "",
          f"`{binary}`, {len(runs)} in-process runs of {DURATION_S:g} s (the paper's five cases on the centred "
          "foot, the sweep's onset 2.125 s and make paper's pushes on the paper's foot), walking cycles inside the plant's model only (up to a fall). Q format: int32 holding the documented bound, else twice the "
          f"range seen. Q16.16: 'no: range' at 2^15, 'coarse' where the mean magnitude is under "
          f"{RESOLUTION_LSB} of its LSBs (worse than 0.1 %).", ""] + table(merged) + [""]
    (out / "range_audit.md").write_text("\n".join(md))
    with open(out / "range_audit.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["quantity", "unit", "min", "max", "mean_abs", "bound_lo", "bound_hi", "within_bound",
                    "q_format", "q16"])
        for name, q in merged.items():
            ib, fb = q_format(q)
            w.writerow([name, q["unit"], q["min"], q["max"], q["mean_abs"], q["bound_lo"], q["bound_hi"],
                        within_bound(q), f"Q{ib - 1}.{fb}", q16_verdict(q)])
    print("\n".join(md))
    print(f"report: {out / 'range_audit.md'}")
    return 0
