"""The node's cost on the Cortex-M4F itself (part of make bench).

A scenario recorded in-process by the host build is replayed through the
ARM ELF on QEMU's mps2-an386 with the node's --profile meter on: the
board's TIMER0 ticks inside fw_app in each cycle (its begin, every
received frame, its end; not the UART link's framing, which a CAN FD
controller would not spend). Under -icount shift=0 an instruction is one
virtual nanosecond and a tick 40, so the counts are Thumb-2 instructions
of the node's own code, to the tick. A replay whose ARM node did not send
the host node's bytes in every cycle stops the section: a count is never
of a run that went elsewhere. The Q16.16 build is counted beside the
float one: its own host build records, its own ELF replays.
"""
from __future__ import annotations

import json
import subprocess
from pathlib import Path

from ..judge import gait_metrics
from ..mcu import m4
from ..bus import protocol
from ..config import scenario
from ..paths import Q16_BUILD, Q16_M4_ELF
from ..run import session
from .ctrl import FW_STATE_WALK, touchdown_cycles

# The budget's reference part: an STM32G4-class M4F at 170 MHz, about
# 1.25 cycles per instruction, 1 kHz.
MCU_HZ = 170e6
CPI = 1.25
PERIOD_S = protocol.CYCLE_S
GOAL_MEDIAN = 20_000         # instructions per cycle
GOAL_WORST = 30_000
CASES = (("paper (the walk)", "walk"), ("paper + comp, +20 N", "push20"),
         ("dcm + stepping + comp, +20 N", "push20_step"),
         ("dcm + stepping + comp, +36 N late in single support", "push36_step"))


def _share(n: int) -> float:
    return 100.0 * n * CPI / (MCU_HZ * PERIOD_S)


def _median(values: list[int]) -> int | None:
    return sorted(values)[len(values) // 2] if values else None


def _record_q16(req: session.Request) -> dict:
    """The session by the Q16.16 host build (its plant.json's fall flag)."""
    req.out.mkdir(parents=True, exist_ok=True)
    cmd = [*session.inprocess_cmd(req, Q16_BUILD / "biped-inproc"), "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"bench: {' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")
    return json.loads((req.out / "plant.json").read_text())


def _measure(out: Path, name: str, duration_s: float, q16: bool = False) -> dict:
    sc = scenario.load(name)
    rec = out / (name + ("-q16" if q16 else ""))
    req = session.Request(scenario=sc, out=rec, transport="inprocess", duration_s=duration_s, quiet=True)
    s = _record_q16(req) if q16 else session.run(req)
    r = m4.replay(rec / "bus.log", [*sc.controller_args(), "--profile"], elf=Q16_M4_ELF if q16 else None)
    if r.identical != r.cycles:
        # A count of a run that went elsewhere than the host node's is no count.
        raise RuntimeError(f"bench: the {name} replay left the host node's bytes: {r.detail}")
    statuses = gait_metrics.statuses(rec / "bus.log")
    walking = [k for k in sorted(r.cost) if k < len(statuses["cycle"]) and statuses["st_state"][k] == FW_STATE_WALK]
    vals = sorted(r.cost[k] for k in walking)
    if not vals:
        raise RuntimeError(f"bench: the {name} replay has no walking cycle")
    worst_k = max(r.cost, key=lambda k: r.cost[k])
    touch = touchdown_cycles(rec / "truth.csv")
    td = [r.cost[k] for k in walking if k in touch]
    first = walking[0] if walking else None
    return {"cycles": r.cycles, "identical": r.identical, "walking_cycles": len(walking),
            "median": vals[len(vals) // 2], "p99": vals[int(0.99 * (len(vals) - 1))],
            "worst": r.cost[worst_k], "worst_cycle": worst_k,
            "touchdown_worst": max(td) if td else None,
            "first_walking_cycle": first, "first_walking": r.cost[first] if first is not None else None,
            "planning": r.cost.get(first - 1, 0) if first else 0,
            "standing_median": _median([r.cost[k] for k in r.cost if k not in set(walking)]),
            "replay_wall_s": r.wall_s, "fell": s["fell"]}


def mcu_section(out: Path, duration_s: float = 10.0) -> tuple[list[str], dict]:
    head = ["## The node on the Cortex-M4F (QEMU mps2-an386, -icount shift=0)", ""]
    try:
        m4.require()
    except m4.NotInstalled as e:
        return head + [f"{e}; section skipped.", ""], {}
    figs = {label: _measure(out, name, duration_s) for label, name in CASES}
    q16_built = Q16_M4_ELF.exists() and (Q16_BUILD / "biped-inproc").exists()
    q16 = {label: _measure(out, name, duration_s, q16=True) for label, name in CASES} if q16_built else {}
    walk = figs[CASES[0][0]]
    md = head + [
        f"Thumb-2 instructions of one control cycle inside `fw_app` (begin, every received frame, end), "
        f"counted on the board by TIMER0 under `-icount shift=0` (40 instructions a tick), over each "
        f"scenario's {duration_s:g} s recorded in-process and replayed through `build/m4/biped-fw.elf`. "
        f"Share: of a {MCU_HZ / 1e6:g} MHz M4F's 1 ms at {CPI} cycles per instruction. Goal: median "
        f"≤ {GOAL_MEDIAN:,}, worst ≤ {GOAL_WORST:,}.",
        "",
        "| the walk | instructions | share |",
        "|---|---|---|",
        f"| median walking cycle | {walk['median']:,} | {_share(walk['median']):.1f} % |",
        f"| 99th percentile | {walk['p99']:,} | {_share(walk['p99']):.1f} % |",
        f"| worst cycle of the session (cycle {walk['worst_cycle']}) | {walk['worst']:,} | "
        f"{_share(walk['worst']):.1f} % |",
    ]
    if walk["touchdown_worst"]:
        md.append(f"| worst within 20 ms of a touchdown | {walk['touchdown_worst']:,} | "
                  f"{_share(walk['touchdown_worst']):.1f} % |")
    md += [
        f"| the first walking cycle (cycle {walk['first_walking_cycle']}) | {walk['first_walking']:,} | "
        f"{_share(walk['first_walking']):.1f} % |",
        f"| the planning cycle before it (posture controller + `gait_plan_prepare`) | {walk['planning']:,} | "
        f"{_share(walk['planning']):.1f} % |",
        f"| median standing cycle | {walk['standing_median']:,} | {_share(walk['standing_median']):.1f} % |",
        "",
        "| scenario | cycles identical to the host node | median | 99th percentile | worst | worst near a "
        "touchdown | replay wall (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, f in figs.items():
        md.append(f"| {label} | {f['identical']}/{f['cycles']} | {f['median']:,} | {f['p99']:,} | "
                  f"{f['worst']:,} | {f['touchdown_worst'] or 0:,} | {f['replay_wall_s']:.0f} |")
    md += ["", *_q16_table(figs, q16)]
    return md, {**figs, **{f"{label} (q16)": f for label, f in q16.items()}}


def _q16_table(figs: dict, q16: dict) -> list[str]:
    """Each mode's cost in the float ELF and the Q16.16 one, side by side."""
    if not q16:
        return [f"{Q16_M4_ELF} or {Q16_BUILD / 'biped-inproc'} is not built ('make q16'): no Q16.16 column.", ""]
    md = ["The Q16.16 ELF (`make q16`: the compensator and the touchdown law in fixed point) beside the float "
          "one, each replaying its own host build's record; within budget: median and worst both at most the goal.",
          "", "| scenario | float median | float worst | Q16 median | Q16 worst | Q16 / float (median) | within budget |",
          "|---|---|---|---|---|---|---|"]
    for label, f in figs.items():
        q = q16[label]
        ok = all(x["median"] <= GOAL_MEDIAN and x["worst"] <= GOAL_WORST for x in (f, q))
        md.append(f"| {label} | {f['median']:,} | {f['worst']:,} | {q['median']:,} | {q['worst']:,} | "
                  f"{q['median'] / f['median']:.3f} | {'yes' if ok else 'no'} |")
    return md + [""]
