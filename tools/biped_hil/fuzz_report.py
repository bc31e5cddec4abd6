"""make fuzz's report: libFuzzer's final statistics (-print_final_stats=1)
as build/fuzz/report.md.

    python -m biped_hil.fuzz_report FUZZ_LOG REPORT_MD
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


def main(argv) -> int:
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    log = Path(argv[0])
    if not log.exists():
        print(f"fuzz_report: {log} is missing: run 'make fuzz'", file=sys.stderr)
        return 3
    s = stats(log.read_text(errors="replace"))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    md = ["# Fuzz report", "",
          f"The node's receive path (`tools/fuzz/fuzz_rx.c`, libFuzzer, ASan + UBSan), commit `{commit}`.", "",
          "| figure | value |", "|---|---|",
          f"| executions | {s.get('number_of_executed_units', 0):,} |",
          f"| executions per second | {s.get('average_exec_per_sec', 0):,} |",
          f"| new inputs kept | {s.get('new_units_added', 0):,} |",
          f"| peak memory | {s.get('peak_rss_mb', 0)} MB |",
          f"| crashes or sanitizer reports | {'YES: see ' + str(log) if s['crashed'] else 'none'} |", ""]
    Path(argv[1]).write_text("\n".join(md))
    print("\n".join(md))
    return 1 if s["crashed"] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
