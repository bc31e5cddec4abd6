"""Fault files: the `[faults]` section of a scenario or of a file of its own
(`biped-hil run --faults FILE.toml`), turned into the fault layer's rules
(tools/hil/fault_layer.h, docs/faults.md). The same rules go to the
gateway on the live bus and to the in-process runner, so a plan gives the
same faults, frame for frame, on either.

    [faults]
    seed = 7
    [[faults.frames]]            # any number; the first that names a frame's ID takes it
    ids = ["feedback"]           # DBC names, IDs (0x181 or 385), "feedback", "commands" or "*"
    drop = 0.01                  # probabilities per frame, 0..1
    flip = 0.0                   # one random bit of the payload inverted
    dup = 0.0
    delay = 0.0                  # held for delay_cycles SYNCs
    delay_cycles = 1
    reorder = 0.0                # out behind the next frame of its direction
    from_s = 0.0                 # active from_s <= t < to_s
    to_s = 1e5
    [[faults.flood]]             # a rogue node towards the controller, at every SYNC
    per_cycle = 20
    kind = "junk"                # junk: random 8 bytes under `id`; replay: the last frame of `id` again
    id = 0x000
    [faults.sensors]             # the devices' own faults, played by the plant (its parameters)
    noise_enc_rad = 1e-3         # any key of SENSOR_PARAMS, in the plant's units and ranges
    sensor_delay_cycles = 1      # what SYNC(k) reports was measured k - 1
"""
import tomllib
from dataclasses import dataclass, field
from pathlib import Path


# The fault layer's own limits (fault_layer.h), checked here first so that
# a file's error names its key.
MAX_RULES = 16
MAX_IDS = 12
MAX_FLOOD = 200
MAX_DELAY = 1000
GROUPS = {"feedback": ["LEG_FB_L", "LEG_FB_R", "FOOT_FT_L", "FOOT_FT_R", "IMU_DATA"],
          "commands": ["LEG_CMD_L", "LEG_CMD_R"]}
_PROB_KEYS = ("drop", "flip", "dup", "delay", "reorder")
_FRAME_KEYS = {"ids", *_PROB_KEYS, "delay_cycles", "from_s", "to_s"}
_FLOOD_KEYS = {"per_cycle", "kind", "id", "from_s", "to_s"}
# The plant's parameters of its sensors: noise, bias and latency (biped-sim
# --list-params), a scenario's [sensors] and a fault plan's [faults.sensors].
SENSOR_PARAMS = ["noise_seed", "noise_enc_rad", "bias_enc_rad", "noise_vel_rad_s", "noise_torque_nm",
                 "noise_ft_force_n", "bias_ft_fz_n", "noise_ft_moment_nm", "noise_imu_pitch_rad",
                 "bias_imu_pitch_rad", "noise_imu_rate_rad_s", "bias_imu_rate_rad_s", "noise_imu_acc_m_s2",
                 "sensor_delay_cycles"]


class FaultError(ValueError):
    pass


@dataclass
class FaultPlan:
    seed: int = 1
    rules: list[str] = field(default_factory=list)   # the fault layer's rule texts
    sensors: dict = field(default_factory=dict)      # plant parameter -> value: the sensors' faults

    @property
    def on_bus(self) -> bool:
        """Faults between the node and the plant: the gateway's to play."""
        return bool(self.rules)

    def args(self) -> list[str]:
        """The options biped-inproc and biped-gateway take alike (none
        without a rule: the plan is the sensors' alone)."""
        out = ["--fault-seed", str(self.seed)] if self.on_bus else []
        for r in self.rules:
            out += ["--fault", r]
        return out

    def plant_args(self) -> list[str]:
        """The sensors' faults as the plant's parameters, over the scenario's."""
        return [a for name, value in self.sensors.items() for a in ("--param", f"{name}={value!r}")]


def _frame_id(where: str, value) -> int:
    if isinstance(value, bool):
        raise FaultError(f"{where}: {value!r} is no frame")
    if isinstance(value, int):
        if not 0 <= value <= 0x7FF:
            raise FaultError(f"{where}: {value:#x} is no 11-bit CAN ID")
        return value
    if isinstance(value, str):
        try:
            from ..bus import protocol
            return protocol.database().get_message_by_name(value).frame_id
        except KeyError:
            pass
        try:
            return _frame_id(where, int(value, 0))
        except ValueError:
            pass
    from ..bus import protocol
    names = ", ".join(m.name for m in protocol.database().messages)
    raise FaultError(f"{where}: {value!r} is no frame (a DBC name: {names}; an ID; or a group: "
                     f"{', '.join(GROUPS)}, *)")


def _ids(where: str, value) -> str:
    if not isinstance(value, list) or not value:
        raise FaultError(f"{where}: 'ids' needs a non-empty list")
    if value == ["*"]:
        return "*"
    ids: list[int] = []
    for v in value:
        for name in GROUPS.get(v, [v]) if isinstance(v, str) else [v]:
            fid = _frame_id(where, name)
            if fid not in ids:
                ids.append(fid)
    if len(ids) > MAX_IDS:
        raise FaultError(f"{where}: at most {MAX_IDS} IDs per rule")
    return "+".join(f"0x{i:03X}" for i in ids)


def rule_ids(names: list) -> str:
    """Frame names, IDs or groups as a rule's ID list ("0x181+0x182")."""
    return _ids("rule_ids", names)


def _number(where: str, key: str, value, lo: float, hi: float, integer: bool = False):
    ok_type = isinstance(value, int) if integer else isinstance(value, (int, float))
    if isinstance(value, bool) or not ok_type or not lo <= value <= hi:
        kind = "an integer" if integer else "a number"
        raise FaultError(f"{where}: '{key}' needs {kind} {lo:g}..{hi:g}, got {value!r}")
    return value


def _window(where: str, body: dict) -> list[str]:
    """from_s/to_s as the layer's cycles: checked as cycles, since a window
    shorter than one cycle rounds to none."""
    from ..bus.protocol import CYCLE_S
    out = []
    lo = round(_number(where, "from_s", body.get("from_s", 0.0), 0.0, 1e5) / CYCLE_S)
    hi = round(_number(where, "to_s", body.get("to_s", 1e6), 0.0, 1e6) / CYCLE_S)
    if hi <= lo:
        raise FaultError(f"{where}: 'to_s' must be at least one cycle ({CYCLE_S * 1e3:g} ms) after 'from_s'")
    if "from_s" in body:
        out.append(f"from={lo}")
    if "to_s" in body:
        out.append(f"to={hi}")
    return out


def _frame_rule(where: str, body: dict) -> str:
    unknown = set(body) - _FRAME_KEYS
    if unknown:
        raise FaultError(f"{where}: unknown key '{sorted(unknown)[0]}' (keys: {', '.join(sorted(_FRAME_KEYS))})")
    if "ids" not in body:
        raise FaultError(f"{where}: 'ids' is required")
    from ..bus import protocol
    sync = protocol.database().get_message_by_name("SYNC").frame_id
    if f"0x{sync:03X}" in _ids(where, body["ids"]).split("+") and any(body.get(k) for k in ("dup", "delay", "reorder")):
        raise FaultError(f"{where}: SYNC can be dropped or flipped, not duplicated, delayed or reordered "
                         "(the plant would answer out of the lockstep's order)")
    keys = [f"{k}={_number(where, k, body[k], 0.0, 1.0)!r}" for k in _PROB_KEYS if k in body]
    if not keys:
        # It would take its frames from the rules after it and fault none.
        raise FaultError(f"{where}: a rule with no fault (set one of {', '.join(_PROB_KEYS)})")
    if "delay_cycles" in body:
        keys.append(f"delay_cycles={_number(where, 'delay_cycles', body['delay_cycles'], 1, MAX_DELAY, True)}")
    keys += _window(where, body)
    return f"{_ids(where, body['ids'])}:{','.join(keys)}"


def _flood_rule(where: str, body: dict) -> str:
    unknown = set(body) - _FLOOD_KEYS
    if unknown:
        raise FaultError(f"{where}: unknown key '{sorted(unknown)[0]}' (keys: {', '.join(sorted(_FLOOD_KEYS))})")
    n = _number(where, "per_cycle", body.get("per_cycle"), 1, MAX_FLOOD, True)
    kind = body.get("kind", "junk")
    if kind not in ("junk", "replay"):
        raise FaultError(f"{where}: 'kind' must be junk or replay, got {kind!r}")
    if kind == "replay" and "id" not in body:
        raise FaultError(f"{where}: a replay flood needs 'id', the frame it repeats")
    fid = _frame_id(where, body.get("id", 0))
    return ",".join([f"flood:n={n}", f"kind={kind}", f"id=0x{fid:03X}", *_window(where, body)])


def from_table(path: Path, table) -> FaultPlan:
    """A `[faults]` table, checked key by key."""
    where = f"{path}: [faults]"
    if not isinstance(table, dict):
        raise FaultError(f"{where} must be a table")
    unknown = set(table) - {"seed", "frames", "flood", "sensors"}
    if unknown:
        raise FaultError(f"{where}: unknown key '{sorted(unknown)[0]}' (keys: seed, frames, flood, sensors)")
    plan = FaultPlan(seed=_number(where, "seed", table.get("seed", 1), 0, 2 ** 63 - 1, True))
    for kind, make in (("frames", _frame_rule), ("flood", _flood_rule)):
        items = table.get(kind, [])
        if not isinstance(items, list) or not all(isinstance(b, dict) for b in items):
            raise FaultError(f"{where}: '{kind}' must be an array of tables ([[faults.{kind}]])")
        plan.rules += [make(f"{path}: [[faults.{kind}]] #{i + 1}", b) for i, b in enumerate(items)]
    if len(plan.rules) > MAX_RULES:
        raise FaultError(f"{where}: at most {MAX_RULES} rules")
    plan.sensors = _sensors(f"{path}: [faults.sensors]", table.get("sensors", {}))
    if not plan.rules and not plan.sensors:
        raise FaultError(f"{where}: no rule ([[faults.frames]], [[faults.flood]] or [faults.sensors])")
    return plan


def _sensors(where: str, body) -> dict:
    """[faults.sensors]: plant parameters of the sensors, each in the plant's range."""
    from .programs import plant_params
    if not isinstance(body, dict):
        raise FaultError(f"{where} must be a table")
    out = {}
    for key, value in body.items():
        if key not in SENSOR_PARAMS:
            raise FaultError(f"{where}: unknown key '{key}' (keys: {', '.join(SENSOR_PARAMS)})")
        spec = plant_params()[key]
        out[key] = _number(where, key, value, spec["min"], spec["max"], spec["integer"])
    return out


def load(path: Path) -> FaultPlan:
    """A file whose `[faults]` section is the plan (a scenario file will do)."""
    if not path.is_file():
        raise FaultError(f"no fault file {path}")
    try:
        data = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise FaultError(f"{path}: not valid TOML: {e}") from e
    if "faults" not in data:
        raise FaultError(f"{path}: no [faults] section")
    return from_table(path, data["faults"])
