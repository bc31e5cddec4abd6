"""What make paper's figures claim, each claim judged on the plant's truth
(truth_judge), the compensator's rule from its own status frames, and the
bound on any vertical-base compensator (lift_bound). docs/compensator.md says
why each threshold is what it is."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..studies import lift_bound
from ..judge import truth_judge
from ..judge.paper_figures import (AT_TOE_M, INSIDE_TOE_M, OFF_TOE_MIN_M, PEAK_GAIN_MIN_M, STEPS_ON,  # noqa: F401
                                   fig4_holds, fig5_off_holds, fig7_8_holds, uncompensated_figures_hold)

PUSH_START_S, PUSH_S = 1.8, 0.2
BOUND_WINDOW_S = (1.75, 2.3) # the push's single support, for the bound


@dataclass
class Claim:
    figure: str
    claim: str
    measured: str
    holds: bool


def judge_all(out: Path, keys) -> dict:
    return {k: truth_judge.judge(out / k, PUSH_START_S, PUSH_S) for k in keys}


def lift_braked_outside(trace) -> int:
    """Cycles where the compensator was active (the sensed ZMP past the band)
    and commanded a downward base acceleration."""
    import numpy as np
    return int(np.sum((trace.comp_active > 0) & (np.nan_to_num(trace.zdd_des) < -1e-6)))


def _cm(v):
    return "—" if v is None else f"{v * 100:.2f} cm"


def _mm(v):
    return "—" if v is None else f"{v * 1000:.1f} mm"


def _walks(j) -> bool:
    return not j.fell and j.model_valid


def fig5(j: dict, on_key: str, form: str) -> list[Claim]:
    off, on = j["push15_off"], j[on_key]
    passes = fig5_off_holds(off)
    gain = None if off.peak_m is None or on.peak_m is None else off.peak_m - on.peak_m
    return [
        Claim("5", "+15 N without compensation: past the boundary, at least 5 mm off the toe",
              f"peak {_cm(off.peak_m)}, {_mm(off.peak_toe_gap_m)} off the toe", passes),
        Claim("5", f"{form}: the true peak at least 3 mm lower", f"{_cm(on.peak_m)}, {_mm(gain)} lower",
              gain is not None and gain >= PEAK_GAIN_MIN_M),
        Claim("5", f"{form}: less time past the boundary (the push's step and the next)",
              f"{on.outside_s} s against {off.outside_s} s", on.outside_s < off.outside_s),
        Claim("5", f"{form}: both walk on", f"{on.steps_after_push} and {off.steps_after_push} steps after the push",
              _walks(on) and _walks(off)),
    ]


def fig9(j: dict, key: str, form: str) -> Claim:
    on = j[key]
    return Claim("9", f"+20 N, {form}: walks on {STEPS_ON} steps, the peak 2 mm inside the toe point",
                 f"{on.steps_after_push} steps, {_mm(on.min_toe_point_gap_m)} inside the toe point"
                 + (f" ({on.fall_reason})" if on.fell else ""),
                 _walks(on) and on.steps_after_push >= STEPS_ON and on.min_toe_point_gap_m is not None
                 and on.min_toe_point_gap_m >= INSIDE_TOE_M)


def claims(j: dict, traces: dict) -> list[Claim]:
    walk, off20 = j["walk"], j["push20_off"]
    out = [Claim("4", "the undisturbed walk's single-support ZMP inside the boundary",
                 f"peak {_cm(walk.undisturbed_max_m)}, {_mm(walk.boundary_m - walk.undisturbed_max_m)} inside",
                 fig4_holds(walk))]
    out += fig5(j, "push15_on", "planned lift") + fig5(j, "push15_on_eq13", "Eq. 13 as written")[1:]
    for key, form in (("push15_on", "planned lift"), ("push15_on_eq13", "Eq. 13 as written")):
        n = lift_braked_outside(traces[key])
        out.append(Claim("6", f"{form}: the return after the ZMP is back (no braking while outside)",
                         f"{n} cycles braked while outside", n == 0))
    out.append(Claim("7-8", "+20 N without compensation: at the toe point within 3 mm, the foot tips or falls",
                     f"{_mm(off20.min_toe_point_gap_m)} from the toe point; heel unloaded {off20.heel_lifted_s} s, "
                     f"pitch {off20.max_pitch_deg:.1f}°" + (f", fell ({off20.fall_reason})" if off20.fell else ""),
                     fig7_8_holds(off20)))
    out += [fig9(j, "push20_on", "planned lift"), fig9(j, "push20_on_eq13", "Eq. 13 as written")]
    return out


def claims_table(cl: list[Claim]) -> str:
    lines = ["| Fig. | claim | measured (truth.csv) | holds |", "|---|---|---|---|"]
    lines += [f"| {c.figure} | {c.claim} | {c.measured} | {'yes' if c.holds else '**no**'} |" for c in cl]
    return "\n".join(lines) + "\n"


def judge_table(j: dict, titles: dict) -> str:
    lines = ["| case | fell | steps after push | true peak | off the toe | off the toe point | past the band | "
             "heel unloaded | foot pitch |", "|---|---|---|---|---|---|---|---|---|"]
    for key, v in j.items():
        lines.append(f"| {titles[key]} | {v.fall_reason if v.fell else 'no'} | {v.steps_after_push} | {_cm(v.peak_m)} "
                     f"| {_mm(v.peak_toe_gap_m)} | {_mm(v.min_toe_point_gap_m)} | {v.outside_s} s | "
                     f"{v.heel_lifted_s} s | {'—' if v.max_pitch_deg is None else f'{v.max_pitch_deg:.1f}°'} |")
    return "\n".join(lines) + "\n"


def bound_table(out: Path, j: dict) -> str:
    """The bound and the causal bound, rigid and with the knees' motion,
    beside what each compensator reached, and how well each model predicts
    the planned lift's run from the uncompensated one."""
    lines = ["| push | without | bound (foresight) | causal bound | with the knees (foresight) | "
             "with the knees (causal) | planned lift | Eq. 13 as written |", "|---|---|---|---|---|---|---|---|"]
    err = {}
    for push, off, on, eq in (("+15 N", "push15_off", "push15_on", "push15_on_eq13"),
                              ("+20 N", "push20_off", "push20_on", "push20_on_eq13")):
        cells = []
        for knees in (False, True):
            dem = lift_bound.demand(out / off, *BOUND_WINDOW_S, knees=knees)
            cells += [_cm(lift_bound.bound(dem)[0]), _cm(lift_bound.bound(dem, causal=True)[0])]
            if push == "+15 N":      # the model's check: the planned lift's own run
                err[knees] = lift_bound.model_error_m(dem, out / off, out / on)
        lines.append(f"| {push} | {_cm(j[off].peak_m)} | {' | '.join(cells)} | {_cm(j[on].peak_m)} | "
                     f"{_cm(j[eq].peak_m)} |")
    lines += ["", "Each model's check: given the lift the planned-lift +15 N run made, the model predicts that run's "
              f"true ZMP from the uncompensated one's within {err[False] * 1000:.1f} mm rms (rigid) and "
              f"{err[True] * 1000:.1f} mm rms (with the knees), over the push's single support."]
    return "\n".join(lines) + "\n"
