"""make fuzz's report: libFuzzer's final statistics (-print_final_stats=1)
as build/fuzz/report.md.

    python -m biped_hil.report.fuzz_report FUZZ_LOG [FUZZ_LOG ...] REPORT_MD
"""
import re
import sys
from pathlib import Path

from ..stamp import stamp


def stats(log_text: str) -> dict:
    out = {k: int(v) for k, v in re.findall(r"^stat::(\w+):\s+(\d+)", log_text, re.M)}
    out["crashed"] = bool(re.search(r"==\d+==ERROR|SUMMARY: (Address|UndefinedBehavior)Sanitizer|deadly signal",
                                    log_text))
    return out


HARNESSES = {"receive": "the node's receive path (`tools/fuzz/fuzz_rx.c`)",
             "parse": "the parsers the scenario and fault files feed (`tools/fuzz/fuzz_parse.c`)"}


def harness_of(log: Path) -> str:
    """fuzz-parse.log is the parsers'; every other log (fuzz.log, a job's
    fuzz-N.log) the receive path's."""
    return "parse" if log.name == "fuzz-parse.log" else "receive"


def main(argv) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    logs, report = [Path(a) for a in argv[:-1]], Path(argv[-1])
    for log in logs:
        if not log.exists():
            print(f"fuzz_report: {log} is missing: run 'make fuzz'", file=sys.stderr)
            return 3
    md = ["# Fuzz report", "", stamp("make fuzz") + " libFuzzer with ASan and UBSan; a harness run in several "
          "processes (make fuzz FUZZ_JOBS=N) is summed over them.", "",
          "| harness | processes | executions | per second | new inputs kept | peak memory | crashes or sanitizer reports |",
          "|---|---|---|---|---|---|---|"]
    crashed = False
    for key, title in HARNESSES.items():
        group = [log for log in logs if harness_of(log) == key]
        if not group:
            continue
        runs = [stats(log.read_text(errors="replace")) for log in group]
        bad = [str(log) for log, s in zip(group, runs) if s["crashed"]]
        crashed |= bool(bad)
        total = lambda k: sum(s.get(k, 0) for s in runs)     # noqa: E731
        md.append(f"| {title} | {len(runs)} | {total('number_of_executed_units'):,} "
                  f"| {total('average_exec_per_sec'):,} | {total('new_units_added'):,} "
                  f"| {max(s.get('peak_rss_mb', 0) for s in runs)} MB "
                  f"| {'YES: see ' + ', '.join(bad) if bad else 'none'} |")
    md.append("")
    report.write_text("\n".join(md))
    print("\n".join(md))
    return 1 if crashed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
