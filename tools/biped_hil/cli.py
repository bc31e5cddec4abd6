"""biped-hil: the harness's command line.

  run        one session (summary.json, truth.csv, bus.log)
  busload    the bus-load budget from the DBC, or the load of a recorded log
  hil-tests  the HIL tests over vcan (inside one VM boot where the host has no CAN)
  sweep      the push-recovery sweep (in-process, over the cores or a Dask cluster)
  campaign   many in-process sessions over a grid or a random sample of overrides
  tradeoff   the paper's four push outcomes over a grid of base impedances (in-process, parallel)
  paper      the paper's cases, Figures 4-9 and a report
  demo       the headline HIL session
  bench      the benchmark report
  audit      the range audit of the core's state and outputs (fixed point)

Exit codes: 0 done (for run: the robot did not fall), 1 the robot fell,
2 bad arguments, 3 no CAN and no VM to run in, 4 a session failed.
"""
import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

from .config import faults, foot, programs, scenario
from .mcu import m4
from .run import session, vm
from .paths import ROOT, VENV_BIN

EXIT_FELL, EXIT_USAGE, EXIT_ENV, EXIT_SESSION = 1, 2, 3, 4
EXIT_INTERRUPTED = 130     # SIGINT, as a shell reports it

class _Parser(argparse.ArgumentParser):
    """argparse with a bad argument in one line and the way to the help, exit 2."""

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: {message} (see {self.prog} --help)\n")


def _on_off(text: str) -> bool:
    if text not in ("on", "off"):
        raise argparse.ArgumentTypeError("must be 'on' or 'off'")
    return text == "on"


def _add_sweep(sub):
    sw = sub.add_parser("sweep", help="push-recovery sweep: the largest push survived per onset and mode "
                        "(in-process, parallel)")
    sw.add_argument("--out", type=Path, default=ROOT / "out" / "sweep", help="output folder (default out/sweep)")
    sw.add_argument("--onsets", type=int, default=8, help="onsets spread over one gait cycle from 1.8 s (default 8)")
    sw.add_argument("--onset", action="append", metavar="S", help="an onset in s (repeatable; replaces --onsets)")
    sw.add_argument("--max-force", type=int, default=40, help="stop a series at this force, N (default 40)")
    sw.add_argument("--push-duration", type=float, default=0.2, help="push length, s (default 0.2)")
    sw.add_argument("--after", type=float, default=4.0,
                    help="survived = no fall until this long after the push, s (default 4: six steps)")
    sw.add_argument("--jobs", type=int, default=0, help="parallel sessions (default: the cores; the cluster's "
                    "threads with --scheduler)")
    sw.add_argument("--no-pulls", action="store_true", help="pushes only")
    sw.add_argument("--foot", choices=("centred", "paper"), default="centred",
                    help="the robot: the centred foot (default) or the paper's foot and controller setting "
                    "(scenarios/paper.toml; docs/model.md)")
    # Parsed by sweep.main, which refuses a bad list in one line (argparse would add its usage).
    sw.add_argument("--modes", metavar="LIST", default="paper,paper+comp",
                    help="the controller modes to sweep, comma-separated, each BALANCE[+stepping][+comp][+faults]: "
                    "BALANCE paper (the paper's base impedance) or dcm (the capture point's CoP law), "
                    "+stepping capture-point stepping, +comp the ZMP compensator, +faults under --faults; e.g. "
                    "paper+comp,dcm+comp,dcm+stepping+comp (default paper,paper+comp: the paper's controller "
                    "without and with compensation, with their ratio)")
    sw.add_argument("--keep-runs", type=Path, metavar="DIR",
                    help="keep every run's plant.json, fw.json and truth.csv under "
                    "DIR/onset_S[-VARIANT]/<on|off><+|->/N, VARIANT dcm, paper+stepping, dcm+stepping, ...+faults "
                    "(none: the paper's balance without stepping; a shared file system with --scheduler)")
    sw.add_argument("--faults", type=Path, metavar="FILE.toml",
                    help="the fault plan of the +faults modes (docs/faults.md; e.g. "
                    "scenarios/faults/noisy_delayed.toml: sensor noise and a cycle's latency)")
    sw.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                    help="run the series on this Dask scheduler's workers instead of a local pool "
                    "(docs/campaign.md, 'On a cluster')")


class _CampaignHelp(argparse.Action):
    """campaign --help: its long text (the file format) read from the module only then."""

    def __init__(self, option_strings, dest, **kw):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help="show this help and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        from .studies import campaign
        parser.description, parser.epilog = campaign.HELP, campaign.EPILOG
        parser.print_help()
        parser.exit()


def _add_campaign(sub):
    cp = sub.add_parser("campaign", help="many in-process sessions over a grid or a random sample of "
                        "scenario overrides (docs/campaign.md)", add_help=False,
                        formatter_class=argparse.RawDescriptionHelpFormatter)
    cp.add_argument("-h", "--help", action=_CampaignHelp)
    cp.add_argument("file", type=Path, metavar="FILE.toml", help="the campaign (e.g. scenarios/campaigns/example.toml)")
    cp.add_argument("--out", type=Path, help="output folder (default out/campaign/NAME, NAME the file's stem)")
    cp.add_argument("--jobs", type=int, default=0, help="parallel sessions on the local pool (default: the cores; "
                    "the cluster's threads with --scheduler)")
    cp.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                    help="run the sessions on this Dask scheduler's workers instead of a local pool")


def _add_tradeoff(sub):
    from .studies.tradeoff import DEFAULT_OMEGAS, DEFAULT_ZETAS
    tr = sub.add_parser("tradeoff", help="the paper's four push outcomes over a grid of the walking controller's "
                        "base impedance in x (in-process, parallel)")
    tr.add_argument("--omega", default=",".join(f"{w:g}" for w in DEFAULT_OMEGAS), metavar="W,W,...",
                    help="natural frequencies in x, rad/s, 0.5..20 (default %(default)s)")
    tr.add_argument("--zeta", default=",".join(f"{z:g}" for z in DEFAULT_ZETAS), metavar="Z,Z,...",
                    help="damping ratios, 0.1..5 (default %(default)s)")
    tr.add_argument("--out", type=Path, default=ROOT / "out" / "tradeoff", help="output folder (default out/tradeoff)")
    tr.add_argument("--jobs", type=int, default=0, help="parallel grid points (default: the cores)")
    tr.add_argument("--quiet", action="store_true", help="no progress output")
    tr.add_argument("--binary", type=Path, help="the biped-inproc to run (default build/biped-inproc)")
    tr.add_argument("--foot", choices=("centred", "paper"), default="centred",
                    help="the robot: the centred foot (default) or the paper's foot and controller setting "
                    "(scenarios/paper.toml), its band and toe for the outcomes")


def _add_run(sub):
    """biped-hil run: one session."""
    run = sub.add_parser("run", help="run one session")
    run.add_argument("--scenario", required=True, help=f"name in scenarios/ or a .toml path "
                     f"({', '.join(scenario.available())})")
    run.add_argument("--out", required=True, type=Path, help="output directory")
    run.add_argument("--comp", type=_on_off, help="ZMP compensation on|off (default: the scenario's, on)")
    run.add_argument("--push", type=float, help="push force at the base CoM, N (negative pulls)")
    run.add_argument("--push-start", type=float, help="push onset, s")
    run.add_argument("--push-duration", type=float, help="push length, s")
    run.add_argument("--duration", type=float, help="session length, s of simulated time")
    run.add_argument("--transport", choices=("socketcan", "inprocess"), default="socketcan")
    run.add_argument("--iface", default="vcan0", help="CAN FD interface (default vcan0)")
    run.add_argument("--node", choices=("host", "m4"), default="host",
                     help="SocketCAN: the controller as build/biped-fw (host, default) or as the Cortex-M4F ELF "
                     "on QEMU's mps2-an386 behind build/can-uart-bridge (m4; make firmware, docs/mcu.md)")
    run.add_argument("--realtime", action="store_true", help="1 kHz timer instead of lockstep")
    run.add_argument("--candump", action="store_true",
                     help="SocketCAN: candump watches too, into candump.log (bus.log is the plant's own record)")
    run.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                     help="override a plant parameter (repeatable; build/biped-sim --list-params)")
    run.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                     help="set a controller parameter by name, on any node (repeatable; "
                          "build/biped-fw --list-params)")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--faults", type=Path, metavar="FILE.toml",
                     help="inject the faults of FILE's [faults] section between node and plant (docs/faults.md; "
                          "over SocketCAN through biped-gateway, the plant on vcan1); replaces the scenario's")
    run.add_argument("--mode", help="the controller's start: stand or walk (default: the scenario's)")
    run.add_argument("--modulation", type=_on_off, help="impedance modulation at touchdown on|off "
                     "(default: the scenario's, on)")
    run.add_argument("--steps", help="the walk's steps, 0..1000 (default: the scenario's, else 12)")
    run.add_argument("--balance", help="the base's balance in x: paper (the paper's impedance) or dcm (the "
                     "capture point's CoP law, beyond the paper; default: the scenario's, else paper)")
    run.add_argument("--stepping", type=_on_off, help="capture-point stepping on|off (beyond the paper; "
                     "default: the scenario's, else off)")
    run.add_argument("--foot", choices=tuple(foot.FEET), help="the robot's foot, for the plant and the node: "
                     "paper (the ankle at the heel, x_zmp,b 7 cm ahead) or centred (the ankle mid-sole, the band "
                     "+-3.5 cm); default: the scenario's [robot], else centred (docs/model.md)")


def _add_bus(sub):
    """The bus's own commands: its load, the HIL tests over it."""
    bl = sub.add_parser("busload", help="bus load from the DBC schedule or a candump -L log")
    bl.add_argument("--log", type=Path, help="a candump -L log to measure")

    ht = sub.add_parser("hil-tests", help="run the HIL tests (pytest -m hil) over vcan")
    ht.add_argument("pytest_args", nargs="*", help="extra pytest arguments (after --)")


def _add_paper(sub):
    """The paper's cases and the headline demo."""
    pp = sub.add_parser("paper", help="the paper's cases over the bus, Figures 4-9 and a report (out/paper)")
    pp.add_argument("--out", type=Path, default=ROOT / "out" / "paper", help="output folder (default out/paper)")
    pp.add_argument("--transport", choices=("socketcan", "inprocess"), default="socketcan")
    pp.add_argument("--runs-only", action="store_true", help="the sessions, no figures")
    pp.add_argument("--draw-only", action="store_true", help="the figures and the report from sessions already run")
    pp.add_argument("--quiet", action="store_true", help="no progress output")

    dm = sub.add_parser("demo", help="the headline HIL session: +20 N with and without compensation over "
                        "SocketCAN (out/demo)")
    dm.add_argument("--out", type=Path, default=ROOT / "out" / "demo", help="output folder (default out/demo)")
    dm.add_argument("--transport", choices=("socketcan", "inprocess"), default="socketcan")
    dm.add_argument("--runs-only", action="store_true", help="the sessions, no figure")
    dm.add_argument("--draw-only", action="store_true", help="the figure from sessions already run")
    dm.add_argument("--quiet", action="store_true", help="no progress output")


def _add_bench(sub):
    """The benchmark report and the range audit."""
    bn = sub.add_parser("bench", help="benchmark report")
    bn.add_argument("--out", type=Path, default=ROOT / "build" / "bench")
    bn.add_argument("--duration", type=float, default=10.0)

    au = sub.add_parser("audit", help="the range audit of the core's state and outputs: what a fixed-point "
                        "build must hold (out/audit)")
    au.add_argument("--out", type=Path, default=ROOT / "out" / "audit", help="output folder (default out/audit)")
    au.add_argument("--binary", help="the in-process runner to audit (default build/biped-inproc; "
                    "build/q16/biped-inproc for the Q16.16 build)")
    au.add_argument("--quiet", action="store_true", help="no progress output")


def _add_param(sub):
    """The node's parameters on a live session, and its key."""
    pm = sub.add_parser("param", help="the node's parameters by name on a live session: list, get NAME, "
                                      "set NAME VALUE (PARAM_GET / PARAM_SET; set needs --key, in STANDBY)")
    pm.add_argument("action", choices=("list", "get", "set"))
    pm.add_argument("name", nargs="?", help="module.row, as build/biped-fw --list-params names it")
    pm.add_argument("value", nargs="?", help="set: the new value, in the row's unit")
    pm.add_argument("--iface", default="vcan0", help="CAN FD interface of the session (default vcan0)")
    pm.add_argument("--key", type=Path, help="the node's key file (set only)")
    pm.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the answer (default 10)")
    kg = sub.add_parser("keygen", help="a new random FW_CMD key in a new file of mode 0600 (biped-fw --key FILE)")
    kg.add_argument("file", type=Path)


def _add_robustness(sub):
    """The loss study and the soak."""
    ls = sub.add_parser("loss", help="the largest random feedback loss the 10 s walk survives, in-process "
                        "through the fault layer (out/loss/report.md)")
    ls.add_argument("--out", type=Path, default=ROOT / "out" / "loss", help="output folder (default out/loss)")
    ls.add_argument("--rates", help="comma-separated loss rates 0..1 (default 0.01 .. 0.5)")
    ls.add_argument("--seeds", type=int, default=5, help="runs per rate, 1..100 (default 5)")
    ls.add_argument("--jobs", type=int, default=0, help="parallel runs (default: one per core)")
    ls.add_argument("--quiet", action="store_true", help="no progress output")

    sk = sub.add_parser("soak", help="in-process sessions with random faults, seeds and pushes, each checked "
                        "for complete and consistent files (build/soak/report.md)")
    sk.add_argument("-n", "--sessions", type=int, default=200, help="sessions, 1..100000 (default 200)")
    sk.add_argument("--seed", type=int, default=1, help="the soak's own seed (default 1)")
    sk.add_argument("--out", type=Path, default=ROOT / "build" / "soak", help="output folder (default build/soak)")
    sk.add_argument("--jobs", type=int, default=0, help="parallel sessions (default: one per core)")
    sk.add_argument("--quiet", action="store_true", help="no progress output")


def _add_views(sub):
    """The animation, the refactoring guard and the bench's VM part."""
    an = sub.add_parser("animate", help="the session in DIR as a stick figure from truth.csv and the bus record: "
                        "an MP4 (with ffmpeg) or a GIF")
    an.add_argument("dir", type=Path, help="a session's folder (biped-hil run --out DIR)")
    an.add_argument("--speed", type=float, default=1.0, help="playback speed, 0.05..20 (default 1: real time)")
    an.add_argument("--format", choices=("auto", "gif", "mp4"), default="auto",
                    help="auto (default): mp4 where ffmpeg is installed, else gif")
    an.add_argument("-o", "--output", type=Path, help="the file to write (default DIR/walk.gif or .mp4)")
    an.add_argument("--title", help="the title over the figure (default: the folder's name)")
    an.add_argument("--quiet", action="store_true", help="no progress output")

    gd = sub.add_parser("guard", help="the refactoring guard: truth.csv and bus.log of every scenario and of the "
                        "paper's cases, this tree against a commit, byte for byte")
    gd.add_argument("--ref", default="HEAD", help="the commit to hold this tree against (default HEAD)")
    gd.add_argument("--q16", action="store_true", help="also the Q16.16 build (REAL=q16)")

    # Internal: the part of the bench that runs inside the VM.
    bh = sub.add_parser("bench-here")
    bh.add_argument("--out", type=Path, required=True)
    bh.add_argument("--duration", type=float, default=10.0)


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="biped-hil", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="COMMAND")
    for add in (_add_run, _add_bus, _add_sweep, _add_campaign, _add_tradeoff, _add_paper, _add_bench,
                _add_param, _add_robustness, _add_views):
        add(sub)
    return ap

def _print_outcome(s: dict, out: Path):
    if s["fell"]:
        verdict = f"FELL ({s['fall_reason']} at {s['fall_time_s']:.3f} s)"
    elif s.get("steps"):
        verdict = f"walked {s['steps']} steps, {s['distance_m']:.2f} m"
    else:
        verdict = "stood"
    load = f", bus load max {s['bus_load_max_pct']:.1f} %" if s["bus_load_max_pct"] is not None else ""
    zmp = ""
    if s.get("zmp_max_m") is not None:
        zmp = (f", sensed ZMP {s['zmp_min_m'] * 100:+.1f}..{s['zmp_max_m'] * 100:+.1f} cm "
               f"({s['time_outside_boundary_s']:.3f} s outside the band)")
    print(f"{s['scenario']} [{s['transport']}]: {verdict} over {s['duration_s']:.3f} s{zmp}, "
          f"real-time factor {s['realtime_factor']:.2f}{load}")
    print(f"files: {out}/summary.json, truth.csv" + (", bus.log" if (out / "bus.log").exists() else ""))


def _reexec_in_vm(argv: list[str], rw_dirs: list[Path], stop_file: Path | None = None) -> int:
    try:
        return vm.run_in_vm([str(VENV_BIN / "biped-hil"), *argv], rw_dirs, stop_file=stop_file)
    except vm.VmError as e:
        print(f"biped-hil: {e}", file=sys.stderr)
        return EXIT_ENV


def _with_option(argv: list[str], name: str, value: str) -> list[str]:
    """argv with every form of `name` (--x V, --x=V) replaced by `name value`."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == name:
            skip = True
        elif not a.startswith(name + "="):
            out.append(a)
    return out + [name, value]


def cmd_run(args, argv) -> int:
    try:
        sc = scenario.load(args.scenario)
        for assignment in args.param:
            sc.override(assignment)
        for assignment in args.set:
            sc.override_set(assignment)
        sc.override_controller(mode=args.mode, modulation=args.modulation, steps=args.steps,
                               balance=args.balance, stepping=args.stepping)
        sc.override_foot(args.foot)
        plan = faults.load(args.faults) if args.faults is not None else None
        req = session.Request(scenario=sc, out=args.out.resolve(), transport=args.transport, iface=args.iface,
                              realtime=args.realtime, duration_s=args.duration, push_n=args.push,
                              push_start_s=args.push_start, push_duration_s=args.push_duration,
                              comp=args.comp, quiet=args.quiet, candump=args.candump, node=args.node, faults=plan)
        session.check_request(req)
        session.check_node_options(sc, req.duration if args.transport == "socketcan" else None)
    except programs.ProgramError as e:           # a build to make, not a bad argument
        print(f"biped-hil: {e}", file=sys.stderr)
        return EXIT_ENV
    except (scenario.ScenarioError, faults.FaultError) as e:
        print(f"biped-hil: {e}", file=sys.stderr)
        return EXIT_USAGE
    except session.SessionError as e:
        print(f"biped-hil: {e}", file=sys.stderr)
        return EXIT_USAGE if e.child_rc == 2 else EXIT_ENV
    if args.node == "m4":
        if args.transport != "socketcan":
            print("biped-hil: --node m4 runs over SocketCAN (--transport socketcan); the in-process runner "
                  "links the host node", file=sys.stderr)
            return EXIT_USAGE
        try:
            m4.require()
        except m4.NotInstalled as e:
            print(f"biped-hil: {e}", file=sys.stderr)
            return EXIT_ENV
    out = req.out
    if out.exists() and not out.is_dir():
        print(f"biped-hil: --out {args.out} is a file, not a directory; name a directory", file=sys.stderr)
        return EXIT_USAGE
    if args.transport == "socketcan" and plan is not None and plan.on_bus and vm.host_can_run(args.iface) \
            and not vm.host_can_run(session.Request.plant_iface):
        print(f"biped-hil: --faults puts the plant on '{session.Request.plant_iface}', which is missing or not "
              f"CAN FD; fix: 'IFACE={session.Request.plant_iface} make vcan'", file=sys.stderr)
        return EXIT_ENV
    if args.transport == "socketcan" and not vm.host_can_run(args.iface):
        if vm.in_vm():
            print(f"biped-hil: no CAN FD interface '{args.iface}' even inside the VM", file=sys.stderr)
            return EXIT_ENV
        if vm.kernel_has_can():
            print(f"biped-hil: interface '{args.iface}' is missing or not CAN FD; fix: 'make vcan'",
                  file=sys.stderr)
            return EXIT_ENV
        # The output directory is shared back read-write, by its absolute
        # path; a SIGINT here reaches the session in the VM through a file there.
        return _reexec_in_vm(_with_option(argv, "--out", str(out)), [out], stop_file=out / vm.STOP_FILE)
    vm.watch_stop_file()
    try:
        s = session.run(req)
    except session.SessionError as e:
        print(f"biped-hil: session failed: {e}", file=sys.stderr)
        # A binary that refused an argument: a bad argument, not a failed session.
        if e.child_rc == session.EXIT_NOT_INSTALLED:
            return EXIT_ENV
        return EXIT_USAGE if e.child_rc == 2 else EXIT_SESSION
    if s["interrupted"]:
        print(f"biped-hil: interrupted at t={s['duration_s']:.3f} s; {out}'s files are whole up to there "
              f"(summary.json says interrupted: true)", file=sys.stderr)
        return EXIT_INTERRUPTED
    _print_outcome(s, out)
    return EXIT_FELL if s["fell"] else 0


def cmd_busload(args) -> int:
    from .bus import busload
    if args.log is None:
        print(busload.schedule_table_markdown())
        return 0
    if not args.log.is_file():
        print(f"biped-hil: no such log: {args.log}", file=sys.stderr)
        return EXIT_USAGE
    r = busload.log_load(args.log)
    print(json.dumps({"log": str(args.log), "cycles": r.cycles, "frames": r.frames,
                      "max_pct": round(r.max_pct, 2), "mean_pct": round(r.mean_pct, 2),
                      "unparsed_lines": r.bad_lines, "budget_pct": busload.BUDGET_PCT}))
    return 0 if r.max_pct <= busload.BUDGET_PCT else 1


def cmd_hil_tests(args) -> int:
    """The suite's hil tests through the plugin, which boots the VM itself
    where this kernel has no CAN (docs/writing-tests.md, "The VM")."""
    pytest = [str(VENV_BIN / "python"), "-m", "pytest", "-m", "hil", "-p", "no:cacheprovider",
              "--basetemp", str(ROOT / "build" / "hil-tmp"), str(ROOT / "tests"), *args.pytest_args]
    return subprocess.call(pytest, cwd=ROOT)


def cmd_demo(args) -> int:
    from .report import paper
    if args.runs_only and args.draw_only:
        print("biped-hil: --runs-only and --draw-only exclude each other", file=sys.stderr)
        return EXIT_USAGE
    return paper.demo_main(args)


def _sweep_usage(args) -> str | None:
    if not 1 <= args.onsets <= 100:
        return "--onsets needs 1..100"
    if args.onset:
        try:
            values = [float(v) for v in args.onset]
        except ValueError:
            return "--onset needs a number of seconds"
        if not all(math.isfinite(v) and 0.5 <= v <= 1e4 for v in values):
            return "--onset needs 0.5 <= S <= 10000 (the walk starts at 0.3 s)"
    if not 1 <= args.max_force <= 500:
        return "--max-force needs 1..500 N"
    if not (math.isfinite(args.push_duration) and 0 < args.push_duration <= 5):
        return "--push-duration needs 0 < S <= 5"
    if not (math.isfinite(args.after) and 0 < args.after <= 60):
        return "--after needs 0 < S <= 60"
    if args.jobs < 0:
        return "--jobs needs N >= 0"
    return _scheduler_usage(args)


def _scheduler_usage(args) -> str | None:
    from .run import executor
    return executor.check_address(args.scheduler) if args.scheduler is not None else None


def cmd_campaign(args) -> int:
    bad = "--jobs needs N >= 0" if args.jobs < 0 else _scheduler_usage(args)
    if bad:
        print(f"biped-hil: {bad}", file=sys.stderr)
        return EXIT_USAGE
    from .studies import campaign
    return campaign.main(args)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:
        args = _parser().parse_args(argv)
    except SystemExit as e:
        return int(e.code or 0) and EXIT_USAGE
    if args.cmd == "run":
        return cmd_run(args, argv)
    if args.cmd == "busload":
        return cmd_busload(args)
    if args.cmd == "hil-tests":
        return cmd_hil_tests(args)
    if args.cmd == "demo":
        return cmd_demo(args)
    if args.cmd == "paper":
        from .report import paper
        if args.runs_only and args.draw_only:
            print("biped-hil: --runs-only and --draw-only exclude each other", file=sys.stderr)
            return EXIT_USAGE
        return paper.main(args)
    if args.cmd == "sweep":
        from .studies import sweep
        bad = _sweep_usage(args)
        if bad:
            print(f"biped-hil: {bad}", file=sys.stderr)
            return EXIT_USAGE
        return sweep.main(args)
    if args.cmd == "campaign":
        return cmd_campaign(args)
    if args.cmd == "tradeoff":
        from .studies import tradeoff
        return tradeoff.main(args)
    if args.cmd == "audit":
        from .studies import range_audit
        return range_audit.main(args)
    if args.cmd == "param":
        from .bus import params_bus
        if (args.action != "list" and not args.name) or (args.action == "set") != (args.value is not None):
            print("biped-hil param: list | get NAME | set NAME VALUE --key FILE (see --help)", file=sys.stderr)
            return 2
        return params_bus.main(args)
    if args.cmd == "keygen":
        from .bus import secoc
        try:
            secoc.keygen(args.file)
        except FileExistsError:
            print(f"biped-hil keygen: {args.file} exists; a key is never overwritten (remove it first)",
                  file=sys.stderr)
            return EXIT_USAGE
        except OSError as e:
            print(f"biped-hil keygen: cannot write {args.file}: {e.strerror}", file=sys.stderr)
            return EXIT_USAGE
        print(f"biped-hil keygen: a new key in {args.file} (mode 0600)")
        return 0
    if args.cmd == "loss":
        from .studies import loss
        return loss.main(args)
    if args.cmd == "soak":
        from .studies import soak
        return soak.main(args)
    if args.cmd == "animate":
        from .report import animate
        return animate.main(args)
    if args.cmd == "guard":
        from .studies import guard
        return guard.main(args)
    if args.cmd in ("bench", "bench-here"):
        from .bench import report as bench
        if args.cmd == "bench-here":
            bench.measure_here(args.out, args.duration)
            return 0
        return bench.main(args)
    return EXIT_USAGE


if __name__ == "__main__":
    sys.exit(main())
