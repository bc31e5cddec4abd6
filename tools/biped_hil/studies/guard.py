"""The refactoring guard: a change that means to keep behaviour keeps
truth.csv and bus.log byte for byte.

`biped-hil guard --ref REV` builds REV's in-process runner in a git
worktree (build/guard/ref/), runs every scenario in scenarios/ and the
paper's cases with it and with this tree's build, and compares the two
files of each session byte for byte. It does the same for the Q16.16
build with --q16. Exit 0: every session identical; 1: a file differs (the
first differing line is printed); 2: bad arguments or a build that failed.

Over one machine and one compiler only: the guard is for a refactor, not
for a port (the m4 node against the host is tests/hil/test_hil_m4.py).
"""
from __future__ import annotations

import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from ..config import faults, scenario
from ..run import session
from ..paths import ROOT

GUARD_DIR = ROOT / "build" / "guard"
COMPARED = ("truth.csv", "bus.log")


@dataclass(frozen=True)
class Case:
    key: str
    args: tuple[str, ...]     # biped-inproc's options but --out and --bus-log


def _scenario_case(name: str, comp: bool | None = None, plan: str | None = None) -> Case:
    sc = scenario.load(name)
    args = session.inproc_args(session.Request(scenario=sc, out=Path("OUT"), comp=comp))
    if not sc.autostart:
        args.append("--no-autostart")
    key = name + ("" if comp is None else ("_on" if comp else "_off"))
    if plan:
        args += faults.load(ROOT / "scenarios" / "faults" / f"{plan}.toml").args()
        key += f"+{plan}"
    return Case(key, tuple(args))


def cases() -> list[Case]:
    """Every scenario as written, the paper's pushes with the compensator
    both ways, and one walk through a fault plan (the fault layer's draws)."""
    out = [_scenario_case(p.stem) for p in sorted((ROOT / "scenarios").glob("*.toml"))]
    out += [_scenario_case(n, comp) for n in ("push15", "push20") for comp in (True, False)]
    out.append(_scenario_case("walk", plan="mixed"))
    return out


def _make(src: Path, targets: list[str], q16: bool) -> None:
    cmd = ["make", "-C", str(src), "--no-print-directory", f"VENV={ROOT / '.venv'}", "-j2", *targets]
    if q16:
        cmd.append("REAL=q16")
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.stderr.write(r.stdout[-2000:] + r.stderr[-2000:])
        raise SystemExit(f"biped-hil guard: 'make {' '.join(targets)}' failed in {src}")


def _worktree(rev: str) -> Path:
    """REV checked out at build/guard/ref (moved there if it exists)."""
    wt = GUARD_DIR / "ref"
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--verify", f"{rev}^{{commit}}"],
                         capture_output=True, text=True)
    if sha.returncode != 0:
        raise SystemExit(f"biped-hil guard: '{rev}' is not a commit here (try HEAD or a hash from git log)")
    if (wt / ".git").exists():
        subprocess.run(["git", "-C", str(wt), "checkout", "-q", "--detach", sha.stdout.strip()], check=True)
    else:
        GUARD_DIR.mkdir(parents=True, exist_ok=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], check=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(wt), sha.stdout.strip()],
                       check=True)
    return wt


def _first_difference(a: Path, b: Path) -> str:
    with a.open("rb") as fa, b.open("rb") as fb:
        for n, (la, lb) in enumerate(zip(fa, fb), 1):
            if la != lb:
                return f"line {n}: {la[:120]!r} vs {lb[:120]!r}"
    return "one file is a prefix of the other"


def _run(binary: Path, case: Case, out: Path, ref: bool = False) -> bool:
    """The case's session; False where the reference refused its options
    (exit 2: a setting newer than the reference)."""
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    r = subprocess.run([str(binary), "--out", str(out), "--quiet", "--bus-log", str(out / "bus.log"), *case.args],
                       capture_output=True, text=True)
    if ref and r.returncode == 2 and not (out / "truth.csv").exists():
        return False
    # A fall or the plant's model left ends a session with its own code; the files are what counts.
    if not (out / "truth.csv").exists():
        raise SystemExit(f"biped-hil guard: {binary} wrote no truth.csv for {case.key} (exit {r.returncode}): "
                         f"{r.stderr.strip()[-300:]}")
    return True


def compare(ref_bin: Path, new_bin: Path, label: str) -> tuple[list[str], int]:
    """The cases' files under both binaries: a line per difference, and how
    many sessions were compared."""
    diffs, compared = [], 0
    all_cases = cases()
    for i, case in enumerate(all_cases, 1):
        print(f"[{label} {i}/{len(all_cases)}] {case.key}", file=sys.stderr, flush=True)
        ref_out, new_out = GUARD_DIR / label / "ref" / case.key, GUARD_DIR / label / "new" / case.key
        if not _run(ref_bin, case, ref_out, ref=True):
            print(f"guard: {label} {case.key}: the reference does not take its options (newer); not compared",
                  file=sys.stderr)
            continue
        _run(new_bin, case, new_out)
        compared += 1
        for name in COMPARED:
            a, b = ref_out / name, new_out / name
            if a.read_bytes() != b.read_bytes():
                diffs.append(f"{label} {case.key}: {name} differs, {_first_difference(a, b)}")
    return diffs, compared


def main(args) -> int:
    wt = _worktree(args.ref)
    builds = [("float", "build/biped-inproc", False)] + ([("q16", "build/q16/biped-inproc", True)] if args.q16 else [])
    diffs, n = [], 0
    for label, target, q16 in builds:
        _make(wt, [target], q16)
        _make(ROOT, [target], q16)
        d, compared = compare(wt / target, ROOT / target, label)
        diffs, n = diffs + d, n + compared
    if diffs:
        print("\n".join(diffs))
        print(f"guard: {len(diffs)} file(s) differ from {args.ref} over {n} sessions")
        return 1
    print(f"guard: truth.csv and bus.log identical to {args.ref} over {n} sessions "
          f"({', '.join(b[0] for b in builds)})")
    return 0
