"""biped-hil campaign: many in-process sessions over a grid or a random
sample of scenario overrides (docs/campaign.md).

The campaign file is checked whole before any session starts, against the
scenario format's ranges and the plant's own parameter table. Each session
is biped-inproc in a temporary directory; its outcome (plant.json, fw.json)
becomes one row of results.csv, in campaign order whatever order the
sessions finish in. Rows go to results.partial.csv while the campaign runs,
so a results.csv is only ever a complete one.
"""
from __future__ import annotations

import copy
import csv
import hashlib
import itertools
import json
import os
import random
import socket
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

from ..progress import Progress
from ..run import executor
from ..config import programs, scenario
from ..config.foot import SOLE_PARAMS
from ..paths import INPROC_BIN, ROOT

FORMAT = 1
MAX_SESSIONS = 100_000
RESULTS, PARTIAL = "results.csv", "results.partial.csv"
TOP_KEYS = ("format", "scenario", "duration_s", "samples", "seed", "axes")
# Axes over the session and controller options: name -> (scenario section, key).
SESSION_AXES = {"push_n": ("push", "force_n"), "push_start_s": ("push", "start_s"),
                "push_duration_s": ("push", "duration_s"), "comp": ("session", "compensation"),
                "substeps": ("session", "substeps"), "autostart": ("controller", "autostart"),
                "mode": ("controller", "mode"), "modulation": ("controller", "modulation"),
                "steps": ("controller", "steps"), "hold_at_s": ("controller", "hold_at_s"),
                **{key: ("gait", key) for key in ("step_length_m", "single_support_s", "double_support_s",
                                                  "base_height_m")}}
LABELS = {"push_n": "push force (N)", "push_start_s": "push onset (s)", "push_duration_s": "push duration (s)",
          "comp": "compensation", "substeps": "physics sub-steps", "autostart": "autostart",
          "mode": "controller mode", "modulation": "impedance modulation", "steps": "steps of the walk",
          "hold_at_s": "gait frozen at (s)", "step_length_m": "step length (m)",
          "single_support_s": "single support (s)", "double_support_s": "double support (s)",
          "base_height_m": "base height (m)"}
# wall_s differs from run to run: copied, it would make two runs of one campaign differ.
NOT_COPIED = {"wall_s"}
RANGE_BINS = 6

HELP = """\
Run many in-process sessions (build/biped-inproc, --end-on-fall) over a grid
or a random sample of overrides to one scenario, and tabulate how each ended.

  format = 1
  scenario = "walk"                 # scenarios/NAME.toml, or a .toml path beside the campaign
  duration_s = 4.0                  # simulated s per session (default: the scenario's)
  # samples = 500                   # present: a random sample of 500 (with seed = N); absent: the grid
  [axes]                            # a grid takes the Cartesian product, the first axis slowest
  push_n = [10.0, 20.0, 30.0]       # or {min = 0.0, max = 40.0}, drawn uniformly (random only)
  comp = [true, false]
  friction_mu = [0.5, 0.8]          # any plant parameter (build/biped-sim --list-params)

Axes: push_n, push_start_s, push_duration_s, comp, substeps, autostart, mode,
modulation, steps, hold_at_s, and any plant parameter (noise_seed, ...)."""

EPILOG = """\
Writes OUT/results.csv (one row per session, in campaign order: the axis values,
fell, fall_reason, fall_time_s and the other figures of plant.json and fw.json),
OUT/campaign.json (the resolved campaign, counts, wall time) and OUT/campaign.png
(fall rate against each varied axis). While running, rows go to
results.partial.csv; it becomes results.csv only when every session has run.

Exit codes: 0 every session ran (falls are results), 2 a bad campaign file
(nothing runs), 4 a session failed or the scheduler is unreachable, 130 Ctrl-C."""


class CampaignError(ValueError):
    pass


@dataclass(frozen=True)
class Spec:
    typ: type
    lo: float | None = None
    hi: float | None = None
    choices: tuple = ()


@dataclass
class Axis:
    name: str
    spec: Spec
    values: list | None = None            # a list to take (grid) or pick from (random)
    lo: float | None = None               # or a range to draw from uniformly (random)
    hi: float | None = None

    def draw(self, rng: random.Random):
        if self.values is not None:
            return rng.choice(self.values)
        if self.spec.typ is int:
            return rng.randint(int(self.lo), int(self.hi))
        # Six decimals: readable in the table, and well below any effect.
        return min(max(round(rng.uniform(self.lo, self.hi), 6), self.lo), self.hi)

    def varied(self) -> bool:
        return self.values is None or len(set(self.values)) > 1

    def resolved(self):
        return list(self.values) if self.values is not None else {"min": self.lo, "max": self.hi}


@dataclass
class Campaign:
    path: Path
    scenario: scenario.Scenario
    duration_s: float
    axes: list[Axis]
    samples: int | None = None
    seed: int | None = None

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def design(self) -> str:
        return "grid" if self.samples is None else "random"

    def points(self) -> list[dict]:
        """Every session's axis values, in campaign order (a grid: the first axis slowest)."""
        if self.samples is None:
            return [dict(zip((a.name for a in self.axes), combo))
                    for combo in itertools.product(*(a.values for a in self.axes))]
        rng = random.Random(self.seed)
        return [{a.name: a.draw(rng) for a in self.axes} for _ in range(self.samples)]


# ---- the campaign file ---------------------------------------------------

def _typed(path: Path, where: str, value, typ):
    if typ is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if (typ in (int, float) and isinstance(value, bool)) or not isinstance(value, typ):
        raise CampaignError(f"{path}: '{where}' must be {typ.__name__}, got {value!r}")
    return value


def _num(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def _checked(path: Path, where: str, value, spec: Spec):
    value = _typed(path, where, value, spec.typ)
    if spec.lo is not None and not spec.lo <= value <= spec.hi:
        raise CampaignError(f"{path}: '{where}' = {value!r} is outside [{_num(spec.lo)}, {_num(spec.hi)}]")
    if spec.choices and value not in spec.choices:
        raise CampaignError(f"{path}: '{where}' must be one of {', '.join(map(str, spec.choices))}, "
                            f"got {value!r}")
    return value


def axis_spec(path: Path, name: str) -> Spec:
    if name in SESSION_AXES:
        section, key = SESSION_AXES[name]
        typ, lo, hi = scenario.session_key(section, key)
        return Spec(typ, lo, hi, scenario.CONTROLLER_MODES if name == "mode" else ())
    params = programs.plant_params()
    if name in SOLE_PARAMS:
        raise CampaignError(f"{path}: 'axes.{name}': the sole is the foot's, for the plant and the node alike; "
                            f"set it in the campaign scenario's [robot] section (docs/model.md)")
    if name not in params:
        raise CampaignError(f"{path}: unknown key 'axes.{name}' (an axis is one of {', '.join(SESSION_AXES)} "
                            f"or a plant parameter of build/biped-sim --list-params)")
    p = params[name]
    if p["unit"] == "0/1":
        return Spec(bool)
    return Spec(int if p["integer"] else float, p["min"], p["max"])


def _range_axis(path: Path, name: str, body: dict, spec: Spec, random_design: bool) -> Axis:
    where = f"axes.{name}"
    if not random_design:
        raise CampaignError(f"{path}: '{where}' is a {{min, max}} range, which only a random campaign "
                            f"(samples = N) draws from; a grid needs a list")
    if spec.typ not in (int, float):
        raise CampaignError(f"{path}: '{where}' is a {spec.typ.__name__} axis: it needs a list, not a range")
    for key in body:
        if key not in ("min", "max"):
            raise CampaignError(f"{path}: unknown key '{where}.{key}' (a range has min and max)")
    if "min" not in body or "max" not in body:
        raise CampaignError(f"{path}: '{where}' needs both min and max")
    lo = _checked(path, f"{where}.min", body["min"], spec)
    hi = _checked(path, f"{where}.max", body["max"], spec)
    if lo > hi:
        raise CampaignError(f"{path}: '{where}' has min {lo!r} > max {hi!r}")
    return Axis(name, spec, lo=lo, hi=hi)


def _axis(path: Path, name: str, body, random_design: bool) -> Axis:
    spec = axis_spec(path, name)
    if isinstance(body, dict):
        return _range_axis(path, name, body, spec, random_design)
    if not isinstance(body, list):
        raise CampaignError(f"{path}: 'axes.{name}' must be a list of values or a {{min, max}} range, "
                            f"got {body!r}")
    if not body:
        raise CampaignError(f"{path}: 'axes.{name}' is empty")
    return Axis(name, spec, values=[_checked(path, f"axes.{name}[{i}]", v, spec) for i, v in enumerate(body)])


def _base_scenario(path: Path, name) -> scenario.Scenario:
    name = _typed(path, "scenario", name, str)
    # A file named by path is found beside the campaign, wherever it is run from.
    target = str(path.parent / name) if name.endswith(".toml") else name
    try:
        return scenario.load(target)
    except scenario.ScenarioError as e:
        raise CampaignError(f"{path}: 'scenario' = {name!r}: {e}") from None


def _read(path: Path) -> dict:
    if not path.is_file():
        raise CampaignError(f"{path}: no such campaign file")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise CampaignError(f"{path}: not valid TOML: {' '.join(str(e).split())}") from None
    for key in data:
        if key not in TOP_KEYS:
            raise CampaignError(f"{path}: unknown key '{key}' (a campaign has {', '.join(TOP_KEYS)})")
    if data.get("format") != FORMAT:
        raise CampaignError(f"{path}: 'format = {FORMAT}' is required")
    for key in ("scenario", "axes"):
        if key not in data:
            raise CampaignError(f"{path}: '{key}' is required")
    return data


def _design(path: Path, data: dict) -> tuple[int | None, int | None]:
    samples, seed = data.get("samples"), data.get("seed")
    if samples is None:
        if seed is not None:
            raise CampaignError(f"{path}: 'seed' needs 'samples' (a grid draws nothing)")
        return None, None
    samples = _checked(path, "samples", samples, Spec(int, 1, MAX_SESSIONS))
    if seed is None:
        raise CampaignError(f"{path}: 'samples' needs a 'seed', so the sample can be drawn again")
    return samples, _checked(path, "seed", seed, Spec(int, 0, 2 ** 63 - 1))


def load(path: Path) -> Campaign:
    """The campaign file, checked whole; CampaignError names the file and the key."""
    data = _read(path)
    base = _base_scenario(path, data["scenario"])
    samples, seed = _design(path, data)
    duration_s = base.duration_s
    if "duration_s" in data:
        duration_s = _checked(path, "duration_s", data["duration_s"], Spec(float, 0.001, 1e5))
    body = data["axes"]
    if not isinstance(body, dict):
        raise CampaignError(f"{path}: 'axes' must be a table ([axes])")
    if not body:
        raise CampaignError(f"{path}: 'axes' is empty (at least one axis)")
    axes = [_axis(path, name, value, samples is not None) for name, value in body.items()]
    c = Campaign(path, base, duration_s, axes, samples, seed)
    if samples is None:
        n = 1
        for a in axes:
            n *= len(a.values)
        if n > MAX_SESSIONS:
            raise CampaignError(f"{path}: 'axes' make a grid of {n} sessions, more than {MAX_SESSIONS}")
    return c


# ---- one session (runs on a pool process or a Dask worker) ------------------

def session_args(c: Campaign, point: dict) -> list[str]:
    """biped-inproc's options for one session but --out: the scenario with the point applied."""
    from ..run import session  # here: the workers, which import this module, need none of it
    sc = copy.deepcopy(c.scenario)
    for name, value in point.items():
        if name in SESSION_AXES:
            section, key = SESSION_AXES[name]
            setattr(sc.push if section == "push" else sc, key, value)
        else:
            sc.params[name] = int(value) if isinstance(value, bool) else value
    # The options as `biped-hil run --transport inprocess` gives them, so the two cannot drift apart.
    args = session.inproc_args(session.Request(scenario=sc, out=Path("OUT"), duration_s=c.duration_s))
    return args if sc.autostart else [*args, "--no-autostart"]


@lru_cache(maxsize=8)
def _build_id(path: str, mtime_ns: int, size: int) -> str:
    """A sha256 prefix of the binary, hashed once per process and build (mtime and size key the cache)."""
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()[:16]


def run_session(args: list[str]) -> dict:
    """One session where this runs; plant.json and fw.json as read, and which build ran it."""
    binary = INPROC_BIN
    with tempfile.TemporaryDirectory(prefix="campaign-") as tmp:
        cmd = [str(binary), "--out", tmp, *args, "--quiet", "--end-on-fall", "--no-truth"]
        try:
            r = subprocess.run(cmd, capture_output=True, text=True)
        except OSError as e:
            raise RuntimeError(f"cannot run {binary} on {socket.gethostname()}: {e.strerror or e}") from None
        if r.returncode != 0:
            last = (r.stderr.strip().splitlines() or ["no message"])[-1]
            raise RuntimeError(f"{binary.name} exited {r.returncode} on {socket.gethostname()}: {last}")
        plant = json.loads((Path(tmp) / "plant.json").read_text())
        fw_path = Path(tmp) / "fw.json"
        fw = json.loads(fw_path.read_text()) if fw_path.exists() else {}
    st = binary.stat()
    return {"plant": plant, "fw": fw, "host": socket.gethostname(),
            "build": _build_id(str(binary), st.st_mtime_ns, st.st_size)}


def _scalar(v) -> bool:
    return v is None or isinstance(v, (bool, int, float, str))


def result_row(index: int, point: dict, out: dict) -> dict:
    """The point, the outcome, then every other scalar of plant.json and (as fw_*) fw.json."""
    plant, fw = out["plant"], out["fw"]
    fell = bool(plant["fell"])
    row = {"session": index, **point, "fell": fell,
           "fall_reason": (plant.get("fall_reason") or None) if fell else None,
           "fall_time_s": plant.get("fall_time_s") if fell else None}
    for key, value in plant.items():
        if key not in row and key not in NOT_COPIED and _scalar(value):
            row[key] = value
    for key, value in fw.items():
        if _scalar(value):
            row[f"fw_{key}"] = value
    return row


# ---- the table ---------------------------------------------------------------

class Table:
    """results.partial.csv as rows come in; results.csv, in campaign order, once complete."""

    def __init__(self, out: Path):
        self.out = out
        self.rows: dict[int, dict] = {}
        self.columns: list[str] = []
        self._file = None
        self._writer = None

    @property
    def partial(self) -> Path:
        return self.out / PARTIAL

    def add(self, row: dict) -> None:
        self.rows[row["session"]] = row
        if self._writer is None or any(k not in self.columns for k in row):
            self._rewrite()
        else:
            self._writer.writerow(row)
            self._file.flush()

    def _rewrite(self) -> None:
        """The whole file again, in campaign order, with the columns seen so far;
        written aside and renamed, so that a Ctrl-C never leaves it half written."""
        self.close()
        self.columns = []
        for i in sorted(self.rows):
            self.columns += [k for k in self.rows[i] if k not in self.columns]
        aside = self.out / (PARTIAL + ".tmp")
        self._file = open(aside, "w", newline="")
        self._writer = csv.DictWriter(self._file, self.columns, restval="")
        self._writer.writeheader()
        self._writer.writerows(self.rows[i] for i in sorted(self.rows))
        self._file.flush()
        os.replace(aside, self.partial)

    def finish(self) -> Path:
        self._rewrite()
        self.close()
        os.replace(self.partial, self.out / RESULTS)
        return self.out / RESULTS

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = self._writer = None


def _dur(s: float) -> str:
    return f"{s:.0f} s" if s < 120 else f"{s / 60:.0f} min" if s < 7200 else f"{s / 3600:.1f} h"


def run(c: Campaign, points: list[dict], pool: executor.Pool, table: Table, progress=sys.stderr) -> dict:
    """Every session on the pool, each row into the table; the sessions' own wall time and builds."""
    prog = Progress(len(points), "campaign", " sessions", quiet=progress is None, stream=progress)
    session_wall_s, builds, fell = 0.0, {}, 0
    for i, out in pool.run(run_session, [(session_args(c, p),) for p in points]):
        row = result_row(i, points[i], out)
        table.add(row)
        session_wall_s += float(out["plant"].get("wall_s") or 0.0)
        # Workers with different builds give rows that do not compare: campaign.json tells.
        b = builds.setdefault(out["build"], {"sessions": 0, "hosts": set()})
        b["sessions"] += 1
        b["hosts"].add(out["host"])
        fell += bool(row["fell"])
        prog.advance(1, f"{fell} fell")
    prog.close()
    return {"session_wall_s": round(session_wall_s, 2),
            "builds": {k: {"sessions": v["sessions"], "hosts": sorted(v["hosts"])} for k, v in builds.items()}}


# ---- what came out -------------------------------------------------------------

def groups(axis: Axis, rows: list[dict], keep=None) -> list[dict]:
    """Sessions and falls per value of the axis (per bin of a range), over the rows `keep` accepts."""
    rows = [r for r in rows if keep is None or keep(r)]
    if axis.values is not None:
        counts = {v: [0, 0] for v in axis.values}
        for r in rows:
            counts[r[axis.name]][0] += 1
            counts[r[axis.name]][1] += r["fell"]
        return [{"value": v, "sessions": n, "fell": f} for v, (n, f) in counts.items()]
    lo, hi = axis.lo, axis.hi
    edges = [lo + (hi - lo) * k / RANGE_BINS for k in range(RANGE_BINS + 1)]
    counts = [[0, 0] for _ in range(RANGE_BINS)]
    for r in rows:
        k = min(int((r[axis.name] - lo) / (hi - lo) * RANGE_BINS), RANGE_BINS - 1) if hi > lo else 0
        counts[k][0] += 1
        counts[k][1] += r["fell"]
    return [{"min": round(edges[k], 6), "max": round(edges[k + 1], 6), "sessions": n, "fell": f}
            for k, (n, f) in enumerate(counts)]


def _value_text(g: dict) -> str:
    if "value" not in g:
        return f"{g['min']:.3g}..{g['max']:.3g}"
    v = g["value"]
    return ("on" if v else "off") if isinstance(v, bool) else f"{v:g}" if isinstance(v, float) else str(v)


def label(name: str) -> str:
    if name in LABELS:
        return LABELS[name]
    unit = programs.plant_params()[name]["unit"]
    return f"{name} ({unit})" if unit else name


def _design_text(c: Campaign) -> str:
    if c.samples is None:
        return "grid over " + " x ".join(a.name for a in c.axes)
    return f"random sample of {c.samples}, seed {c.seed}, over {', '.join(a.name for a in c.axes)}"


def summary(c: Campaign, rows: list[dict], where: str, wall_s: float) -> str:
    fell = sum(r["fell"] for r in rows)
    lines = [f"campaign {c.name}: {len(rows)} sessions of {c.duration_s:g} s from '{c.scenario.name}' "
             f"({_design_text(c)}) on {where}: {fell} fell ({100 * fell / max(len(rows), 1):.0f} %), "
             f"{_dur(wall_s)}"]
    for a in c.axes:
        if a.varied():
            cells = [f"{_value_text(g)}: {g['fell']}/{g['sessions']}" for g in groups(a, rows)]
            lines.append(f"  fell by {a.name:<16} " + "   ".join(cells))
    return "\n".join(lines)


def resolved(c: Campaign) -> dict:
    """The campaign as run: the base scenario's values and every axis."""
    sc = c.scenario
    base = {"compensation": sc.compensation, "substeps": sc.substeps, "autostart": sc.autostart,
            "mode": sc.mode, "modulation": sc.modulation, "steps": sc.steps, "hold_at_s": sc.hold_at_s,
            "push": {"force_n": sc.push.force_n, "start_s": sc.push.start_s, "duration_s": sc.push.duration_s},
            "params": dict(sc.params)}
    return {"format": FORMAT, "campaign": str(c.path), "scenario": sc.name, "scenario_path": str(sc.path),
            "design": c.design, "samples": c.samples, "seed": c.seed, "duration_s": c.duration_s,
            "base": base, "axes": {a.name: a.resolved() for a in c.axes}}


def _rate_pct(g: dict) -> float:
    return 100 * g["fell"] / g["sessions"] if g["sessions"] else float("nan")


def _annotate(ax, xs, gs):
    if len(gs) > 12:
        return
    for x, g in zip(xs, gs):
        if g["sessions"]:
            ax.annotate(f"{g['fell']}/{g['sessions']}", (x, _rate_pct(g)), textcoords="offset points",
                        xytext=(0, 4), ha="center", fontsize=6, color="0.35")


def _panel(ax, axis: Axis, rows: list[dict], split: Axis | None):
    """One axis: lines over a number, bars over on/off or names; on and off apart where comp varies."""
    subsets = [(None, None)] if split is None or split is axis else [("compensation on", True),
                                                                      ("compensation off", False)]
    numeric = axis.spec.typ in (int, float)
    for k, (name, comp) in enumerate(subsets):
        gs = groups(axis, rows, None if comp is None else (lambda r, comp=comp: r["comp"] is comp))
        if numeric:
            xs = [g["value"] if "value" in g else (g["min"] + g["max"]) / 2 for g in gs]
            ax.plot(xs, [_rate_pct(g) for g in gs], "-o" if comp is not False else "--s", label=name)
        else:
            width = 0.8 / len(subsets)
            xs = [i - 0.4 + width * (k + 0.5) for i in range(len(gs))]
            # On and off in the colours of the other panels' lines.
            colours = [f"C{0 if g['value'] else 1}" for g in gs] if axis is split else None
            ax.bar(xs, [_rate_pct(g) for g in gs], width * 0.9, label=name, color=colours)
            ax.set_xticks(range(len(gs)), [_value_text(g) for g in gs])
        _annotate(ax, xs, gs)
    if axis.spec.typ is int and axis.values is not None and len(set(axis.values)) <= 12:
        ax.set_xticks(sorted(set(axis.values)))
    ax.set_ylim(-4, 112)
    ax.set_xlabel(label(axis.name) + (" (binned)" if axis.values is None else ""))
    ax.set_ylabel("fell (% of sessions)")
    ax.grid(alpha=0.3)
    if subsets[0][0]:
        ax.legend(fontsize=7)


def plot(c: Campaign, rows: list[dict], path: Path) -> None:
    """Fall rate against each varied axis, split by compensation where that varies too."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    varied = [a for a in c.axes if a.varied()]
    ncols = min(max(len(varied), 1), 3)
    nrows = -(-max(len(varied), 1) // ncols)
    fig, axs = plt.subplots(nrows, ncols, figsize=(4.3 * ncols, 3.4 * nrows), squeeze=False)
    split = next((a for a in varied if a.name == "comp"), None)
    for ax, a in zip(axs.flat, varied):
        _panel(ax, a, rows, split)
    for ax in list(axs.flat)[len(varied):]:
        ax.axis("off")
    fell = sum(r["fell"] for r in rows)
    if not varied:
        axs[0][0].text(0.5, 0.5, f"no axis varies: {fell} of {len(rows)} sessions fell", ha="center",
                       va="center", transform=axs[0][0].transAxes)
    fig.suptitle(f"{c.name}: {fell} of {len(rows)} sessions fell ('{c.scenario.name}', "
                 f"{c.duration_s:g} s, {c.design})", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_outputs(c: Campaign, table: Table, where: str, wall_s: float, stats: dict) -> Path:
    """results.csv (now complete), campaign.json and campaign.png."""
    results = table.finish()
    rows = [table.rows[i] for i in sorted(table.rows)]
    fell = sum(r["fell"] for r in rows)
    doc = {**resolved(c), "sessions": len(rows), "fell": fell, "fall_rate": round(fell / max(len(rows), 1), 4),
           "executor": where, "wall_s": round(wall_s, 2), **stats,
           "columns": table.columns, "by_axis": {a.name: groups(a, rows) for a in c.axes}}
    (table.out / "campaign.json").write_text(json.dumps(doc, indent=1) + "\n")
    plot(c, rows, table.out / "campaign.png")
    print(summary(c, rows, where, wall_s))
    if len(stats["builds"]) > 1:
        print(f"note: the sessions ran {len(stats['builds'])} different builds of biped-inproc "
              f"(campaign.json 'builds'); their rows may not compare")
    print(f"files: {results}, campaign.json, campaign.png")
    return results


# ---- the command -----------------------------------------------------------------

def _point_text(point: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in point.items())


def _left_text(table: Table, total: int) -> str:
    if not table.rows:
        return "no session had finished, no results written"
    return f"the {len(table.rows)} of {total} rows that finished are in {table.partial} (no {RESULTS})"


def _clear(out: Path) -> None:
    """No output of an earlier run may pass for this one's, whatever happens next."""
    for stale in (RESULTS, PARTIAL, "campaign.json", "campaign.png"):
        (out / stale).unlink(missing_ok=True)


def main(args) -> int:
    out: Path = args.out if args.out is not None else ROOT / "out" / "campaign" / args.file.stem
    if out.exists() and not out.is_dir():
        print(f"biped-hil: --out {out} is not a directory", file=sys.stderr)
        return 2
    _clear(out)
    try:
        c = load(args.file)
    except (CampaignError, scenario.ScenarioError) as e:
        print(f"biped-hil: {e}", file=sys.stderr)
        return 2
    if args.scheduler is None and not INPROC_BIN.exists():
        print(f"biped-hil: {INPROC_BIN} is missing; run 'make' (or set BIPED_HIL_INPROC to a built "
              f"biped-inproc)", file=sys.stderr)
        return 4
    out.mkdir(parents=True, exist_ok=True)
    points, table, t0 = c.points(), Table(out), time.monotonic()
    try:
        with executor.Pool(args.jobs, args.scheduler) as pool:
            where = pool.describe()
            print(f"campaign {c.name}: {len(points)} sessions of {c.duration_s:g} s from '{c.scenario.name}' "
                  f"({_design_text(c)}) on {where}; results in {out}", file=sys.stderr, flush=True)
            stats = run(c, points, pool, table)
    except executor.SchedulerError as e:
        print(f"biped-hil: {e}", file=sys.stderr)
        return 4
    except executor.TaskError as e:
        print(f"biped-hil: campaign failed at session {e.index} ({_point_text(points[e.index])}): {e}; "
              f"{_left_text(table, len(points))}", file=sys.stderr)
        return 4
    except KeyboardInterrupt:
        print(f"biped-hil: campaign interrupted; {_left_text(table, len(points))}", file=sys.stderr)
        return 130
    finally:
        table.close()
    write_outputs(c, table, where, time.monotonic() - t0, stats)
    return 0
