"""`biped-hil soak` (make soak N=200): many in-process sessions, each with
its own random faults (docs/faults.md), seed, controller mode and push,
and every session's files checked for being complete and consistent:
the summary against the truth, the record against the cycle counters, the
node's counters against the faults the layer made. A fall is an outcome,
not a failure; a session that fails to run or leaves files that disagree
is. Writes build/soak/report.md and soak.json; exit 1 on any failure."""
import json
import random
import sys
from pathlib import Path

from ..progress import Progress
from ..bus import busload
from ..run import executor, session
from ..judge import gait_metrics
from ..config import scenario
from ..config.faults import FaultPlan, rule_ids
from .loss import feedback_ids
from ..stamp import stamp

DURATION_S = 3.0
FILES = ("summary.json", "plant.json", "fw.json", "truth.csv", "bus.log", "faults.json")
COUNTER_MAX = 65535          # the node's counters saturate here


def draw(soak_seed: int, i: int) -> dict:
    """Session i's random setup: the same for the same soak seed."""
    rng = random.Random(f"{soak_seed}:{i}")
    mode = "walk" if rng.random() < 0.8 else "stand"
    balance = rng.choice(["paper", "dcm"]) if mode == "walk" else "paper"
    stepping = balance == "dcm" and rng.random() < 0.5
    push = 0.0 if rng.random() < 0.2 else round(rng.uniform(-40.0, 40.0), 1)
    rules = [f"{feedback_ids()}:drop={rng.uniform(0, 0.05):.4f},dup={rng.uniform(0, 0.05):.4f},"
             f"flip={rng.uniform(0, 0.02):.4f},delay={rng.uniform(0, 0.02):.4f},"
             f"delay_cycles={rng.randint(1, 3)},reorder={rng.uniform(0, 0.1):.4f}"]
    if rng.random() < 0.5:
        rules.append(f"{rule_ids(['commands'])}:drop={rng.uniform(0, 0.03):.4f}")
    if rng.random() < 0.3:
        rules.append(f"flood:n={rng.randint(1, 5)},kind=replay,id={rule_ids(['IMU_DATA'])}")
        rules.append(f"flood:n={rng.randint(1, 5)},kind=junk,id=0x000")
    return {"index": i, "mode": mode, "balance": balance, "stepping": stepping, "push_n": push,
            "push_start_s": round(rng.uniform(1.0, 2.5), 3), "comp": rng.random() < 0.7,
            "fault_seed": rng.randrange(1 << 31), "rules": rules}


def _check_truth(out: Path, summary: dict, plant: dict) -> list[str]:
    problems = []
    text = (out / "truth.csv").read_text()
    if not text.endswith("\n"):
        problems.append("truth.csv ends inside a line")
    header, *rows = text.splitlines()
    if len(rows) != plant["cycles"]:
        problems.append(f"truth.csv has {len(rows)} rows for {plant['cycles']} cycles")
    if any(r.count(",") != header.count(",") for r in rows):
        problems.append("truth.csv has a row of the wrong width")
    try:
        truth = gait_metrics.load_truth(out / "truth.csv")
    except ValueError as e:
        return problems + [f"truth.csv does not parse: {' '.join(str(e).split())}"]
    if abs(float(truth["t"][-1]) - summary["duration_s"]) > 1e-6:
        problems.append(f"truth.csv ends at {truth['t'][-1]} s, the summary says {summary['duration_s']} s")
    fall_t = plant["fall_time_s"] if plant["fell"] else None
    steps, _ = gait_metrics.steps_from_truth(truth, fall_t)
    if steps != summary["steps"] or plant["fell"] != summary["fell"]:
        problems.append("the summary's steps or fall disagree with truth.csv and plant.json")
    return problems


def _check_record(out: Path, summary: dict, plant: dict, faults: dict) -> list[str]:
    problems = []
    record = busload.check_record(out / "bus.log")
    if record.bad_lines:
        problems.append(f"bus.log has {record.bad_lines} unreadable lines")
    if record.cycles != plant["cycles"]:
        problems.append(f"bus.log spans {record.cycles} cycles, the plant ran {plant['cycles']}")
    if record.missing != summary["bus_frames_missing"] or record.missing > faults["to_plant_faulted"]:
        problems.append(f"bus.log lacks {record.missing} frames; the layer faulted "
                        f"{faults['to_plant_faulted']} towards the plant")
    return problems


def _check_counters(summary: dict, faults: dict) -> list[str]:
    """The node counted what the layer did to its feedback."""
    fw, rules = summary["controller"], faults["rules"]
    fb = rules[0]
    junk = sum(r["injected"] for r, spec in zip(rules, summary["fault_rules"]) if "kind=junk" in spec)
    problems = []
    # A flipped frame that was also duplicated arrives twice with its bad
    # CRC; one still held when the session ended never arrives.
    if not min(COUNTER_MAX, fb["flipped"]) - faults["held_at_end"] <= fw["rx_bad_crc"] <= \
            fb["flipped"] + fb["duplicated"]:
        problems.append(f"node rx_bad_crc {fw['rx_bad_crc']} for {fb['flipped']} flipped frames "
                        f"({fb['duplicated']} duplicated)")
    if fw["fb_missed"] < min(COUNTER_MAX, fb["dropped"] + fb["flipped"]):
        problems.append(f"node fb_missed {fw['fb_missed']} below the {fb['dropped'] + fb['flipped']} frames lost")
    if fw["rx_unknown"] != min(COUNTER_MAX, junk):
        problems.append(f"node rx_unknown {fw['rx_unknown']} for {junk} junk frames")
    return problems


def run_one(setup: dict, out_dir: str) -> dict:
    """One session and its checks (runs in a worker)."""
    out = Path(out_dir)
    sc = scenario.load("walk")
    sc.override_controller(mode=setup["mode"], balance=setup["balance"], stepping=setup["stepping"])
    req = session.Request(scenario=sc, out=out, transport="inprocess", duration_s=DURATION_S,
                          push_n=setup["push_n"], push_start_s=setup["push_start_s"], comp=setup["comp"],
                          quiet=True, faults=FaultPlan(setup["fault_seed"], setup["rules"]))
    result = {**setup, "fell": None, "model_valid": None, "problems": []}
    try:
        summary = session.run(req)
    except session.SessionError as e:
        result["problems"].append(f"session failed: {e}")
        return result
    missing = [f for f in FILES if not (out / f).exists()]
    if missing:
        result["problems"].append(f"missing {', '.join(missing)}")
        return result
    plant = json.loads((out / "plant.json").read_text())
    summary["fault_rules"] = setup["rules"]
    result.update(fell=summary["fell"], model_valid=summary["model_valid"], node_state=summary["controller"]["state"],
                  faulted=sum(r["dropped"] + r["flipped"] + r["duplicated"] + r["delayed"] + r["reordered"]
                              + r["injected"] for r in summary["faults"]["rules"]))
    result["problems"] += (_check_truth(out, summary, plant) + _check_record(out, summary, plant, summary["faults"])
                           + _check_counters(summary, summary["faults"]))
    return result


def _run_kept(setup: dict, base: str) -> dict:
    """run_one in a directory of its own, removed when the session was sound."""
    import shutil
    out = Path(base) / f"{setup['index']:05d}"
    try:
        result = run_one(setup, str(out))
    except Exception as e:     # a file the checks cannot even read is an inconsistent session, not the soak's end
        result = {**setup, "fell": None, "model_valid": None,
                  "problems": [f"{type(e).__name__}: {' '.join(str(e).split())}"]}
    if not result["problems"]:
        shutil.rmtree(out, ignore_errors=True)
    return result


def report(results: list[dict], n: int, seed: int) -> list[str]:
    bad = [r for r in results if r["problems"]]
    ran = [r for r in results if r["fell"] is not None]
    md = ["# Soak", "", stamp("make soak"), "",
          f"{n} in-process sessions of {DURATION_S:g} s (soak seed {seed}), each with random feedback loss, "
          "duplicates, bit flips, delays and reordering, command loss in half of them and a rogue flood in about "
          "a third, a random controller mode and push. Each session's files are checked: truth.csv whole and "
          "one row per cycle, the summary's duration, steps and fall against truth.csv and plant.json, bus.log "
          "readable and lacking no frame the fault layer did not take, the node's CRC, loss and unknown-ID "
          "counters against the faults made.", "",
          f"**{len(results) - len(bad)}/{len(results)} sessions complete and consistent**; "
          f"{sum(bool(r['fell']) for r in ran)} fell, {sum(r['model_valid'] is False for r in ran)} left the "
          f"plant's model, {sum(r.get('node_state') == 2 for r in ran)} ended in SAFE; "
          f"{sum(r.get('faulted', 0) for r in ran)} frames faulted in all.", "",
          "| mode | sessions | fell | left the model | SAFE | inconsistent |", "|---|---|---|---|---|---|"]
    for key in sorted({(r["mode"], r["balance"], r["stepping"]) for r in results}):
        rs = [r for r in results if (r["mode"], r["balance"], r["stepping"]) == key]
        name = key[0] if key[0] == "stand" else f"walk, {key[1]}" + (" + stepping" if key[2] else "")
        md.append(f"| {name} | {len(rs)} | {sum(bool(r['fell']) for r in rs)} "
                  f"| {sum(r['model_valid'] is False for r in rs)} | {sum(r.get('node_state') == 2 for r in rs)} "
                  f"| {sum(bool(r['problems']) for r in rs)} |")
    if bad:
        md += ["", "## Inconsistent sessions (their files are kept beside this report)", ""]
        md += [f"- session {r['index']}: {'; '.join(r['problems'])}" for r in bad]
    return md + [""]


def main(args) -> int:
    if not 1 <= args.sessions <= 100000:
        print("biped-hil soak: -n needs 1..100000 sessions", file=sys.stderr)
        return 2
    out: Path = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    runs = out / "sessions"
    runs.mkdir(exist_ok=True)
    calls = [(draw(args.seed, i), str(runs)) for i in range(args.sessions)]
    try:
        return _run_all(args, calls, out)
    except executor.TaskError as e:
        print(f"\nbiped-hil soak: a run failed: {e}", file=sys.stderr)
        return 4


def _run_all(args, calls, out: Path) -> int:
    results = []
    with executor.Pool(args.jobs) as pool, Progress(len(calls), "biped-hil soak", " sessions", args.quiet) as bar:
        for _, r in pool.run(_run_kept, calls):
            results.append(r)
            bar.advance(1, f"{sum(bool(x['problems']) for x in results)} inconsistent")
    results.sort(key=lambda r: r["index"])
    (out / "soak.json").write_text(json.dumps(results, indent=1) + "\n")
    (out / "report.md").write_text("\n".join(report(results, args.sessions, args.seed)))
    bad = sum(bool(r["problems"]) for r in results)
    print(f"soak: {len(results) - bad}/{len(results)} sessions complete and consistent; {out / 'report.md'}")
    return 1 if bad else 0

