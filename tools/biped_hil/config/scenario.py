"""Scenario files: small, versioned TOML (docs/scenarios.md).

The plant's parameters, their units and ranges come from the plant itself
(`biped-sim --list-params`), so the file format can never drift from what
the binaries accept. Every key is checked here: anything unknown, of the
wrong type or out of range is an error that names the key and the file.
"""
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from . import foot as foot_mod
from .faults import SENSOR_PARAMS, FaultError, FaultPlan, from_table as faults_from_table
from ..paths import SCENARIOS
from .programs import node_params, plant_options, plant_params

FORMAT = 1

# Sections that only group plant parameters (names as in --list-params).
PLANT_SECTIONS = {
    "model": ["base_mass_kg", "thigh_mass_kg", "thigh_len_m", "shank_mass_kg", "shank_len_m", "foot_mass_kg",
              "ankle_height_m", "base_height_m", "base_length_m", "gravity_m_s2",
              "joint_limits"],
    "pad": ["pad_thickness_m", "pad_k0_n_per_m", "pad_alpha_s_per_m", "pad_kh_n_per_m", "pad_bh_ns_per_m",
            "friction_mu", "contact_points"],
    "initial": ["base_x0_m", "base_z0_m", "base_pitch0_rad", "q0_hip_l_rad", "q0_knee_l_rad", "q0_ankle_l_rad",
                "q0_hip_r_rad", "q0_knee_r_rad", "q0_ankle_r_rad", "start_on_ground", "hang_base"],
    "disturbance": ["push_body"],
    "sensors": SENSOR_PARAMS,
}

# Sections of the session itself: key -> (type, min, max)
_SESSION_SCHEMA = {
    # The session's length, sub-steps and push take the plant's options' ranges (PLANT_OPTIONS).
    "session": {"duration_s": (float, None, None), "compensation": (bool, None, None),
                "substeps": (int, None, None)},
    "push": {"force_n": (float, None, None), "start_s": (float, None, None), "duration_s": (float, None, None)},
    # The controller's and the gait's numbers take their rows' ranges (NODE_ROWS).
    "controller": {"autostart": (bool, None, None), "mode": (str, None, None), "modulation": (bool, None, None),
                   "steps": (int, None, None), "hold_at_s": (float, None, None), "balance": (str, None, None),
                   "stepping": (bool, None, None), "base_omega_x": (float, None, None),
                   "comp_lift": (str, None, None), "comp_gain": (float, None, None),
                   "comp_brake_m_s2": (float, None, None), "comp_hold_s": (float, None, None)},
    "gait": {"step_length_m": (float, None, None), "single_support_s": (float, None, None),
             "double_support_s": (float, None, None), "base_height_m": (float, None, None)},
}
# A controller or gait key -> the node's row it sets, whose range it takes
# (build/biped-fw --list-params; docs/node.md, "Parameters by name").
NODE_ROWS = {"steps": "gait.n_steps", "hold_at_s": "fw_app.hold_at_s", "base_omega_x": "walk_ctrl.base_omega_rad_s.x",
             "comp_gain": "zmp_comp.k_gain", "comp_brake_m_s2": "zmp_comp.brake_m_s2", "comp_hold_s": "zmp_comp.hold_s",
             "step_length_m": "gait.step_len_m", "single_support_s": "gait.t_ss_s", "double_support_s": "gait.t_ds_s",
             "base_height_m": "gait.base_z_m"}
# Each gait key and the controller option that carries it.
GAIT_OPTIONS = {"step_length_m": "--step-length", "single_support_s": "--single-support",
                "double_support_s": "--double-support", "base_height_m": "--base-height"}
# The base impedance and the compensator's setting: controller key -> option.
TUNING_OPTIONS = {"base_omega_x": "--base-omega-x", "comp_gain": "--comp-gain",
                  "comp_brake_m_s2": "--comp-brake", "comp_hold_s": "--comp-hold"}
# How the compensator spends its lift (firmware/core/zmp_comp.h, ZC_LIFT_*).
COMP_LIFTS = ("paper", "planned")
CONTROLLER_MODES = ("stand", "walk")
# How the walking controller balances the base in x: the paper's impedance,
# or the capture point's CoP law (beyond the paper; docs/balance.md).
BALANCE_MODES = ("paper", "dcm")


# Keys of the file that are the plant session's own options: their ranges
# are the plant's (biped-sim --list-options), never copied here.
PLANT_OPTIONS = {("session", "duration_s"): "--duration", ("session", "substeps"): "--substeps",
                 ("push", "force_n"): "--push", ("push", "start_s"): "--push-start",
                 ("push", "duration_s"): "--push-duration"}


def session_key(section: str, key: str) -> tuple:
    """A session key's (type, min, max), the plant's own range where the key is one of its options."""
    typ, lo, hi = _SESSION_SCHEMA[section][key]
    option = PLANT_OPTIONS.get((section, key))
    if option is not None:
        lo, hi = plant_options()[option]["min"], plant_options()[option]["max"]
    return typ, lo, hi


class ScenarioError(ValueError):
    pass


@dataclass
class Push:
    force_n: float = 0.0
    start_s: float = 1.8
    duration_s: float = 0.2


@dataclass
class Scenario:
    name: str
    path: Path
    duration_s: float = 10.0
    compensation: bool = True
    substeps: int | None = None  # None: the plant's own default (docs/plant.md)
    autostart: bool = True
    mode: str = "stand"          # the controller's start: stand or walk
    modulation: bool = True      # impedance modulation at touchdown
    steps: int | None = None     # the gait's step count (None: the firmware's default)
    hold_at_s: float | None = None
    balance: str = "paper"       # paper or dcm
    stepping: bool = False       # capture-point stepping (beyond the paper)
    # [gait]: None leaves the controller's default.
    step_length_m: float | None = None
    single_support_s: float | None = None
    double_support_s: float | None = None
    base_height_m: float | None = None
    # The base impedance in x and the compensator's setting (None: the node's default).
    base_omega_x: float | None = None
    comp_lift: str | None = None
    comp_gain: float | None = None
    comp_brake_m_s2: float | None = None
    comp_hold_s: float | None = None
    push: Push = field(default_factory=Push)
    params: dict = field(default_factory=dict)   # plant parameter -> value
    sets: dict = field(default_factory=dict)     # [controller.set]: the node's row by name -> value
    faults: FaultPlan | None = None       # [faults]: injected between node and plant (docs/faults.md)
    # [robot]: the foot, handed to the plant and the node alike (foot.py)
    foot: foot_mod.Foot = field(default_factory=lambda: foot_mod.FEET[foot_mod.DEFAULT])

    def override(self, assignment: str) -> None:
        """A command-line `--param NAME=VALUE`, checked like a file's key."""
        name, sep, value = assignment.partition("=")
        if name in foot_mod.SOLE_PARAMS:
            raise ScenarioError(f"--param {assignment}: the sole is the foot's, set with --foot or a "
                                f"scenario's [robot] section (docs/scenarios.md)")
        if not sep or name not in plant_params():
            raise ScenarioError(f"--param {assignment}: unknown parameter (NAME=VALUE, "
                                f"names from build/biped-sim --list-params)")
        section = next((s for s, keys in PLANT_SECTIONS.items() if name in keys), "param")
        try:
            parsed = float(value)
        except ValueError:
            raise ScenarioError(f"--param {assignment}: needs a number") from None
        spec = plant_params()[name]
        if spec["unit"] == "0/1" or spec["integer"]:
            parsed = int(parsed) if parsed == int(parsed) else parsed
        self.params[name] = _plant_value(Path("--param"), section, name,
                                         bool(parsed) if spec["unit"] == "0/1" else parsed)

    def override_controller(self, mode: str | None = None, modulation: bool | None = None,
                            steps: str | None = None, balance: str | None = None,
                            stepping: bool | None = None) -> None:
        """Command-line controller options, checked as a file's keys are (None: keep the scenario's)."""
        where = Path("the command line")
        if mode is not None:
            if mode not in CONTROLLER_MODES:
                raise ScenarioError(f"--mode must be one of {', '.join(CONTROLLER_MODES)}, got {mode!r}")
            self.mode = mode
        if modulation is not None:
            self.modulation = modulation
        if balance is not None:
            if balance not in BALANCE_MODES:
                raise ScenarioError(f"--balance must be one of {', '.join(BALANCE_MODES)}, got {balance!r}")
            self.balance = balance
        if stepping is not None:
            self.stepping = stepping
        if steps is not None:
            row = node_params()[NODE_ROWS["steps"]]
            try:
                n = int(steps)
            except ValueError:
                raise ScenarioError(f"--steps ({NODE_ROWS['steps']}) needs an integer {row['min']:g}..{row['max']:g}, "
                                    f"got {steps!r}") from None
            _range(where, "--steps", n, row["min"], row["max"])
            self.steps = n

    def override_set(self, assignment: str) -> None:
        """A command-line `--set NAME=VALUE`: a node's row by name, checked as [controller.set] is."""
        name, sep, value = assignment.partition("=")
        if not sep:
            raise ScenarioError(f"--set {assignment}: needs NAME=VALUE (names from build/biped-fw --list-params)")
        try:
            parsed = float(value)
        except ValueError:
            parsed = math.nan
        if not math.isfinite(parsed):
            raise ScenarioError(f"--set {assignment}: needs a finite number")
        self.sets[name] = _node_value(Path("--set"), name, int(parsed) if parsed == int(parsed) else parsed)

    def override_foot(self, name: str | None) -> None:
        """`--foot NAME` over the scenario's [robot] section (None: keep it)."""
        if name is not None:
            try:
                self.foot = foot_mod.named(name)
            except ValueError as e:
                raise ScenarioError(str(e)) from None

    def controller_args(self, compensation: bool | None = None) -> list[str]:
        """The controller options (firmware/app/fw_options.c), for biped-fw and biped-inproc alike;
        compensation: --comp on|off, before the rows set by name, which come last."""
        out = ["--mode", self.mode, "--modulation", "on" if self.modulation else "off"]
        if self.balance != "paper":
            out += ["--balance", self.balance]
        if self.stepping:
            out += ["--stepping", "on"]
        if self.steps is not None:
            out += ["--steps", str(self.steps)]
        if self.hold_at_s is not None:
            out += ["--hold-at", repr(self.hold_at_s)]
        out += self.gait_args() + self.tuning_args()
        if compensation is not None:
            out += ["--comp", "on" if compensation else "off"]
        return out + self.set_args()   # last: a row set by name wins over a key

    def gait_args(self) -> list[str]:
        """The gait's options ([gait]) the scenario gives."""
        out = []
        for key, option in GAIT_OPTIONS.items():
            if getattr(self, key) is not None:
                out += [option, repr(getattr(self, key))]
        return out

    def set_args(self) -> list[str]:
        """The node's rows the scenario sets by name ([controller.set], --set)."""
        return [arg for name, value in self.sets.items() for arg in ("--set", f"{name}={value!r}")]

    def robot_args(self) -> list[str]:
        """Everything of this scenario's robot and its controller setting a
        study that runs its own sessions adds (sweep --foot paper): its gait,
        foot, base impedance and compensator, and its rows set by name."""
        return self.gait_args() + self.tuning_args() + self.set_args()

    def tuning_args(self) -> list[str]:
        """The node's options for the robot's foot, its base impedance and its
        compensator: what a study of this scenario's robot (sweep --foot) adds."""
        out = self.foot.node_args()
        for key, option in TUNING_OPTIONS.items():
            if getattr(self, key) is not None:
                out += [option, repr(getattr(self, key))]
        if self.comp_lift is not None:
            out += ["--comp-lift", self.comp_lift]
        return out

    def plant_args(self) -> list[str]:
        out = []
        sole = {} if self.foot == foot_mod.FEET[foot_mod.DEFAULT] else self.foot.plant_params()
        for name, value in {**self.params, **sole}.items():
            out += ["--param", f"{name}={value!r}"]
        return out


def _node_value(path: Path, name: str, value):
    """A value for the node's row `name`, checked against the row."""
    spec = node_params().get(name)
    where = f"controller.set.{name}"
    if spec is None:
        raise ScenarioError(f"{path}: '{where}': no such parameter (names from build/biped-fw --list-params)")
    if not spec["settable"]:
        raise ScenarioError(f"{path}: '{where}': derived by the node, not set by name")
    value = _typed(path, where, value, int if spec["integer"] else float)
    _range(path, where, value, spec["min"], spec["max"])
    return value


def _flatten(table: dict, prefix: str = "") -> dict:
    """TOML's dotted keys (zmp_comp.k_gain = 3 is {'zmp_comp': {'k_gain': 3}}) back to names."""
    out = {}
    for key, value in table.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def available() -> list[str]:
    return sorted(p.stem for p in SCENARIOS.glob("*.toml"))


def _typed(path: Path, where: str, value, typ):
    if typ is float and isinstance(value, int) and not isinstance(value, bool):
        value = float(value)
    if typ is int and isinstance(value, bool):
        raise ScenarioError(f"{path}: '{where}' must be int, got {value!r}")
    if not isinstance(value, typ):
        raise ScenarioError(f"{path}: '{where}' must be {typ.__name__}, got {value!r}")
    return value


def _range(path: Path, where: str, value, lo, hi):
    if lo is not None and not (lo <= value <= hi):
        raise ScenarioError(f"{path}: '{where}' = {value} is outside [{lo}, {hi}]")


def _plant_value(path: Path, section: str, key: str, value):
    where = f"{section}.{key}"
    spec = plant_params()[key]
    if spec["unit"] == "0/1":
        value = int(_typed(path, where, value, bool))
    elif spec["integer"]:
        value = _typed(path, where, value, int)
    else:
        value = _typed(path, where, value, float)
    _range(path, where, value, spec["min"], spec["max"])
    return value


def load(name_or_path: str) -> Scenario:
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = SCENARIOS / f"{name_or_path}.toml"
    if not path.is_file():
        raise ScenarioError(f"no scenario '{name_or_path}' ({path} not found); "
                            f"available: {', '.join(available())}")
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{path}: not valid TOML: {e}") from e
    if data.get("format") != FORMAT:
        raise ScenarioError(f"{path}: 'format = {FORMAT}' is required")
    sc = Scenario(name=path.stem, path=path)
    for section, body in data.items():
        if section == "format":
            continue
        if section == "faults":
            try:
                sc.faults = faults_from_table(path, body)
            except FaultError as e:
                raise ScenarioError(str(e)) from None
            continue
        if not isinstance(body, dict):
            raise ScenarioError(f"{path}: unknown key '{section}'")
        if section == "robot":
            try:
                sc.foot = foot_mod.from_table(str(path), body)
            except ValueError as e:
                raise ScenarioError(str(e)) from None
        elif section in PLANT_SECTIONS:
            for key, value in body.items():
                if key not in PLANT_SECTIONS[section]:
                    raise ScenarioError(f"{path}: unknown key '{section}.{key}'")
                sc.params[key] = _plant_value(path, section, key, value)
        elif section in _SESSION_SCHEMA:
            for key, value in body.items():
                if section == "controller" and key == "set" and isinstance(value, dict):
                    sc.sets = {name: _node_value(path, name, v) for name, v in _flatten(value).items()}
                    continue
                if key not in _SESSION_SCHEMA[section]:
                    raise ScenarioError(f"{path}: unknown key '{section}.{key}'")
                typ, lo, hi = session_key(section, key)
                value = _typed(path, f"{section}.{key}", value, typ)
                if key in NODE_ROWS:
                    lo, hi = node_params()[NODE_ROWS[key]]["min"], node_params()[NODE_ROWS[key]]["max"]
                _range(path, f"{section}.{key}", value, lo, hi)
                if key == "mode" and value not in CONTROLLER_MODES:
                    raise ScenarioError(f"{path}: 'controller.mode' must be one of {', '.join(CONTROLLER_MODES)}, "
                                        f"got {value!r}")
                if key == "comp_lift" and value not in COMP_LIFTS:
                    raise ScenarioError(f"{path}: 'controller.comp_lift' must be one of {', '.join(COMP_LIFTS)}, "
                                        f"got {value!r}")
                if key == "balance" and value not in BALANCE_MODES:
                    raise ScenarioError(f"{path}: 'controller.balance' must be one of {', '.join(BALANCE_MODES)}, "
                                        f"got {value!r}")
                setattr(sc.push if section == "push" else sc, key, value)
        else:
            raise ScenarioError(f"{path}: unknown section '[{section}]'")
    return sc
