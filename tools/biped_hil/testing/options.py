"""What a test asks of its session, as `hil_session(...)` and the `hil`
marker take it: the node, the transport, the scenario and its overrides,
a fault plan and the key. `request` turns it into the harness's
session.Request, checked as `biped-hil run` checks its options."""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path

from ..bus import secoc
from ..config import faults as faults_mod
from ..config import programs, scenario
from ..run import session


class HilError(RuntimeError):
    """A session that cannot start, or a call it cannot take; the message names the fix."""


NODES = ("host", "m4")
TRANSPORTS = ("socketcan", "inprocess")


def _opt(default, doc: str, factory=None):
    """A field with its one line of reference (docs/writing-tests.md)."""
    if factory is not None:
        return field(default_factory=factory, metadata={"doc": doc})
    return field(default=default, metadata={"doc": doc})


@dataclass
class SessionOptions:
    """A session's options; None keeps the scenario's (or the command line's) value."""
    scenario: str = _opt("stand", "a name in scenarios/ (stand, walk, push20, ...) or a scenario file's path")
    duration_s: float | None = _opt(None, "simulated seconds the session runs")
    push_n: float | None = _opt(None, "the push's force at the base CoM, N (negative: a pull)")
    push_start_s: float | None = _opt(None, "when the push starts, s")
    push_duration_s: float | None = _opt(None, "how long it lasts, s")
    comp: bool | None = _opt(None, "the paper's ZMP compensator on or off")
    mode: str | None = _opt(None, "stand or walk")
    balance: str | None = _opt(None, "the base's balance law: paper or dcm")
    stepping: bool | None = _opt(None, "capture-point stepping on or off")
    modulation: bool | None = _opt(None, "impedance modulation at touchdown on or off")
    steps: int | None = _opt(None, "the steps of the walk")
    foot: str | None = _opt(None, "paper (heel at the ankle) or centred")
    autostart: bool | None = _opt(None, "False: the node stays in STANDBY until a FW_CMD says STAND")
    node_params: dict = _opt(None, "the node's parameters by name, as `biped-fw --list-params` lists them",
                             factory=dict)
    plant_params: dict = _opt(None, "the plant's parameters by name, as `biped-sim --list-params` lists them",
                              factory=dict)
    faults: object = _opt(None, "a fault plan: a file (docs/faults.md) or a faults.FaultPlan")
    key: object = _opt(False, "True: a fresh key for authenticated frames; a path: that key file; "
                       "False: the node takes no FW_CMD")
    fb_timeout_ms: int | None = _opt(None, "how long the node waits for a cycle's feedback in lockstep, ms")
    node: str | None = _opt(None, "host or m4 (default: --biped-node)")
    transport: str | None = _opt(None, "socketcan or inprocess (default: --biped-transport)")
    iface: str | None = _opt(None, "the CAN FD interface (default: --biped-iface)")

    @classmethod
    def of(cls, kwargs: dict) -> "SessionOptions":
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise HilError(f"unknown session option {', '.join(unknown)}; the options: {', '.join(sorted(known))}")
        return cls(**kwargs)

    def with_defaults(self, node: str, transport: str, iface: str) -> "SessionOptions":
        out = SessionOptions(**{f.name: getattr(self, f.name) for f in fields(self)})
        out.node, out.transport, out.iface = self.node or node, self.transport or transport, self.iface or iface
        if out.node not in NODES:
            raise HilError(f"node={out.node!r}: the node is one of {', '.join(NODES)}")
        if out.transport not in TRANSPORTS:
            raise HilError(f"transport={out.transport!r}: the transport is one of {', '.join(TRANSPORTS)}")
        if out.node == "m4" and out.transport != "socketcan":
            raise HilError("node='m4' runs over SocketCAN: the in-process runner links the host node")
        return out

    def _scenario(self) -> scenario.Scenario:
        sc = scenario.load(self.scenario)
        for name, value in self.plant_params.items():
            sc.override(f"{name}={value}")
        for name, value in self.node_params.items():
            sc.override_set(f"{name}={value}")
        sc.override_controller(mode=self.mode, modulation=self.modulation,
                               steps=None if self.steps is None else str(self.steps),
                               balance=self.balance, stepping=self.stepping)
        sc.override_foot(self.foot)
        if self.autostart is not None:
            sc.autostart = self.autostart
        return sc

    def _key(self, out: Path) -> Path | None:
        if self.key is False or self.key is None:
            return None
        if self.key is True:
            path = out / "key"
            path.unlink(missing_ok=True)
            secoc.keygen(path)
            return path
        secoc.load_key(Path(self.key))        # refused as the node would refuse it
        return Path(self.key)

    def request(self, out: Path) -> session.Request:
        """The harness's request, checked as `biped-hil run` checks it; a
        refusal is a HilError of one line."""
        try:
            sc = self._scenario()
            plan = self.faults
            if plan is not None and not isinstance(plan, faults_mod.FaultPlan):
                plan = faults_mod.load(Path(plan))
            out.mkdir(parents=True, exist_ok=True)
            req = session.Request(scenario=sc, out=out, transport=self.transport, iface=self.iface,
                                  duration_s=self.duration_s, push_n=self.push_n, push_start_s=self.push_start_s,
                                  push_duration_s=self.push_duration_s, comp=self.comp, quiet=True,
                                  node=self.node, faults=plan, key=self._key(out), fb_timeout_ms=self.fb_timeout_ms)
            session.check_request(req)
            session.check_node_options(sc, req.duration if self.transport == "socketcan" else None)
        except (scenario.ScenarioError, faults_mod.FaultError, secoc.KeyFileError, programs.ProgramError,
                session.SessionError) as e:
            raise HilError(str(e)) from None
        return req
