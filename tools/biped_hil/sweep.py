"""The push-recovery sweep: for push onsets spread over one gait cycle, with
and without compensation, pushes and pulls, the largest force (in 1 N
steps from 1 N up) that the walking robot survives.

Each (onset, mode, direction) is one series run in order, 1 N, 2 N, ...
up to the first fall; the series are spread over the cores. Every run is
an in-process session (biped-inproc: the controller and the plant in one
process exchanging the same encoded frames as over SocketCAN), ended
0.1 s after a fall. "Survived" means no fall until `after_s` after the
push has ended, by the plant's fall rule (DESIGN section 8).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path

from .paths import INPROC_BIN

# The gait (docs/firmware.md, "The gait"): single support 0.55 s, double
# support 0.10 s, two steps to a cycle; the paper's onset is mid single support.
GAIT_CYCLE_S = 1.30
PAPER_ONSET_S = 1.8
# Session time of the walk's phases: it starts at 0.3 s, single support k
# (1-based) begins at 1.0 + 0.65 (k - 1) s and lasts 0.55 s.
FIRST_SS_S, STEP_S, SS_S = 1.0, 0.65, 0.55


@dataclass(frozen=True)
class Series:
    onset_s: float
    comp: bool
    sign: int                 # +1 push (+x), -1 pull


@dataclass
class SeriesResult:
    onset_s: float
    comp: bool
    sign: int
    max_survived_n: int       # 0: even 1 N was a fall
    first_fall_n: int | None  # None: max_force_n reached without a fall
    fall_reason: str | None
    fall_time_s: float | None
    runs: int


def run_one(force_n: float, onset_s: float, comp: bool, duration_s: float, push_s: float,
            binary: Path = INPROC_BIN) -> dict:
    """One in-process session; returns plant.json's fall fields."""
    with tempfile.TemporaryDirectory(prefix="sweep-") as tmp:
        cmd = [str(binary), "--out", tmp, "--duration", repr(duration_s), "--push", repr(force_n),
               "--push-start", repr(onset_s), "--push-duration", repr(push_s), "--mode", "walk",
               "--comp", "on" if comp else "off", "--quiet", "--end-on-fall"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")
        rep = json.loads((Path(tmp) / "plant.json").read_text())
    return {"fell": bool(rep["fell"]), "fall_reason": rep.get("fall_reason") or None,
            "fall_time_s": rep.get("fall_time_s") if rep["fell"] else None}


def run_series(s: Series, max_force_n: int, push_s: float, after_s: float,
               binary: Path = INPROC_BIN) -> SeriesResult:
    duration = s.onset_s + push_s + after_s
    for f in range(1, max_force_n + 1):
        r = run_one(s.sign * f, s.onset_s, s.comp, duration, push_s, binary)
        if r["fell"]:
            return SeriesResult(s.onset_s, s.comp, s.sign, f - 1, f, r["fall_reason"], r["fall_time_s"], f)
    return SeriesResult(s.onset_s, s.comp, s.sign, max_force_n, None, None, None, max_force_n)


def onsets(n: int, first_s: float = PAPER_ONSET_S, cycle_s: float = GAIT_CYCLE_S) -> list[float]:
    """n onsets, the paper's first, evenly over one gait cycle."""
    return [round(first_s + k * cycle_s / n, 4) for k in range(n)]


def sweep(onset_list: list[float], max_force_n: int, push_s: float, after_s: float, jobs: int,
          pulls: bool = True, progress=sys.stderr, binary: Path = INPROC_BIN) -> list[SeriesResult]:
    series = [Series(o, c, sg) for o in onset_list for c in (False, True) for sg in ((1, -1) if pulls else (1,))]
    results: list[SeriesResult] = []
    t0 = time.monotonic()
    pool = ProcessPoolExecutor(max_workers=jobs)
    try:
        futs = {pool.submit(run_series, s, max_force_n, push_s, after_s, binary): s for s in series}
        for fut in as_completed(futs):
            r = fut.result()
            results.append(r)
            if progress is not None:
                word = "push" if r.sign > 0 else "pull"
                print(f"sweep [{len(results)}/{len(series)}] onset {r.onset_s:.3f} s, comp "
                      f"{'on ' if r.comp else 'off'}, {word}: survives {r.max_survived_n} N"
                      f"{'' if r.first_fall_n is None else f', falls at {r.first_fall_n} N ({r.fall_reason})'}"
                      f"  [{time.monotonic() - t0:.0f} s]", file=progress, flush=True)
    except BaseException:
        # A failed series or Ctrl-C: drop what is queued instead of running
        # the rest of the grid first (the running sessions end by themselves).
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)
    results.sort(key=lambda r: (r.onset_s, r.sign, r.comp))
    return results


def table(results: list[SeriesResult]) -> list[dict]:
    """One row per onset: the largest push and pull survived with and without compensation."""
    rows = {}
    for r in results:
        row = rows.setdefault(r.onset_s, {"onset_s": r.onset_s})
        key = f"{'push' if r.sign > 0 else 'pull'}_{'on' if r.comp else 'off'}_n"
        row[key] = r.max_survived_n
    out = []
    for o in sorted(rows):
        row = rows[o]
        for word in ("push", "pull"):
            on, off = row.get(f"{word}_on_n"), row.get(f"{word}_off_n")
            if on is not None and off is not None:
                row[f"{word}_ratio"] = round(on / off, 3) if off > 0 else None
        out.append(row)
    return out


def markdown(rows: list[dict], max_force_n: int) -> str:
    has_pull = any("pull_on_n" in r for r in rows)
    head = "| onset (s) | push, comp off (N) | push, comp on (N) | ratio |"
    sep = "|---|---|---|---|"
    if has_pull:
        head += " pull, comp off (N) | pull, comp on (N) | ratio |"
        sep += "---|---|---|"
    lines = [head, sep]

    def cell(v):
        return "—" if v is None else (f"≥ {v}" if v == max_force_n else str(v))

    for r in rows:
        line = (f"| {r['onset_s']:.4f} | {cell(r.get('push_off_n'))} | {cell(r.get('push_on_n'))} | "
                f"{r.get('push_ratio') if r.get('push_ratio') is not None else '—'} |")
        if has_pull:
            line += (f" {cell(r.get('pull_off_n'))} | {cell(r.get('pull_on_n'))} | "
                     f"{r.get('pull_ratio') if r.get('pull_ratio') is not None else '—'} |")
        lines.append(line)
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], path: Path, paper_onset_s: float = PAPER_ONSET_S):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    x = [r["onset_s"] for r in rows]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for key, label, style in (("push_on_n", "push, compensation on", "-o"),
                              ("push_off_n", "push, compensation off", "--o"),
                              ("pull_on_n", "pull, compensation on", "-s"),
                              ("pull_off_n", "pull, compensation off", "--s")):
        if not any(key in r for r in rows):
            continue
        sign = -1 if key.startswith("pull") else 1
        ax.plot(x, [sign * r.get(key, float("nan")) for r in rows], style, label=label)
    lo, hi = min(x), max(x)
    k = 0
    while FIRST_SS_S + k * STEP_S < hi + STEP_S:
        ds0 = FIRST_SS_S + k * STEP_S + SS_S
        if ds0 + STEP_S - SS_S > lo - STEP_S:
            ax.axvspan(ds0, ds0 + STEP_S - SS_S, color="0.9", lw=0)
        k += 1
    ax.set_xlim(lo - 0.05, hi + 0.05)
    ax.axvline(paper_onset_s, color="0.6", lw=0.8)
    ax.text(paper_onset_s, 0.98, " the paper's onset", transform=ax.get_xaxis_transform(), fontsize=7,
            va="top", color="0.4")
    ax.axhline(0, color="0.3", lw=0.6)
    ax.set_xlabel("push onset (s of session time; 0.2 s push; grey: double supports)")
    ax.set_ylabel("largest force survived (N; pulls negative)")
    ax.set_title("Push recovery over one gait cycle")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(args) -> int:
    if not INPROC_BIN.exists():
        print(f"biped-hil: {INPROC_BIN} is missing; run 'make'", file=sys.stderr)
        return 4
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    ol = [float(v) for v in args.onset] if args.onset else onsets(args.onsets)
    jobs = args.jobs or os.cpu_count() or 1
    n_series = len(ol) * 2 * (1 if args.no_pulls else 2)
    print(f"sweep: {len(ol)} onsets x comp on/off x {'push' if args.no_pulls else 'push/pull'} = "
          f"{n_series} series, 1..{args.max_force} N, {jobs} jobs; results in {out}", file=sys.stderr)
    t0 = time.monotonic()
    try:
        results = sweep(ol, args.max_force, args.push_duration, args.after, jobs, not args.no_pulls)
    except RuntimeError as e:
        print(f"biped-hil: sweep failed: {e}", file=sys.stderr)
        return 4
    except KeyboardInterrupt:
        print("biped-hil: sweep interrupted; nothing written", file=sys.stderr)
        return 130
    rows = table(results)
    doc = {"max_force_n": args.max_force, "push_duration_s": args.push_duration, "after_s": args.after,
           "wall_s": round(time.monotonic() - t0, 1), "series": [asdict(r) for r in results], "table": rows}
    (out / "sweep.json").write_text(json.dumps(doc, indent=1) + "\n")
    md = markdown(rows, args.max_force)
    (out / "sweep.md").write_text(md)
    plot(rows, out / "sweep.png")
    print(md, end="")
    print(f"files: {out / 'sweep.json'}, sweep.md, sweep.png")
    return 0
