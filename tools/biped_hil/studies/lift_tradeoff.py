"""The compensator's knobs on the paper's robot over a family of pushes
(make paper's "The knobs" table; docs/compensator.md).

The paper's scenario (scenarios/paper.toml) with its compensator set each
way: the form (planned or Eq. 13 as written), K_gain and the planned
lift's hold. Each setting runs a family of pushes and onsets around the
paper's +15 N at 1.8 s, beside the same pushes without compensation, all
in-process; each run is judged on its truth.csv (truth_judge). The table
gives, per setting, the true peak's gain over the uncompensated run (mean
and worst) and the change in time past the band (mean and worst), and the
falls: a setting is chosen for the physics of the family, never for the
one case the paper names.
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from ..run import executor, session
from ..config import scenario
from ..judge import truth_judge
from ..paths import INPROC_BIN

PUSHES_N = (12.0, 15.0, 18.0)
ONSETS_S = (1.75, 1.8, 1.85)
PUSH_S = 0.2
DURATION_S = 4.0
# (form, K_gain, hold_s): hold_s only for the planned lift.
SETTINGS = tuple(("planned", k, h) for k in (1.5, 2.0, 3.0) for h in (0.07, 0.15)) + \
    tuple(("paper", k, None) for k in (1.0, 2.0, 3.0))


@dataclass
class Row:
    setting: tuple
    gain_mean_m: float
    gain_worst_m: float
    outside_mean_s: float
    outside_worst_s: float
    falls: int


def _scenario(setting):
    """The paper's scenario with the compensator set as `setting` (None: off)."""
    sc = scenario.load("paper")
    if setting is not None:
        sc.comp_lift, sc.comp_gain = setting[0], setting[1]
        if setting[2] is not None:
            sc.comp_hold_s = setting[2]
    return sc


def judge_session(sc, comp: bool, push_n: float, onset_s: float, duration_s: float = DURATION_S) -> dict:
    """One in-process session of scenario sc with one push, judged on its truth."""
    import subprocess
    req = session.Request(scenario=sc, out=Path("OUT"), comp=comp, push_n=push_n, push_start_s=onset_s,
                          push_duration_s=PUSH_S, duration_s=duration_s)
    with tempfile.TemporaryDirectory(prefix="lift-") as tmp:
        out = Path(tmp)
        cmd = [str(INPROC_BIN), "--out", str(out), "--quiet", *session.inproc_args(req)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if not (out / "truth.csv").exists():
            raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()[-200:]}")
        return truth_judge.judge(out, onset_s, PUSH_S, sc.foot).as_dict()


def judge_one(setting, push_n: float, onset_s: float) -> dict:
    """One in-process session of the family, judged on its truth."""
    return judge_session(_scenario(setting), setting is not None, push_n, onset_s)


def run(jobs: int = 0) -> list[Row]:
    import numpy as np
    family = [(p, o) for p in PUSHES_N for o in ONSETS_S]
    calls = [(s, p, o) for s in (None, *SETTINGS) for p, o in family]
    got = {}
    with executor.Pool(jobs) as pool:
        for i, result in pool.run(judge_one, calls):
            got[calls[i]] = result
    rows = []
    for s in SETTINGS:
        gains = [got[(None, p, o)]["peak_m"] - got[(s, p, o)]["peak_m"] for p, o in family]
        longer = [got[(s, p, o)]["outside_s"] - got[(None, p, o)]["outside_s"] for p, o in family]
        rows.append(Row(s, float(np.mean(gains)), float(np.min(gains)), float(np.mean(longer)),
                        float(np.max(longer)), sum(bool(got[(s, p, o)]["fell"]) for p, o in family)))
    return rows


def table(rows: list[Row]) -> str:
    lines = ["| form | K_gain | hold | peak lower, mean | peak lower, worst | longer past the band, mean | "
             "longer, worst | falls |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        form, k, hold = r.setting
        lines.append(f"| {form} | {k:g} | {'—' if hold is None else f'{hold:g} s'} | "
                     f"{r.gain_mean_m * 1000:+.1f} mm | {r.gain_worst_m * 1000:+.1f} mm | "
                     f"{r.outside_mean_s * 1000:+.0f} ms | {r.outside_worst_s * 1000:+.0f} ms | {r.falls} |")
    n = len(PUSHES_N) * len(ONSETS_S)
    head = (f"Each setting over {n} pushes ({', '.join(f'{p:g}' for p in PUSHES_N)} N at "
            f"{', '.join(f'{o:g}' for o in ONSETS_S)} s, {PUSH_S:g} s long), against the same pushes without "
            "compensation; the peak and the time past the band over the push's step and the next, from truth.csv.")
    return head + "\n\n" + "\n".join(lines) + "\n"
