"""One HIL session: the controller and the plant over SocketCAN, or both in
one process; then summary.json. Either way the plant writes bus.log, the
session's record of every frame it handled (sim/devices/bus_log.hpp): the
lockstep waits for the plant, so the record loses nothing. candump can
watch as well (Request.candump: candump.log), as an independent observer
that may fall behind."""
import json
import math
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from ..mcu import m4
from ..progress import Progress
from .prefetch import Prefetch
from ..paths import BRIDGE_BIN, FW_BIN, GATEWAY_BIN, INPROC_BIN, SIM_BIN
from ..config.faults import SENSOR_PARAMS
from ..config.scenario import Scenario


# The recorder's socket queue: at lockstep speed a busy machine can leave
# candump behind by thousands of frames, and a full queue drops them.
CANDUMP_RCVBUF = 8 << 20


# plant.json's model-validity members, carried into summary.json as they are.
VALIDITY_KEYS = ("model_valid", "model_invalid_reasons", "pad_max_penetration_m", "pad_bottomed_s",
                 "joint_stop_max_torque_nm")


# Lockstep's wait for a cycle's feedback: without faults it only has to
# outlast a busy machine (a late answer counted missing would part the
# transports); with a fault plan each lost frame costs it once, so shorter.
FB_TIMEOUT_MS = 5000
FB_TIMEOUT_FAULTS_MS = 1000
# The boot handshake's limit in lockstep: the emulated MCU waits in real
# time while idle, and a machine running two emulated VMs can take longer
# than the node's 10 s default for the plant's first answer.
BOOT_TIMEOUT_S = 120


EXIT_NOT_INSTALLED = 3        # a tool or build the session needs is missing (the message names the fix)


class SessionError(RuntimeError):
    """A session that could not run; `child_rc` is the binary's exit code
    where one refused (2: it found an argument impossible)."""

    def __init__(self, message: str, child_rc: int | None = None):
        super().__init__(message)
        self.child_rc = child_rc


@dataclass
class Request:
    scenario: Scenario
    out: Path
    transport: str = "inprocess"
    iface: str = "vcan0"
    realtime: bool = False
    duration_s: float | None = None
    push_n: float | None = None
    push_start_s: float | None = None
    push_duration_s: float | None = None
    comp: bool | None = None
    quiet: bool = False
    candump: bool = False      # SocketCAN: also record candump.log with candump
    node: str = "host"         # SocketCAN: host (build/biped-fw) or m4 (the ELF on QEMU, docs/mcu.md)
    faults: object = None      # a faults.FaultPlan over the scenario's [faults] (None: the scenario's)
    plant_iface: str = "vcan1" # SocketCAN with faults: the plant's side of the gateway
    key: Path | None = None    # FW_CMD's key file, given to the node (docs/protocol.md)
    fb_timeout_ms: int | None = None   # lockstep's feedback wait (None: FB_TIMEOUT_MS, or the faults' one)

    # The effective values: command line over scenario file.
    @property
    def duration(self) -> float:
        return self.duration_s if self.duration_s is not None else self.scenario.duration_s

    @property
    def push(self) -> dict:
        p = self.scenario.push
        return {"force_n": p.force_n if self.push_n is None else self.push_n,
                "start_s": p.start_s if self.push_start_s is None else self.push_start_s,
                "duration_s": p.duration_s if self.push_duration_s is None else self.push_duration_s}

    @property
    def fault_plan(self):
        return self.faults if self.faults is not None else self.scenario.faults

    @property
    def compensation(self) -> bool:
        return self.scenario.compensation if self.comp is None else self.comp


def _plant_args(req: Request) -> list[str]:
    p = req.push
    return ["--out", str(req.out), "--duration", repr(req.duration), "--push", repr(p["force_n"]),
            "--push-start", repr(p["start_s"]), "--push-duration", repr(p["duration_s"]),
            *(["--substeps", str(req.scenario.substeps)] if req.scenario.substeps else []),
            *req.scenario.plant_args(), *(req.fault_plan.plant_args() if req.fault_plan else [])]


def _sensor_faults(req: Request) -> dict:
    """The sensors' parameters the session set, the fault plan's over the scenario's."""
    plan = req.fault_plan.sensors if req.fault_plan else {}
    return {**{k: v for k, v in req.scenario.params.items() if k in SENSOR_PARAMS}, **plan}


def _controller_args(req: Request) -> list[str]:
    return req.scenario.controller_args(compensation=req.compensation)


def inproc_args(req: Request) -> list[str]:
    """biped-inproc's options for the request but --out: what `biped-hil run
    --transport inprocess` gives it, for the studies that run it themselves."""
    args = [*_plant_args(req), *_controller_args(req)]
    k = args.index("--out")
    del args[k:k + 2]
    return args


# A request's values and the plant's options they become (biped-sim --list-options).
_PLANT_OPTIONS = {"--duration": lambda r: r.duration, "--push": lambda r: r.push["force_n"],
                  "--push-start": lambda r: r.push["start_s"], "--push-duration": lambda r: r.push["duration_s"]}


def check_request(req: Request) -> None:
    """The session's length and push against the ranges the plant publishes
    (--list-options), and a push that acts: a force that starts after the
    end or lasts no time, or a push's timing without a force, is an error,
    not a session that quietly runs without it."""
    from ..config import programs
    rows = programs.plant_options(INPROC_BIN if req.transport == "inprocess" else SIM_BIN)
    for flag, value_of in _PLANT_OPTIONS.items():
        row, value = rows[flag], value_of(req)
        if not (math.isfinite(value) and row["min"] <= value <= row["max"]):
            raise SessionError(f"{flag} needs {row['min']:g}..{row['max']:g} {row['unit']}, got {value:g}", 2)
    p = req.push
    if p["force_n"] != 0 and p["duration_s"] == 0:
        raise SessionError(f"the push of {p['force_n']:g} N lasts 0 s: give it a length (--push-duration S) "
                           "or no force (--push 0)", 2)
    if p["force_n"] != 0 and p["start_s"] >= req.duration:
        raise SessionError(f"the push starts at {p['start_s']:g} s, at or after the session's end "
                           f"({req.duration:g} s): start it earlier (--push-start) or run longer (--duration)", 2)
    if p["force_n"] == 0 and (req.push_start_s is not None or req.push_duration_s is not None):
        raise SessionError("--push-start and --push-duration time a push, and there is no force: add --push N", 2)


def check_node_options(sc: Scenario, duration_s: float | None = None) -> None:
    """The node's word on the scenario's controller options (the foot's rule
    among them) before anything starts: `biped-fw --check`, with the
    session's length where the node runs it (SocketCAN)."""
    _require(FW_BIN)
    if duration_s is not None:
        r = subprocess.run([str(FW_BIN), "--check", "--duration", repr(duration_s)], capture_output=True, text=True)
        if r.returncode != 0:
            lines = r.stderr.strip().splitlines() or ["the node refused the session's length"]
            raise SessionError(lines[-1].removeprefix("biped-fw: "), r.returncode)
    r = subprocess.run([str(FW_BIN), "--check", *sc.controller_args()], capture_output=True, text=True)
    if r.returncode != 0:
        lines = r.stderr.strip().splitlines()
        line = lines[-1] if lines else "the node refused its options"
        for option, key in (("--foot-heel", "heel_m"), ("--foot-toe", "toe_m"), ("--foot-boundary", "boundary_m")):
            line = line.replace(f"{option} (fw_app.foot.{key})", f"robot.{key}").replace(option, f"robot.{key}")
        raise SessionError(f"{sc.path}: {line.removeprefix('biped-fw: ')}", r.returncode)


# How long a stopped binary has to write its files before it is killed.
STOP_GRACE_S = 20.0


def _stop(proc: subprocess.Popen | None) -> None:
    """Stops a child the way its files survive: SIGTERM (each binary then
    ends its cycle, writes its report and closes its files on a whole
    line), SIGKILL only if it does not go."""
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=STOP_GRACE_S)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def _require(binary: Path):
    if not binary.exists():
        raise SessionError(f"{binary} is missing; run 'make'")


def _progress(prefix: str, duration: float, stream, quiet: bool) -> str:
    """Turns the binaries' 't=... s' lines into progress on stderr (a bar on
    a terminal); returns the last other line (a binary's reason, when it stops)."""
    last = ""
    with Progress(duration, prefix, " s", quiet=quiet) as bar:
        for line in stream:
            line = line.rstrip()
            if line.startswith(("qemu-system-arm: warning:", "qemu-system-arm: -chardev")):
                continue        # the emulator's own notes (the board's unused network chip, the link's socket)
            if line and "t=" not in line:
                last = line
            t = line.split("t=", 1)[1].split()[0] if "t=" in line else ""
            if t.replace(".", "", 1).isdigit():
                bar.update_to(min(float(t), duration))
            elif line and not quiet:
                bar.write(line)
    return last


def _pace(cmd: list[str], label: str, req: Request) -> subprocess.Popen:
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    try:
        reason = _progress(f"[{label}]", req.duration, proc.stderr, req.quiet)
        proc.wait()
    except KeyboardInterrupt:
        _stop(proc)
        raise
    if proc.returncode != 0:
        raise SessionError(f"{Path(cmd[0]).name} exited with {proc.returncode}" + (f": {reason}" if reason else ""),
                           proc.returncode)
    return proc


def inprocess_cmd(req: Request, binary: Path = INPROC_BIN) -> list[str]:
    """The in-process session's whole command, for this build or another's
    (the Q16.16 one, say): plant, controller, record, faults, autostart."""
    plan = req.fault_plan
    return [str(binary), *_plant_args(req), *_controller_args(req), "--bus-log", str(req.out / "bus.log"),
            *(plan.args() if plan else []), *_autostart_args(req)]


def run_inprocess(req: Request) -> None:
    _require(INPROC_BIN)
    _pace(inprocess_cmd(req), "inprocess", req)


def _start_candump(req: Request):
    if not req.candump:
        return None, None
    log = open(req.out / "candump.log", "w")
    return subprocess.Popen(["candump", "-L", "-r", str(CANDUMP_RCVBUF), req.iface], stdout=log,
                            stderr=subprocess.PIPE), log


def _stop_candump(recorder, log) -> None:
    if recorder is None:
        return
    # candump flushes its output on SIGINT; give the socket a moment to drain.
    time.sleep(0.2)
    recorder.send_signal(signal.SIGINT)
    try:
        recorder.wait(timeout=10)
    except subprocess.TimeoutExpired:
        recorder.kill()
    log.close()


def _wait_ready(proc: subprocess.Popen, timeout_s: float, name: str = "biped-sim") -> list[str]:
    """Reads a binary's stderr until it says it is ready."""
    lines = []
    got = threading.Event()

    def reader():
        # Keeps draining after "ready" so the pipe never fills and blocks the sim.
        for line in proc.stderr:
            lines.append(line.rstrip())
            if "ready" in line:
                got.set()
        got.set()      # it ended: no need to wait out the timeout
    t = threading.Thread(target=reader, daemon=True)
    t.start()
    if not got.wait(timeout_s) or not any("ready" in line for line in lines):
        proc.kill()
        raise SessionError(f"{name} did not start: " + " | ".join(lines[-3:]))
    return lines


def _start_gateway(req: Request):
    """With a fault plan: the gateway between the node's interface and the
    plant's, ready before either starts."""
    plan = req.fault_plan
    if plan is None or not plan.on_bus:
        return None
    _require(GATEWAY_BIN)
    gw = subprocess.Popen([str(GATEWAY_BIN), "--node-iface", req.iface, "--plant-iface", req.plant_iface,
                           "--stats", str(req.out / "faults.json"), *plan.args()],
                          stderr=subprocess.PIPE, text=True)
    _wait_ready(gw, 30, "biped-gateway")
    return gw


class SocketcanSession:
    """The programs of one SocketCAN session: candump, the fault gateway and
    the plant first (the node's first SYNC must find them listening), then
    the node; stopped node first, so the plant's record ends on the node's
    last frames. `run_socketcan` paces a whole session through it; a test
    handle (biped_hil.testing) starts the node and talks to it meanwhile."""

    def __init__(self, req: Request):
        for b in (FW_BIN, SIM_BIN):
            _require(b)
        self.req = req
        self.recorder = self.log = self.gw = self.sim = self.node = self.bridge = None
        self._tmp = None

    def start_plant(self) -> None:
        req = self.req
        self.recorder, self.log = _start_candump(req)
        self.gw = _start_gateway(req)
        plant_iface = req.plant_iface if self.gw else req.iface
        self.sim = subprocess.Popen([str(SIM_BIN), "--iface", plant_iface, "--record-iface", req.iface,
                                     *_plant_args(req), "--bus-log", str(req.out / "bus.log")],
                                    stderr=subprocess.PIPE, text=True)
        _wait_ready(self.sim, 60)
        if self.recorder is not None and self.recorder.poll() is not None:
            raise SessionError("candump failed: " + self.recorder.stderr.read().decode().strip())

    def node_argv(self) -> list[str]:
        """The node's command; for the M4 it starts the bridge its UART link needs."""
        req = self.req
        if req.node == "m4":
            return self._m4_argv()
        cmd = [str(FW_BIN), "--iface", req.iface, "--duration", repr(req.duration),
               "--stats", str(req.out / "fw.json"), *_controller_args(req), *_key_args(req)]
        if req.realtime:
            return cmd + ["--realtime"] + _autostart_args(req)
        return cmd + _lockstep_args(req) + _autostart_args(req)

    def _m4_argv(self) -> list[str]:
        """QEMU with the ELF, its UART link on a unix socket, and the bridge
        between that socket and the bus (started here). QEMU's exit code is the node's."""
        req = self.req
        try:
            m4.require()
        except m4.NotInstalled as e:
            raise SessionError(str(e), EXIT_NOT_INSTALLED) from e
        _require(BRIDGE_BIN)
        if req.realtime:
            raise SessionError("--node m4 runs in lockstep only (board time is instructions under -icount)", 2)
        node_args = ["--duration", repr(req.duration), "--quiet", *_controller_args(req), *_key_args(req),
                     *_lockstep_args(req), *_autostart_args(req)]
        # A short path of its own: a unix socket's path has at most 107 bytes.
        self._tmp = tempfile.TemporaryDirectory(prefix="biped-m4-")
        link = Path(self._tmp.name) / "link.sock"
        self.bridge = subprocess.Popen([str(BRIDGE_BIN), "--socket", str(link), "--iface", req.iface, "--quiet"],
                                       stderr=subprocess.PIPE, text=True)
        return m4.qemu_argv(link, node_args)

    def pace(self) -> None:
        """Runs the node to its end, its progress on stderr, then the rest."""
        argv = self.node_argv()
        self.node = _pace(argv, "socketcan, m4" if self.req.node == "m4" else "socketcan", self.req)
        self.finish()

    def finish(self) -> None:
        """After the node's last cycle: the bridge, the plant and the gateway end, each checked."""
        if self.bridge is not None:
            try:
                self.bridge.wait(timeout=30)
            finally:
                _stop(self.bridge)
            if self.bridge.returncode != 0:
                raise SessionError(f"can-uart-bridge exited with {self.bridge.returncode}: "
                                   f"{self.bridge.stderr.read().strip()}")
        try:
            self.sim.wait(timeout=30)
        except subprocess.TimeoutExpired as e:
            raise SessionError("biped-sim did not finish after the controller's last cycle") from e
        if self.sim.returncode != 0:
            raise SessionError(f"biped-sim exited with {self.sim.returncode}")
        _stop(self.gw)
        if self.gw is not None and self.gw.returncode != 0:
            raise SessionError(f"biped-gateway exited with {self.gw.returncode}")

    def close(self) -> None:
        """Stops whatever still runs, node first (each writes its files)."""
        for p in (self.node, self.sim, self.bridge):
            _stop(p)
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None
        _stop_candump(self.recorder, self.log)
        self.recorder = None
        _stop(self.gw)


def _key_args(req: Request) -> list[str]:
    return ["--key", str(req.key)] if req.key is not None else []


def _lockstep_args(req: Request) -> list[str]:
    """The node's lockstep waits: its feedback (the request's, or by the fault plan), its boot."""
    fb_ms = req.fb_timeout_ms if req.fb_timeout_ms is not None else \
        (FB_TIMEOUT_FAULTS_MS if req.fault_plan and req.fault_plan.on_bus else FB_TIMEOUT_MS)
    return ["--fb-timeout-ms", str(fb_ms), "--boot-timeout-s", str(BOOT_TIMEOUT_S)]


def _autostart_args(req: Request) -> list[str]:
    return [] if req.scenario.autostart else ["--no-autostart"]


def run_socketcan(req: Request) -> None:
    s = SocketcanSession(req)
    try:
        s.start_plant()
        s.pace()
    finally:
        s.close()


def _read_json(path: Path):
    return json.loads(path.read_text()) if path.exists() else None


@dataclass
class _Measured:
    """What the summary measures in truth.csv and bus.log."""
    load: object            # busload.LogLoad, None without bus.log
    record: object          # busload.RecordCheck
    zmp: object             # gait_metrics.ZmpFigures
    steps: int
    distance_m: float
    steps_after_push: int
    touchdowns: object      # gait_metrics.TouchdownFigures


def _measure(req: Request, plant: dict, read=(None, None)) -> _Measured:
    """truth.csv (the columns the figures need) and bus.log (one
    candump.Record for the load, the record check and the ZMP), each read
    once: here, or while the session ran (`read`, from prefetch.Prefetch)."""
    from ..bus import busload, candump
    from ..judge import gait_metrics
    bus_log = req.out / "bus.log"
    truth, rec = read
    if rec is None:
        rec = candump.read(bus_log) if bus_log.exists() else None
    if truth is None:
        truth = gait_metrics.load_truth(req.out / "truth.csv", gait_metrics.SUMMARY_COLUMNS)
    fall_t = plant["fall_time_s"] if plant["fell"] else None
    steps, distance = gait_metrics.steps_from_truth(truth, fall_t)
    push_end = req.push["start_s"] + req.push["duration_s"]
    after = sum(1 for t in gait_metrics.step_times(truth) if t > push_end and (fall_t is None or t <= fall_t))
    return _Measured(
        load=busload.log_load(rec) if rec is not None else None,
        record=busload.check_record(rec) if rec is not None else None,
        zmp=gait_metrics.zmp_from_bus_log(rec, fall_t, truth, req.scenario.foot) if rec is not None else None,
        steps=steps, distance_m=distance, steps_after_push=after,
        touchdowns=gait_metrics.touchdowns_from_truth(truth if fall_t is None else truth[truth["t"] <= fall_t]))


def summarize(req: Request, interrupted: bool = False, read=(None, None)) -> dict:
    """summary.json from the session's files, each read once (`read`: truth.csv
    and bus.log as prefetch.Prefetch parsed them while the session ran)."""
    plant = json.loads((req.out / "plant.json").read_text())
    fw = _read_json(req.out / "fw.json") or {}
    faults = _read_json(req.out / "faults.json")
    m = _measure(req, plant, read)
    load, record, zmp, td = m.load, m.record, m.zmp, m.touchdowns
    steps, distance, steps_after_push = m.steps, m.distance_m, m.steps_after_push
    sim_time = plant["sim_time_s"]
    wall = plant["wall_s"]
    foot = req.scenario.foot
    summary = {
        "scenario": req.scenario.name,
        "transport": req.transport,
        "realtime": req.realtime,
        # SIGINT ended the session early: its files hold what ran, to the last whole line.
        "interrupted": interrupted,
        "compensation": req.compensation,
        "duration_s": sim_time,
        "fell": plant["fell"],
        "fall_reason": plant["fall_reason"] or None,
        "fall_time_s": plant["fall_time_s"] if plant["fell"] else None,
        # Steps and distance from the plant's truth, the ZMP as the controller
        # sensed it (FW_STATUS in bus.log), single support only.
        "steps": steps,
        "distance_m": round(distance, 4),
        "zmp_max_m": zmp.zmp_max_m if zmp else None,
        "zmp_min_m": zmp.zmp_min_m if zmp else None,
        # The plant's true ZMP over the same single-support cycles.
        "zmp_true_max_m": zmp.zmp_true_max_m if zmp else None,
        "zmp_true_min_m": zmp.zmp_true_min_m if zmp else None,
        "time_outside_boundary_s": zmp.time_outside_boundary_s if zmp else None,
        "single_support_s": zmp.single_support_s if zmp else None,
        "zmp_undefined_s": zmp.zmp_undefined_s if zmp else None,
        # The touchdown transient (median over touchdowns after a lift-off).
        "touchdown_peak_force_rate_n_s": td.peak_force_rate_n_s,
        "touchdown_rebound_m": td.rebound_m,
        "controller_mode": req.scenario.mode,
        # The foot the plant and the node ran on (foot.py).
        "foot": foot.as_dict(),
        "balance": req.scenario.balance,
        "stepping": req.scenario.stepping,
        "modulation": req.scenario.modulation,
        "compensation_active_s": zmp.compensation_active_s if zmp else None,
        "push": req.push,
        # Steps that landed after the push had ended (up to a fall).
        "steps_after_push": steps_after_push if req.push["force_n"] != 0 else None,
        "bus_load_max_pct": round(load.max_pct, 2) if load else None,
        "bus_load_mean_pct": round(load.mean_pct, 2) if load else None,
        # Cycles seen in bus.log, and every cyclic frame checked against the
        # cycle counters: the plant's record must lack none.
        "bus_log_cycles": load.cycles if load else None,
        "bus_frames_missing": record.missing if record else None,
        "bus_first_missing": record.first_missing if record else None,
        "bus_log_bad_lines": record.bad_lines if record else None,
        # Frames of the summary's IDs that would not decode: counted, not taken.
        "bus_frames_undecodable": zmp.undecodable if zmp else None,
        "realtime_factor": round(sim_time / wall, 3) if wall > 0 else math.inf,
        "controller": fw,
        # The fault layer's counts (docs/faults.md); None without a plan.
        "faults": faults,
        # The sensors' noise, bias and latency, the scenario's and the plan's.
        "sensors": _sensor_faults(req),
        "devices": plant["devices"],
        "max_out_of_plane_m": plant["max_out_of_plane_m"],
        # Whether the plant stayed inside its model up to the fall (docs/plant.md).
        **{k: plant[k] for k in VALIDITY_KEYS},
    }
    (req.out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def run(req: Request) -> dict:
    req.out.mkdir(parents=True, exist_ok=True)
    for stale in ("summary.json", "plant.json", "fw.json", "truth.csv", "bus.log", "candump.log", "faults.json"):
        (req.out / stale).unlink(missing_ok=True)
    interrupted = False
    # Only a lockstep in-process session leaves a core free: over SocketCAN
    # the programs take both, and in real time the plant must keep the clock.
    prefetch = Prefetch(req.out, enabled=req.transport == "inprocess" and not req.realtime)
    prefetch.start()
    try:
        if req.transport == "inprocess":
            run_inprocess(req)
        else:
            run_socketcan(req)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        read = prefetch.result()
    if interrupted and not (req.out / "plant.json").exists():
        raise SessionError("interrupted before the plant wrote anything")
    summary = summarize(req, interrupted, read)
    if interrupted:
        return summary
    # In lockstep an incomplete record is no evidence. In real time a slow
    # plant drops cycles by design (docs/protocol.md) and the summary counts
    # them; frames the fault layer took are missing by design, no more.
    allowed = summary["faults"]["to_plant_faulted"] if summary["faults"] else 0
    if not req.realtime and ((summary["bus_frames_missing"] or 0) > allowed or summary["bus_log_bad_lines"]):
        raise SessionError(f"the session's record {req.out / 'bus.log'} is incomplete: "
                           f"{summary['bus_frames_missing']} frames missing (first: {summary['bus_first_missing']}), "
                           f"{summary['bus_log_bad_lines']} unreadable lines")
    return summary
