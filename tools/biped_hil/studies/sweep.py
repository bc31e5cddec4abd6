"""The push-recovery sweep: for push onsets spread over one gait cycle, per
controller mode, pushes and pulls, the largest force (in 1 N steps from
1 N up) that the walking robot survives.

A mode is a balance (paper: the paper's base impedance; dcm: the capture
point's CoP law), optionally capture-point stepping, optionally the ZMP
compensator: BALANCE[+stepping][+comp]. The default, paper and paper+comp,
is the paper's controller without and with compensation, and keeps the
table that compares the two.

Each (onset, mode, direction) is one series run in order, 1 N, 2 N, ...
up to the first fall or the first run that leaves the plant's model
(model_valid false: such a run counts for nothing, so the series stops
there and says so). The work is one task per onset, balance and stepping,
spread over the cores (or a Dask cluster's workers: executor.py,
docs/campaign.md). Every run is an in-process session (biped-inproc: the
controller and the plant in one process exchanging the same encoded frames
as over SocketCAN), ended 0.1 s after a fall, without truth.csv unless
asked (--keep-runs). All runs of one task fork from one walk up to the push
(biped-inproc --scan), which gives the plain runs' results to the byte: the
compensator does not act before the push, so its on and off share that
walk, while balance and stepping change the walk from its start and so
cannot. "Survived" means no fall until `after_s` after the push has ended,
by the plant's fall rule (docs/plant.md).
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from ..bus import protocol
from ..run import executor
from ..paths import INPROC_BIN
from ..stamp import stamp
from . import step_bound, sweep_findings

# The gait (docs/gait.md, "Schedule and numbers"): single support 0.55 s, double
# support 0.10 s, two steps to a cycle; the paper's onset is mid single support.
GAIT_CYCLE_S = 1.30
PAPER_ONSET_S = 1.8
# Session time of the walk's phases: it starts at 0.3 s, single support k
# (1-based) begins at 1.0 + 0.65 (k - 1) s and lasts 0.55 s.
FIRST_SS_S, STEP_S, SS_S = 1.0, 0.65, 0.55


BALANCES = ("paper", "dcm")
MODE_GRAMMAR = ("a mode is a balance, paper or dcm, then optionally +stepping, +comp and +faults, the "
                "last under --faults FILE (e.g. paper, paper+comp, dcm+stepping+comp, dcm+stepping+comp+faults)")
DEFAULT_MODES = "paper,paper+comp"


def mode_name(balance: str, stepping: bool, comp: bool, faults: bool = False) -> str:
    return balance + ("+stepping" if stepping else "") + ("+comp" if comp else "") + ("+faults" if faults else "")


def variant_name(balance: str, stepping: bool, faults: bool = False) -> str:
    """The walk a mode's runs share with its comp on/off twin: balance[+stepping][+faults]."""
    return balance + ("+stepping" if stepping else "") + ("+faults" if faults else "")


@dataclass(frozen=True)
class Mode:
    balance: str = "paper"
    stepping: bool = False
    comp: bool = False
    faults: bool = False      # under the sweep's fault plan (--faults)

    @property
    def name(self) -> str:
        return mode_name(self.balance, self.stepping, self.comp, self.faults)

    @property
    def variant(self) -> tuple[str, bool, bool]:
        return self.balance, self.stepping, self.faults

    @property
    def clean(self) -> "Mode":
        """The same mode without the fault plan."""
        return Mode(self.balance, self.stepping, self.comp)


class ModeError(ValueError):
    """A --modes list that does not parse; the message is one line and says the grammar."""


def parse_mode(text: str) -> Mode:
    """One mode, its tokens in any order, as its Mode (whose name is canonical)."""
    tokens = [t.strip() for t in text.split("+")]

    def bad(why: str) -> ModeError:
        return ModeError(f"mode '{text}': {why}; {MODE_GRAMMAR}")

    seen: set[str] = set()
    for t in tokens:
        if not t:
            raise bad("an empty token")
        if t not in BALANCES and t not in ("stepping", "comp", "faults"):
            raise bad(f"unknown token '{t}'")
        if t in seen:
            raise bad(f"'{t}' twice")
        seen.add(t)
    balances = [t for t in tokens if t in BALANCES]
    if not balances:
        raise bad("no balance")
    if len(balances) > 1:
        raise bad(f"two balances ({' and '.join(balances)})")
    return Mode(balances[0], "stepping" in seen, "comp" in seen, "faults" in seen)


def parse_modes(text: str) -> list[Mode]:
    """A comma list of modes, in the order given (the table's columns)."""
    modes: list[Mode] = []
    for item in text.split(","):
        if not item.strip():
            raise ModeError(f"'{text}' has an empty mode; {MODE_GRAMMAR}")
        m = parse_mode(item.strip())
        if m in modes:
            raise ModeError(f"mode '{item.strip()}': {m.name} is already in the list; {MODE_GRAMMAR}")
        modes.append(m)
    return modes


def is_default(modes: list[Mode]) -> bool:
    """The paper's controller without and with compensation, in either order: today's table and plot."""
    return set(modes) == set(parse_modes(DEFAULT_MODES))


@dataclass(frozen=True)
class Series:
    onset_s: float
    comp: bool
    sign: int                 # +1 push (+x), -1 pull
    balance: str = "paper"
    stepping: bool = False
    robot: tuple = ()         # the robot's options for the plant and the node (robot_args), and the faults'
    faults: bool = False      # under the sweep's fault plan, whose options robot carries

    @property
    def mode(self) -> str:
        return mode_name(self.balance, self.stepping, self.comp, self.faults)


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
    balance: str = "paper"
    stepping: bool = False
    faults: bool = False

    @property
    def mode(self) -> str:
        return mode_name(self.balance, self.stepping, self.comp, self.faults)

    def to_json(self) -> dict:
        return {**asdict(self), "mode": self.mode}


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
    v = {"balance": s.balance, "stepping": s.stepping, "faults": s.faults}
    for f, rep in enumerate(reps, 1):
        o = outcome(rep)
        if o == "invalid":
            return SeriesResult(s.onset_s, s.comp, s.sign, f - 1, None, None, None, f, f,
                                list(rep.get("model_invalid_reasons", [])), forked, **v)
        if o == "fell":
            return SeriesResult(s.onset_s, s.comp, s.sign, f - 1, f, rep.get("fall_reason") or None,
                                rep.get("fall_time_s"), f, forked=forked,
                                invalid_reasons=list(rep.get("model_invalid_reasons", [])) or None, **v)
    return SeriesResult(s.onset_s, s.comp, s.sign, len(reps), None, None, None, len(reps), forked=forked, **v)


def _variant_args(balance: str, stepping: bool) -> list[str]:
    # Only what differs from the binary's defaults, so that the paper's sweep
    # runs exactly the commands it always has.
    return ([] if balance == "paper" else ["--balance", balance]) + (["--stepping", "on"] if stepping else [])


def _session_cmd(binary: Path, out: Path, onset_s: float, duration_s: float, push_s: float,
                 truth: bool, balance: str = "paper", stepping: bool = False, robot: tuple = ()) -> list[str]:
    return [str(binary), "--out", str(out), "--duration", repr(duration_s), "--push-start", repr(onset_s),
            "--push-duration", repr(push_s), "--mode", "walk", "--quiet", "--end-on-fall",
            *([] if truth else ["--no-truth"]), *_variant_args(balance, stepping), *robot]


FEET = ("centred", "paper")


def robot_args(foot: str) -> tuple:
    """The robot a sweep runs: the centred foot as the binaries have it, or
    the paper's robot and controller setting (scenarios/paper.toml: its foot,
    gait, base impedance, compensator and rows set by name), for the plant
    and the node."""
    if foot == "centred":
        return ()
    from ..config import scenario
    sc = scenario.load("paper")
    return (*sc.plant_args(), *sc.robot_args())


def _check(cmd: list[str], r: subprocess.CompletedProcess, ok=(0,)) -> None:
    if r.returncode not in ok:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")


def run_one(force_n: float, onset_s: float, comp: bool, duration_s: float, push_s: float,
            binary: Path = INPROC_BIN, keep: Path | None = None, balance: str = "paper",
            stepping: bool = False, robot: tuple = ()) -> dict:
    """One plain in-process session; its plant.json. No truth.csv unless kept."""
    with tempfile.TemporaryDirectory(prefix="sweep-") as tmp:
        out = keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        cmd = _session_cmd(binary, out, onset_s, duration_s, push_s, keep is not None, balance, stepping, robot)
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
        reps.append(run_one(s.sign * f, s.onset_s, s.comp, duration, push_s, binary, kept, s.balance, s.stepping,
                            s.robot))
        if outcome(reps[-1]) != "survived":
            break
    return series_result(s, reps, max_force_n, forked=False)


def _scan_name(s: Series) -> str:
    return f"{'on' if s.comp else 'off'}{'+' if s.sign > 0 else '-'}"


def run_onset(onset_s: float, series: list[Series], max_force_n: int, push_s: float, after_s: float,
              binary: Path = INPROC_BIN, keep: Path | None = None) -> list[SeriesResult]:
    """Every series of one onset and one balance/stepping from one shared
    prefix: biped-inproc --scan runs the walk up to the push once and forks
    each run from there. If the compensator acted before the push (no common
    prefix), plain runs."""
    variants = {(s.balance, s.stepping, s.robot) for s in series}
    if len(variants) != 1:
        # Balance, stepping and the robot act from the walk's start: series that differ in them share no prefix.
        raise ValueError(f"run_onset: one balance, stepping and robot per call, not {sorted(variants)}")
    (balance, stepping, robot), = variants
    duration = onset_s + push_s + after_s
    with tempfile.TemporaryDirectory(prefix="sweep-") as tmp:
        out = keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        cmd = _session_cmd(binary, out, onset_s, duration, push_s, keep is not None, balance, stepping, robot)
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


def keep_dir(onset_s: float, balance: str = "paper", stepping: bool = False, faults: bool = False) -> str:
    """A task's folder under --keep-runs: the paper's walk where it always was, the others beside it."""
    v = variant_name(balance, stepping, faults)
    return f"onset_{onset_s:.4f}" + ("" if v == "paper" else f"-{v}")


def onsets(n: int, first_s: float = PAPER_ONSET_S, cycle_s: float = GAIT_CYCLE_S) -> list[float]:
    """n onsets, the paper's first, evenly over one gait cycle, each on a whole
    control cycle (a fraction of one early where the spacing is not whole), so
    that the onset the report names is the one the plant applies (docs/plant.md)."""
    first, span = round(first_s / protocol.CYCLE_S), round(cycle_s / protocol.CYCLE_S)
    return [round((first + k * span // n) * protocol.CYCLE_S, 6) for k in range(n)]


def tasks(onset_list: list[float], modes: list[Mode], pulls: bool = True, robot: tuple = (),
          fault_args: tuple = ()) -> list[list[Series]]:
    """The series, one list per task: per onset, per balance/stepping/faults
    in the order the modes first ask for it, the comp settings those modes
    need. A +faults mode's runs take fault_args beside the robot's."""
    variants = list(dict.fromkeys(m.variant for m in modes))
    signs = (1, -1) if pulls else (1,)
    out = []
    for o in onset_list:
        for b, st, f in variants:
            comps = {m.comp for m in modes if m.variant == (b, st, f)}
            args = (*robot, *fault_args) if f else robot
            out.append([Series(o, c, sg, b, st, args, f) for c in (False, True) if c in comps for sg in signs])
    return out


def sweep(onset_list: list[float], max_force_n: int, push_s: float, after_s: float, jobs: int,
          pulls: bool = True, progress=sys.stderr, binary: Path | None = None,
          pool: executor.Pool | None = None, keep: Path | None = None,
          modes: list[Mode] | None = None, robot: tuple = (), fault_args: tuple = ()) -> list[SeriesResult]:
    """The series on `pool` (a Dask cluster, say), or on a local pool of
    `jobs`; one task per onset and balance/stepping. `keep`: every run's
    files under it. `modes`: default the paper's, comp off and on."""
    modes = modes or parse_modes(DEFAULT_MODES)
    if pool is None:
        with executor.Pool(jobs) as own:
            return sweep(onset_list, max_force_n, push_s, after_s, jobs, pulls, progress, binary, own, keep,
                         modes, robot, fault_args)
    by_task = tasks(onset_list, modes, pulls, robot, fault_args)

    def extra(ser):
        # Without an explicit binary each task finds its own where it runs (a Dask worker's build).
        if binary is None and keep is None:
            return ()
        return (binary or INPROC_BIN, keep / keep_dir(ser[0].onset_s, ser[0].balance, ser[0].stepping, ser[0].faults)
                if keep else None)
    results: list[SeriesResult] = []
    t0 = time.monotonic()
    args = [(ser[0].onset_s, ser, max_force_n, push_s, after_s, *extra(ser)) for ser in by_task]
    width = max(len(m.name) for m in modes) + 1
    for done, (_, rs) in enumerate(pool.run(run_onset, args), 1):
        results.extend(rs)
        if progress is not None:
            for r in rs:
                word = "push" if r.sign > 0 else "pull"
                stop = ("" if r.first_fall_n is None else f", falls at {r.first_fall_n} N ({r.fall_reason})") + \
                       ("" if r.first_invalid_n is None else f", {r.first_invalid_n} N left the model "
                        f"({', '.join(r.invalid_reasons or [])})")
                print(f"sweep [{done}/{len(args)} tasks] onset {r.onset_s:.3f} s, {r.mode + ',':<{width}} "
                      f"{word}: survives {r.max_survived_n} N{stop}  [{time.monotonic() - t0:.0f} s]",
                      file=progress, flush=True)
    order = {m.name: i for i, m in enumerate(modes)}
    results.sort(key=lambda r: (r.onset_s, r.sign, order[r.mode]))
    return results


def table(results: list[SeriesResult]) -> list[dict]:
    """One row per onset: the largest push and pull survived with and without
    compensation (the default modes' table: the paper's balance, no stepping)."""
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
        return _cell(r.get(key), r.get(key.replace("_n", "_invalid_n")), max_force_n)

    for r in rows:
        line = (f"| {r['onset_s']:.4f} | {cell(r, 'push_off_n')} | {cell(r, 'push_on_n')} | "
                f"{r.get('push_ratio') if r.get('push_ratio') is not None else '—'} |")
        if has_pull:
            line += (f" {cell(r, 'pull_off_n')} | {cell(r, 'pull_on_n')} | "
                     f"{r.get('pull_ratio') if r.get('pull_ratio') is not None else '—'} |")
        lines.append(line)
    lines += ["", _footnote(rows)]
    return "\n".join(lines) + "\n"


def _cell(v: int | None, invalid_n: int | None, max_force_n: int) -> str:
    if v is None:
        return "—"
    if invalid_n is not None:
        return f"{v} †"
    return f"≥ {v}" if v == max_force_n else str(v)


def _ratio(v: float | None) -> str:
    return "—" if v is None else str(v)


def _footnote(rows: list[dict]) -> str:
    if any(k.endswith("_invalid_n") for r in rows for k in r):
        return ("† the next force's run left the plant's model (model_valid false): the series stopped "
                "there, so the margin is at least this, not known to be this.")
    return "Every run counted was inside the plant's model (model_valid true)."


def _figure(causes: list[dict] | None):
    """The margins' axes, and below them the endings' (sweep_findings) where given."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if not causes:
        fig, ax = plt.subplots(figsize=(7.5, 4.2))
        return plt, fig, ax
    fig, (ax, below) = plt.subplots(2, 1, figsize=(7.5, 7.6), gridspec_kw={"height_ratios": [3, 2]})
    sweep_findings.draw_causes(below, causes)
    return plt, fig, ax


def plot(rows: list[dict], path: Path, paper_onset_s: float = PAPER_ONSET_S, causes: list[dict] | None = None):
    x = [r["onset_s"] for r in rows]
    plt, fig, ax = _figure(causes)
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
    _decorate(ax, x, paper_onset_s)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _decorate(ax, x: list[float], paper_onset_s: float) -> None:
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


def _key(sign: int, mode: str, what: str = "n") -> str:
    return f"{'push' if sign > 0 else 'pull'}_{mode}_{what}"


def mode_table(results: list[SeriesResult]) -> list[dict]:
    """One row per onset: per mode, the largest push and pull survived
    (push_<mode>_n, pull_<mode>_n; push_<mode>_invalid_n etc. where the
    series stopped at a run outside the plant's model)."""
    rows: dict[float, dict] = {}
    for r in results:
        row = rows.setdefault(r.onset_s, {"onset_s": r.onset_s})
        row[_key(r.sign, r.mode)] = r.max_survived_n
        if r.first_invalid_n is not None:
            row[_key(r.sign, r.mode, "invalid_n")] = r.first_invalid_n
    return [rows[o] for o in sorted(rows)]


def comp_pairs(modes: list[Mode]) -> list[tuple[str, bool, bool]]:
    """The balance/stepping/faults variants swept both without and with compensation."""
    return [(b, st, f) for b, st, f in dict.fromkeys(m.variant for m in modes)
            if Mode(b, st, False, f) in modes and Mode(b, st, True, f) in modes]


def worth_table(rows: list[dict], modes: list[Mode]) -> list[dict]:
    """What the compensator is worth: per onset and variant swept both ways,
    comp on / comp off of the largest push and pull survived (None where
    comp off survived nothing); empty without such a variant."""
    pairs = comp_pairs(modes)
    if not pairs:
        return []
    out = []
    for row in rows:
        w = {"onset_s": row["onset_s"]}
        for b, st, f in pairs:
            for sign in (1, -1):
                on, off = row.get(_key(sign, mode_name(b, st, True, f))), row.get(_key(sign, mode_name(b, st, False, f)))
                if on is not None and off is not None:
                    w[_key(sign, variant_name(b, st, f), "ratio")] = round(on / off, 3) if off > 0 else None
        out.append(w)
    return out


def modes_markdown(rows: list[dict], worth: list[dict], modes: list[Mode], max_force_n: int) -> str:
    signs = (1, -1) if any(k.startswith("pull_") for r in rows for k in r) else (1,)
    cols = [(sg, m.name) for sg in signs for m in modes]
    lines = ["| onset (s) | " + " | ".join(f"{'push' if sg > 0 else 'pull'}, {name} (N)" for sg, name in cols) + " |",
             "|---|" + "---|" * len(cols)]
    for r in rows:
        lines.append(f"| {r['onset_s']:.4f} | " + " | ".join(
            _cell(r.get(_key(sg, name)), r.get(_key(sg, name, "invalid_n")), max_force_n) for sg, name in cols)
            + " |")
    lines += ["", _footnote(rows)]
    if worth:
        wcols = [(sg, variant_name(*v)) for v in comp_pairs(modes) for sg in signs]
        lines += ["", "What the compensator is worth: the largest force survived with it over that without "
                  "(comp on / comp off), for each balance and stepping swept both ways.", "",
                  "| onset (s) | " + " | ".join(f"{'push' if sg > 0 else 'pull'}, {v}" for sg, v in wcols) + " |",
                  "|---|" + "---|" * len(wcols)]
        for w in worth:
            lines.append(f"| {w['onset_s']:.4f} | " + " | ".join(_ratio(w.get(_key(sg, v, "ratio")))
                                                                 for sg, v in wcols) + " |")
    return "\n".join(lines) + "\n"


def plot_modes(rows: list[dict], modes: list[Mode], path: Path, paper_onset_s: float = PAPER_ONSET_S,
               causes: list[dict] | None = None):
    """One colour per mode, pushes above zero and pulls below; dashed without
    compensation, as the default plot draws comp off."""
    x = [r["onset_s"] for r in rows]
    plt, fig, ax = _figure(causes)
    ring_label = "ringed: the next force left the plant's model"
    for i, m in enumerate(modes):
        color = f"C{i % 10}"
        labelled = False
        for sign, marker in ((1, "o"), (-1, "s")):
            key = _key(sign, m.name)
            if not any(key in r for r in rows):
                continue
            ax.plot(x, [sign * r.get(key, float("nan")) for r in rows], ("-" if m.comp else "--") + marker,
                    color=color, label=None if labelled else m.name)
            labelled = True
            ringed = [(r["onset_s"], sign * r[key]) for r in rows if r.get(_key(sign, m.name, "invalid_n"))]
            if ringed:
                ax.plot(*zip(*ringed), "o", ms=13, mfc="none", color=color, lw=0, label=ring_label)
                ring_label = None
    _decorate(ax, x, paper_onset_s)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _bound_section(doc: dict, results, onset_list, modes, foot: str, push_s: float, pulls: bool) -> str:
    """The stepping bound beside the margins (studies/step_bound.py), into doc["bound"]."""
    from ..config.programs import ProgramError
    if foot != "centred":
        return "The stepping bound is drawn for the centred foot's limits only: none for this foot.\n"
    try:
        lim = step_bound.Limits.of_node(FIRST_SS_S)
    except ProgramError as e:          # a cluster's sweep without a local build
        return f"No stepping bound: {e}.\n"
    bounds = {(o, sg): step_bound.bound(o, lim, sg, push_s) for o in onset_list for sg in ((1, -1) if pulls else (1,))}
    doc["bound"] = sweep_findings.against_bound(results, bounds)
    return sweep_findings.bound_markdown(doc["bound"], [m.name for m in modes])


def _fault_plan(path: Path | None, modes: list[Mode]):
    """The +faults modes' plan from --faults, or why not (one line)."""
    from ..config import faults
    from ..config.programs import ProgramError
    faulted = [m.name for m in modes if m.faults]
    if path is None:
        return None, (f"--modes {faulted[0]} needs --faults FILE.toml (docs/faults.md)" if faulted else None)
    if not faulted:
        return None, "--faults applies to the +faults modes, and --modes has none (e.g. dcm+stepping+comp+faults)"
    try:
        return faults.load(path), None
    except (faults.FaultError, ProgramError) as e:     # [faults.sensors] asks the plant for its table
        return None, f"--faults: {e}"


def _faults_section(doc: dict, results, modes: list[Mode], path: Path | None) -> str:
    """Each +faults mode beside its clean twin (sweep_findings.against_clean), into doc["under_faults"]."""
    if path is None:
        return ""
    doc["faults_plan"] = str(path)
    pairs = [(m.name, m.clean.name) for m in modes if m.faults and m.clean in modes]
    if not pairs:
        return f"\nThe +faults modes ran under `{path}`; none has its clean twin in --modes to compare with.\n"
    doc["under_faults"] = sweep_findings.against_clean(results, pairs)
    return "\n" + sweep_findings.clean_markdown(doc["under_faults"], pairs, str(path))


def main(args) -> int:
    try:
        # An empty --modes is refused, not taken for the default.
        given = getattr(args, "modes", None)
        modes = parse_modes(DEFAULT_MODES if given is None else given)
    except ModeError as e:
        print(f"biped-hil: --modes: {e}", file=sys.stderr)
        return 2
    plan, why = _fault_plan(getattr(args, "faults", None), modes)
    if why:
        print(f"biped-hil: {why}", file=sys.stderr)
        return 2
    scheduler = getattr(args, "scheduler", None)
    # On a cluster the workers' builds count, not this machine's.
    if scheduler is None and not INPROC_BIN.exists():
        print(f"biped-hil: {INPROC_BIN} is missing; run 'make'", file=sys.stderr)
        return 4
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    ol = [float(v) for v in args.onset] if args.onset else onsets(args.onsets)
    foot = getattr(args, "foot", None) or "centred"
    robot = robot_args(foot)
    n_series = len(ol) * len(modes) * (1 if args.no_pulls else 2)
    n_tasks = len(tasks(ol, modes))
    t0 = time.monotonic()
    try:
        with executor.Pool(args.jobs, scheduler) as pool:
            print(f"sweep: {len(ol)} onsets x modes {', '.join(m.name for m in modes)} x "
                  f"{'push' if args.no_pulls else 'push/pull'} = {n_series} series in {n_tasks} tasks "
                  f"(one per onset, balance and stepping), 1..{args.max_force} N, the {foot} foot, "
                  f"on {pool.describe()}; "
                  f"results in {out}", file=sys.stderr)
            keep = args.keep_runs.resolve() if getattr(args, "keep_runs", None) else None
            results = sweep(ol, args.max_force, args.push_duration, args.after, pool.jobs, not args.no_pulls,
                            pool=pool, keep=keep, modes=modes, robot=robot,
                            fault_args=(*plan.plant_args(), *plan.args()) if plan else ())
    except executor.SchedulerError as e:
        print(f"biped-hil: {e}", file=sys.stderr)
        return 4
    except RuntimeError as e:
        print(f"biped-hil: sweep failed: {e}", file=sys.stderr)
        return 4
    except KeyboardInterrupt:
        print("biped-hil: sweep interrupted; nothing written", file=sys.stderr)
        return 130
    doc = {"foot": foot, "max_force_n": args.max_force, "push_duration_s": args.push_duration, "after_s": args.after,
           "modes": [m.name for m in modes], "wall_s": round(time.monotonic() - t0, 1),
           "series": [r.to_json() for r in results]}
    if is_default(modes):
        rows = table(results)
        md = markdown(rows, args.max_force)
        doc["table"] = rows
    else:
        rows = mode_table(results)
        worth = worth_table(rows, modes)
        md = modes_markdown(rows, worth, modes, args.max_force)
        doc["table"], doc["comp_worth"] = rows, worth
    doc["worst"], doc["falls_by_cause"] = sweep_findings.worst(results), sweep_findings.by_cause(results)
    md += "\n" + sweep_findings.markdown(doc["worst"], doc["falls_by_cause"]) + "\n" + \
        _bound_section(doc, results, ol, modes, foot, args.push_duration, not args.no_pulls) + \
        _faults_section(doc, results, modes, getattr(args, "faults", None))
    (out / "sweep.json").write_text(json.dumps(doc, indent=1) + "\n")
    robot_words = ("the centred foot, the node's own settings" if foot == "centred" else
                   "the paper's foot and controller setting (scenarios/paper.toml)")
    (out / "sweep.md").write_text(f"# Push sweep\n\n{stamp('biped-hil sweep')} The robot: {robot_words} "
                                  f"(docs/model.md, \"The foot\").\n\n{md}")
    if is_default(modes):
        plot(rows, out / "sweep.png", causes=doc["falls_by_cause"])
    else:
        plot_modes(rows, modes, out / "sweep.png", causes=doc["falls_by_cause"])
    print(md, end="")
    print(f"files: {out / 'sweep.json'}, sweep.md, sweep.png")
    return 0
