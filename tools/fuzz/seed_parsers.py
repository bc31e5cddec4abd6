"""The parser fuzzer's seed corpus (tools/fuzz/fuzz_parse.c): the fault
rules of every fault file under scenarios/, and the controller options of
every scenario, in the harness's input format.

    python tools/fuzz/seed_parsers.py OUT_DIR
"""
import sys
from pathlib import Path

from biped_hil.config import faults, scenario
from biped_hil.paths import SCENARIOS


def main(argv) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(argv[0])
    out.mkdir(parents=True, exist_ok=True)
    n = 0
    for path in sorted(SCENARIOS.rglob("*.toml")):
        try:
            plan = faults.load(path)
        except faults.FaultError:
            plan = None
        if plan is not None:
            (out / f"rules-{n:03d}").write_bytes(b"\0" + "\0".join(plan.rules).encode())
            n += 1
        try:
            sc = scenario.load(str(path))
        except scenario.ScenarioError:
            continue
        (out / f"options-{n:03d}").write_bytes(b"\1" + "\0".join(sc.controller_args()).encode())
        n += 1
    print(f"seed_parsers: {n} seeds in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
