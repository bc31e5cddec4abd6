"""make bench: the benchmark report.

Speed is measured, never asserted: the figures go into build/bench/report.md
(and .json) with the ratios between runs made side by side in one call.
The real-time factor is simulated time over wall time of one session.
On a host without CAN the SocketCAN session runs in the VM; the in-process
session is then run in the VM too, so that the transport ratio compares
like with like (the VM's emulated CPU is 10-40x slower than the host).
"""
import json
import platform
import sys
import time
from pathlib import Path

from ..config import scenario
from ..run import session, vm
from .ctrl import controller_section
from .harness import harness_section
from .mcu import mcu_section
from .plant import plant_section
from .speed import speed_section
from ..paths import BUILD, VENV_BIN
from ..stamp import stamp


WALK_S = 5.0      # the walking sessions of the transport comparison


def _session(out: Path, transport: str, duration: float, name: str = "stand") -> dict:
    req = session.Request(scenario=scenario.load(name), out=out / f"{name}-{transport}", transport=transport,
                          duration_s=duration, quiet=True)
    s = session.run(req)
    return {"transport": transport, "realtime_factor": s["realtime_factor"], "fell": s["fell"],
            "bus_load_max_pct": s["bus_load_max_pct"], "steps": s["steps"]}


def measure_here(out: Path, duration: float) -> dict:
    """Both transports in this environment (host with vcan, or inside the VM),
    standing and walking."""
    out.mkdir(parents=True, exist_ok=True)
    res = {t: _session(out, t, duration) for t in ("inprocess", "socketcan")}
    res["walk"] = {t: _session(out, t, WALK_S, "walk") for t in ("inprocess", "socketcan")}
    res["where"] = "vm" if vm.in_vm() else "host"
    (out / "here.json").write_text(json.dumps(res, indent=2) + "\n")
    return res


def _transport_md(duration: float, host_inproc: dict, host_walk: dict, side: dict, ratio: float) -> list[str]:
    """The report's head: both transports, standing and walking, side by side."""
    where = "the VM (TCG emulation)" if side["where"] == "vm" else "this host"
    return [
        "# Benchmark report",
        "",
        stamp("make bench"),
        "",
        f"Standing session, {duration:g} s of simulated time, lockstep. Real-time factor (RTF) = simulated "
        "time / wall time; above 1 is faster than real time.",
        "",
        "| run | where | RTF |",
        "|---|---|---|",
        f"| in-process | host | {host_inproc['realtime_factor']:.2f} |",
        f"| in-process | {where} | {side['inprocess']['realtime_factor']:.3f} |",
        f"| SocketCAN (biped-fw + biped-sim) | {where} | {side['socketcan']['realtime_factor']:.3f} |",
        "",
        f"In-process / SocketCAN, same environment, same run: **{ratio:.1f}x**.",
        f"Worst-cycle bus load measured from the SocketCAN session's bus.log: "
        f"{side['socketcan']['bus_load_max_pct']:.1f} %.",
        "",
        f"Walking session (scenario walk, {WALK_S:g} s):",
        "",
        "| run | where | RTF | steps |",
        "|---|---|---|---|",
        f"| in-process | host | {host_walk['realtime_factor']:.2f} | {host_walk['steps']} |",
        f"| in-process | {where} | {side['walk']['inprocess']['realtime_factor']:.3f} | "
        f"{side['walk']['inprocess']['steps']} |",
        f"| SocketCAN | {where} | {side['walk']['socketcan']['realtime_factor']:.3f} | "
        f"{side['walk']['socketcan']['steps']} |",
        "",
        f"In-process / SocketCAN walking, same environment: **"
        f"{side['walk']['inprocess']['realtime_factor'] / side['walk']['socketcan']['realtime_factor']:.1f}x**.",
        "",
    ]


def main(args) -> int:
    out: Path = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    duration = args.duration
    t0 = time.monotonic()
    host_inproc = _session(out / "host", "inprocess", duration)
    host_walk = _session(out / "host", "inprocess", WALK_S, "walk")
    if vm.host_can_run():
        side = measure_here(out / "side", duration)
    else:
        rc = vm.run_in_vm([str(VENV_BIN / "biped-hil"), "bench-here", "--out", str(out / "side"),
                           "--duration", str(duration)], [out])
        if rc != 0:
            print(f"biped-hil bench: the VM run failed ({rc})", file=sys.stderr)
            return 4
        side = json.loads((out / "side" / "here.json").read_text())
    ratio = side["inprocess"]["realtime_factor"] / side["socketcan"]["realtime_factor"]
    report = {
        "session": f"stand, {duration:g} s, lockstep",
        "host": platform.processor() or platform.machine(),
        "inprocess_host_rtf": host_inproc["realtime_factor"],
        f"inprocess_{side['where']}_rtf": side["inprocess"]["realtime_factor"],
        f"socketcan_{side['where']}_rtf": side["socketcan"]["realtime_factor"],
        "inprocess_over_socketcan": round(ratio, 2),
        "bus_load_max_pct": side["socketcan"]["bus_load_max_pct"],
        "bench_wall_s": round(time.monotonic() - t0, 1),
    }
    md = _transport_md(duration, host_inproc, host_walk, side, ratio)
    report["walk"] = {"inprocess_host_rtf": host_walk["realtime_factor"],
                      f"inprocess_{side['where']}_rtf": side["walk"]["inprocess"]["realtime_factor"],
                      f"socketcan_{side['where']}_rtf": side["walk"]["socketcan"]["realtime_factor"]}
    ctrl_md, ctrl_figs = controller_section(out / "controller")
    md += ctrl_md
    report["controller"] = ctrl_figs
    plant_md, plant_figs = plant_section(out / "plant", BUILD / "plant-bench")
    md += plant_md
    report["plant"] = plant_figs
    for key, section in (("speed", speed_section), ("harness", harness_section)):
        sec_md, sec_figs = section(out / key)
        md += sec_md
        report[key] = sec_figs
    mcu_md, mcu_figs = mcu_section(out / "mcu")
    md += mcu_md
    report["mcu"] = mcu_figs
    (out / "report.md").write_text("\n".join(md))
    (out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    print("\n".join(md))
    print(f"report: {out / 'report.md'}")
    return 0
