"""`biped-hil loss` (make loss): how much random feedback loss the 10 s walk
survives. In-process runs through the fault layer (docs/faults.md), a grid
of loss rates on every feedback frame, several seeds each, judged on the
plant's truth: a run survives if it did not fall and stayed inside the
plant's model. Writes out/loss/report.md and loss.json."""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from ..progress import Progress
from ..run import executor
from .. import paths
from ..config.faults import rule_ids
from ..stamp import stamp

DEFAULT_RATES = (0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5)
DURATION_S = 10.0


def feedback_ids() -> str:
    """The five device frames as a rule's ID list."""
    return rule_ids(["feedback"])


def run_one(rate: float, seed: int, ids: str, binary: Path | None = None) -> dict:
    """One walk under `rate` loss: the plant's verdict and the node's counts."""
    binary = binary or paths.INPROC_BIN
    with tempfile.TemporaryDirectory(prefix="biped-loss-") as tmp:
        r = subprocess.run([str(binary), "--out", tmp, "--quiet", "--no-truth", "--end-on-fall", "--mode", "walk",
                            "--duration", repr(DURATION_S), "--fault", f"{ids}:drop={rate!r}",
                            "--fault-seed", str(seed)], capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"biped-inproc exited with {r.returncode}: {r.stderr.strip()}")
        plant = json.loads((Path(tmp) / "plant.json").read_text())
        fw = json.loads((Path(tmp) / "fw.json").read_text())
        faults = json.loads((Path(tmp) / "faults.json").read_text())
    return {"rate": rate, "seed": seed, "fell": plant["fell"], "model_valid": plant["model_valid"],
            "survived": not plant["fell"] and plant["model_valid"], "node_state": fw["state"],
            "dropped": faults["rules"][0]["dropped"], "fb_missed": fw["fb_missed"]}


def largest_survived(rows: list[dict]) -> float | None:
    """The largest rate up to which every seed of every rate survived."""
    best = None
    for rate in sorted({r["rate"] for r in rows}):
        if not all(r["survived"] for r in rows if r["rate"] == rate):
            break
        best = rate
    return best


def report(rows: list[dict], seeds: int) -> list[str]:
    best = largest_survived(rows)
    md = ["# Feedback loss survived by the walk", "", stamp("make loss"), "",
          f"The {DURATION_S:g} s walk (paper mode, compensator on), in-process through the fault layer, every "
          f"feedback frame (LEG_FB_L/R, FOOT_FT_L/R, IMU_DATA) dropped at random at each rate, {seeds} seeds "
          "per rate. Survived: no fall, inside the plant's model (the plant's truth).", "",
          f"**Largest rate every seed survived, and every lower one: {best * 100:g} %**" if best is not None
          else "**No rate of the grid was survived by every seed.**", "",
          "| loss rate | survived | fell | left the model | SAFE latched | frames dropped (mean) |",
          "|---|---|---|---|---|---|"]
    for rate in sorted({r["rate"] for r in rows}):
        rs = [r for r in rows if r["rate"] == rate]
        md.append(f"| {rate * 100:g} % | {sum(r['survived'] for r in rs)}/{len(rs)} | {sum(r['fell'] for r in rs)} "
                  f"| {sum(not r['model_valid'] for r in rs)} | {sum(r['node_state'] == 2 for r in rs)} "
                  f"| {sum(r['dropped'] for r in rs) / len(rs):.0f} |")
    return md + [""]


def main(args) -> int:
    if not paths.INPROC_BIN.exists():
        print(f"biped-hil loss: {paths.INPROC_BIN} is missing: run 'make'", file=sys.stderr)
        return 3
    try:
        rates = [float(x) for x in args.rates.split(",")] if args.rates else list(DEFAULT_RATES)
    except ValueError:
        print(f"biped-hil loss: --rates needs comma-separated numbers 0..1, got {args.rates!r}", file=sys.stderr)
        return 2
    if not rates or not all(0.0 <= r <= 1.0 for r in rates) or not 1 <= args.seeds <= 100:
        print("biped-hil loss: --rates needs numbers 0..1 and --seeds 1..100", file=sys.stderr)
        return 2
    out: Path = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    ids = feedback_ids()
    calls = [(r, s, ids) for r in rates for s in range(1, args.seeds + 1)]
    try:
        return _run_all(args, calls, out)
    except executor.TaskError as e:
        print(f"\nbiped-hil loss: a run failed: {e}", file=sys.stderr)
        return 4


def _run_all(args, calls, out: Path) -> int:
    rows = []
    with executor.Pool(args.jobs) as pool, Progress(len(calls), "biped-hil loss", " runs", args.quiet) as bar:
        for _, row in pool.run(run_one, calls):
            rows.append(row)
            bar.advance()
    rows.sort(key=lambda r: (r["rate"], r["seed"]))
    (out / "loss.json").write_text(json.dumps({"largest_survived": largest_survived(rows), "runs": rows}, indent=1)
                                   + "\n")
    (out / "report.md").write_text("\n".join(report(rows, args.seeds)))
    best = largest_survived(rows)
    print(f"largest feedback loss every seed survived: {'none' if best is None else f'{best * 100:g} %'}; "
          f"{out / 'report.md'}")
    return 0
