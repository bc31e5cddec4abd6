"""The push-recovery sweep: for push onsets spread over one gait cycle, with
and without compensation, pushes and pulls, the largest force (in 1 N
steps from 1 N up) that the walking robot survives.

Each (onset, mode, direction) is one series run in order, 1 N, 2 N, ...
up to the first fall or the first run that leaves the plant's model
(model_valid false: such a run counts for nothing, so the series stops
there and says so). The onsets are spread over the cores (or a Dask
cluster's workers: executor.py, docs/campaign.md). Every run is an
in-process session (biped-inproc: the controller and the plant in one
process exchanging the same encoded frames as over SocketCAN), ended 0.1 s
after a fall, without truth.csv unless asked (--keep-runs). All runs of
one onset fork from one walk up to the push (biped-inproc --scan), which
gives the plain runs' results to the byte. "Survived" means no fall until
`after_s` after the push has ended, by the plant's fall rule
(docs/plant.md).
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from . import executor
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
    max_survived_n: int       # the largest force survived on a valid run (0: not even 1 N)
    first_fall_n: int | None  # None: no fall before the series stopped (invalid_reasons: the
                              # model gave way on the way down, if it did)
    fall_reason: str | None
    fall_time_s: float | None
    runs: int
    # The series also stops at a run that left the plant's model: that force
    # and those above it are unknown, not survived.
    first_invalid_n: int | None = None
    invalid_reasons: list[str] | None = None
    forked: bool = False      # the runs forked from one prefix (biped-inproc --scan)


def outcome(rep: dict) -> str:
    """A run's plant.json as survived, fell or invalid. A fall is a fall even
    where the model gave way on the way down (a collapsing robot crashes its
    stops; plant.json keeps the flag); a run that stood is only survived if
    it stayed inside the model, and is otherwise invalid: unknown."""
    if rep["fell"]:
        return "fell"
    return "survived" if rep.get("model_valid", True) else "invalid"


def series_result(s: Series, reps: list[dict], max_force_n: int, forked: bool) -> SeriesResult:
    """The series from its runs' plant.json in force order, 1 N first."""
    for f, rep in enumerate(reps, 1):
        o = outcome(rep)
        if o == "invalid":
            return SeriesResult(s.onset_s, s.comp, s.sign, f - 1, None, None, None, f, f,
                                list(rep.get("model_invalid_reasons", [])), forked)
        if o == "fell":
            return SeriesResult(s.onset_s, s.comp, s.sign, f - 1, f, rep.get("fall_reason") or None,
                                rep.get("fall_time_s"), f, forked=forked,
                                invalid_reasons=list(rep.get("model_invalid_reasons", [])) or None)
    return SeriesResult(s.onset_s, s.comp, s.sign, len(reps), None, None, None, len(reps), forked=forked)


def _session_cmd(binary: Path, out: Path, onset_s: float, duration_s: float, push_s: float,
                 truth: bool) -> list[str]:
    return [str(binary), "--out", str(out), "--duration", repr(duration_s), "--push-start", repr(onset_s),
            "--push-duration", repr(push_s), "--mode", "walk", "--quiet", "--end-on-fall",
            *([] if truth else ["--no-truth"])]


def _check(cmd: list[str], r: subprocess.CompletedProcess, ok=(0,)) -> None:
    if r.returncode not in ok:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")


def run_one(force_n: float, onset_s: float, comp: bool, duration_s: float, push_s: float,
            binary: Path = INPROC_BIN, keep: Path | None = None) -> dict:
    """One plain in-process session; its plant.json. No truth.csv unless kept."""
    with tempfile.TemporaryDirectory(prefix="sweep-") as tmp:
        out = keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        cmd = _session_cmd(binary, out, onset_s, duration_s, push_s, keep is not None)
        cmd += ["--push", repr(force_n), "--comp", "on" if comp else "off"]
        r = subprocess.run(cmd, capture_output=True, text=True)
        _check(cmd, r)
        return json.loads((out / "plant.json").read_text())


def run_series(s: Series, max_force_n: int, push_s: float, after_s: float,
               binary: Path = INPROC_BIN, keep: Path | None = None) -> SeriesResult:
    """Plain runs, 1 N up, to the first fall or invalid run."""
    duration = s.onset_s + push_s + after_s
    reps = []
    for f in range(1, max_force_n + 1):
        kept = keep / _scan_name(s) / str(f) if keep else None
        reps.append(run_one(s.sign * f, s.onset_s, s.comp, duration, push_s, binary, kept))
        if outcome(reps[-1]) != "survived":
            break
    return series_result(s, reps, max_force_n, forked=False)


def _scan_name(s: Series) -> str:
    return f"{'on' if s.comp else 'off'}{'+' if s.sign > 0 else '-'}"


def run_onset(onset_s: float, series: list[Series], max_force_n: int, push_s: float, after_s: float,
              binary: Path = INPROC_BIN, keep: Path | None = None) -> list[SeriesResult]:
    """Every series of one onset from one shared prefix: biped-inproc --scan
    runs the walk up to the push once and forks each run from there. If the
    compensator acted before the push (no common prefix), plain runs."""
    duration = onset_s + push_s + after_s
    with tempfile.TemporaryDirectory(prefix="sweep-") as tmp:
        out = keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        cmd = _session_cmd(binary, out, onset_s, duration, push_s, keep is not None)
        cmd += ["--scan", ",".join(_scan_name(s) for s in series), "--scan-max", str(max_force_n)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        _check(cmd, r, ok=(0, NOT_SHAREABLE))
        if r.returncode == NOT_SHAREABLE:
            return [run_series(s, max_force_n, push_s, after_s, binary, keep) for s in series]
        results = []
        for s in series:
            d = out / _scan_name(s)
            reps = [json.loads((d / str(f) / "plant.json").read_text())
                    for f in range(1, max_force_n + 1) if (d / str(f) / "plant.json").exists()]
            results.append(series_result(s, reps, max_force_n, forked=True))
        return results


NOT_SHAREABLE = 5   # biped-inproc --scan: the compensator acted before the push


def onsets(n: int, first_s: float = PAPER_ONSET_S, cycle_s: float = GAIT_CYCLE_S) -> list[float]:
    """n onsets, the paper's first, evenly over one gait cycle."""
    return [round(first_s + k * cycle_s / n, 4) for k in range(n)]


def sweep(onset_list: list[float], max_force_n: int, push_s: float, after_s: float, jobs: int,
          pulls: bool = True, progress=sys.stderr, binary: Path | None = None,
          pool: executor.Pool | None = None, keep: Path | None = None) -> list[SeriesResult]:
    """The series on `pool` (a Dask cluster, say), or on a local pool of
    `jobs`; one task per onset. `keep`: every run's files under it."""
    if pool is None:
        with executor.Pool(jobs) as own:
            return sweep(onset_list, max_force_n, push_s, after_s, jobs, pulls, progress, binary, own, keep)
    by_onset = [[Series(o, c, sg) for c in (False, True) for sg in ((1, -1) if pulls else (1,))]
                for o in onset_list]
    def extra(o):
        # Without an explicit binary each onset finds its own where it runs (a Dask worker's build).
        if binary is None and keep is None:
            return ()
        return (binary or INPROC_BIN, keep / f"onset_{o:.4f}" if keep else None)
    results: list[SeriesResult] = []
    t0 = time.monotonic()
    args = [(o, ser, max_force_n, push_s, after_s, *extra(o)) for o, ser in zip(onset_list, by_onset)]
    for done, (_, rs) in enumerate(pool.run(run_onset, args), 1):
        results.extend(rs)
        if progress is not None:
            for r in rs:
                word = "push" if r.sign > 0 else "pull"
                stop = ("" if r.first_fall_n is None else f", falls at {r.first_fall_n} N ({r.fall_reason})") + \
                       ("" if r.first_invalid_n is None else f", {r.first_invalid_n} N left the model "
                        f"({', '.join(r.invalid_reasons or [])})")
                print(f"sweep [{done}/{len(args)} onsets] onset {r.onset_s:.3f} s, comp "
                      f"{'on ' if r.comp else 'off'}, {word}: survives {r.max_survived_n} N{stop}"
                      f"  [{time.monotonic() - t0:.0f} s]", file=progress, flush=True)
    results.sort(key=lambda r: (r.onset_s, r.sign, r.comp))
    return results


def table(results: list[SeriesResult]) -> list[dict]:
    """One row per onset: the largest push and pull survived with and without compensation."""
    rows = {}
    for r in results:
        row = rows.setdefault(r.onset_s, {"onset_s": r.onset_s})
        key = f"{'push' if r.sign > 0 else 'pull'}_{'on' if r.comp else 'off'}_n"
        row[key] = r.max_survived_n
        if r.first_invalid_n is not None:
            row[key.replace("_n", "_invalid_n")] = r.first_invalid_n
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

    def cell(r, key):
        v = r.get(key)
        if v is None:
            return "—"
        if r.get(key.replace("_n", "_invalid_n")) is not None:
            return f"{v} †"
        return f"≥ {v}" if v == max_force_n else str(v)

    for r in rows:
        line = (f"| {r['onset_s']:.4f} | {cell(r, 'push_off_n')} | {cell(r, 'push_on_n')} | "
                f"{r.get('push_ratio') if r.get('push_ratio') is not None else '—'} |")
        if has_pull:
            line += (f" {cell(r, 'pull_off_n')} | {cell(r, 'pull_on_n')} | "
                     f"{r.get('pull_ratio') if r.get('pull_ratio') is not None else '—'} |")
        lines.append(line)
    if any(k.endswith("_invalid_n") for r in rows for k in r):
        lines += ["", "† the next force's run left the plant's model (model_valid false): the series stopped "
                  "there, so the margin is at least this, not known to be this."]
    else:
        lines += ["", "Every run counted was inside the plant's model (model_valid true)."]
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
        line, = ax.plot(x, [sign * r.get(key, float("nan")) for r in rows], style, label=label)
        # Ringed: the series stopped at a run outside the plant's model (the table's †).
        ringed = [(r["onset_s"], sign * r[key]) for r in rows if r.get(key.replace("_n", "_invalid_n"))]
        if ringed:
            ax.plot(*zip(*ringed), "o", ms=13, mfc="none", color=line.get_color(), lw=0,
                    label=f"{label}: the next force left the plant's model")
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
    scheduler = getattr(args, "scheduler", None)
    # On a cluster the workers' builds count, not this machine's.
    if scheduler is None and not INPROC_BIN.exists():
        print(f"biped-hil: {INPROC_BIN} is missing; run 'make'", file=sys.stderr)
        return 4
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    ol = [float(v) for v in args.onset] if args.onset else onsets(args.onsets)
    n_series = len(ol) * 2 * (1 if args.no_pulls else 2)
    t0 = time.monotonic()
    try:
        with executor.Pool(args.jobs, scheduler) as pool:
            print(f"sweep: {len(ol)} onsets x comp on/off x {'push' if args.no_pulls else 'push/pull'} = "
                  f"{n_series} series, 1..{args.max_force} N, on {pool.describe()}; results in {out}",
                  file=sys.stderr)
            keep = args.keep_runs.resolve() if getattr(args, "keep_runs", None) else None
            results = sweep(ol, args.max_force, args.push_duration, args.after, pool.jobs, not args.no_pulls,
                            pool=pool, keep=keep)
    except executor.SchedulerError as e:
        print(f"biped-hil: {e}", file=sys.stderr)
        return 4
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
