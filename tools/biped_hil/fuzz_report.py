"""make fuzz's report: libFuzzer's final statistics (-print_final_stats=1)
as build/fuzz/report.md.

    python -m biped_hil.fuzz_report FUZZ_LOG [FUZZ_LOG ...] REPORT_MD
"""
import re
import subprocess
import sys
from pathlib import Path


def stats(log_text: str) -> dict:
    out = {k: int(v) for k, v in re.findall(r"^stat::(\w+):\s+(\d+)", log_text, re.M)}
    out["crashed"] = bool(re.search(r"==\d+==ERROR|SUMMARY: (Address|UndefinedBehavior)Sanitizer|deadly signal",
                                    log_text))
    return out


HARNESSES = {"fuzz.log": "the node's receive path (`tools/fuzz/fuzz_rx.c`)",
             "fuzz-parse.log": "the parsers the scenario and fault files feed (`tools/fuzz/fuzz_parse.c`)"}


def main(argv) -> int:
    if len(argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    logs, report = [Path(a) for a in argv[:-1]], Path(argv[-1])
    for log in logs:
        if not log.exists():
            print(f"fuzz_report: {log} is missing: run 'make fuzz'", file=sys.stderr)
            return 3
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    md = ["# Fuzz report", "", f"libFuzzer with ASan and UBSan, commit `{commit}`.", "",
          "| harness | executions | per second | new inputs kept | peak memory | crashes or sanitizer reports |",
          "|---|---|---|---|---|---|"]
    crashed = False
    for log in logs:
        s = stats(log.read_text(errors="replace"))
        crashed |= s["crashed"]
        md.append(f"| {HARNESSES.get(log.name, log.name)} | {s.get('number_of_executed_units', 0):,} "
                  f"| {s.get('average_exec_per_sec', 0):,} | {s.get('new_units_added', 0):,} "
                  f"| {s.get('peak_rss_mb', 0)} MB | {'YES: see ' + str(log) if s['crashed'] else 'none'} |")
    md.append("")
    report.write_text("\n".join(md))
    print("\n".join(md))
    return 1 if crashed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
