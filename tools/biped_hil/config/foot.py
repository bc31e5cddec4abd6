"""The foot as one setting of the robot (docs/model.md, "The foot").

A foot is the sole behind and ahead of the ankle and x_zmp,b, the ZMP
band's front edge ahead of the ankle; the band is the compensator's
band_m wide behind it (the node's row, band_m()).
The harness hands the same foot to the plant (its sole) and to the node
(its model, its ZMP sensing and its compensator), so both read it from one
place: `biped-hil run --foot NAME` or a scenario's `[robot]` section. The
node holds the rule a foot must keep (firmware/app/fw_options.c); the
harness asks it with `biped-fw --check` before it starts anything.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

SOLE_PARAMS = ("sole_heel_m", "sole_toe_m")   # the plant's parameters a foot sets


def band_m() -> float:
    """The paper's safety band, "set to 7cm": the node's zmp_comp.band_m."""
    from .programs import node_params
    return node_params()["zmp_comp.band_m"]["default"]


@dataclass(frozen=True)
class Foot:
    name: str
    heel_m: float        # sole behind the ankle
    toe_m: float         # sole ahead of the ankle
    boundary_m: float    # x_zmp,b ahead of the ankle

    @property
    def rear_m(self) -> float:
        """The band's rear edge, relative to the ankle."""
        return self.boundary_m - band_m()

    def as_dict(self) -> dict:
        return asdict(self)

    def plant_params(self) -> dict:
        return dict(zip(SOLE_PARAMS, (self.heel_m, self.toe_m)))

    def node_args(self) -> list[str]:
        """The node's options for this foot; none for the node's own default,
        the centred foot (its table, firmware/app/fw_app.h)."""
        if self == FEET[DEFAULT]:
            return []
        return ["--foot-heel", repr(self.heel_m), "--foot-toe", repr(self.toe_m),
                "--foot-boundary", repr(self.boundary_m)]


# centred: the ankle over the middle of the 10 cm sole, the band +-3.5 cm
# around it. paper: link 3's 0.1 m runs forward from the ankle at the heel,
# x_zmp,b 7 cm ahead of it (3 cm behind the tip).
FEET = {
    "centred": Foot("centred", 0.05, 0.05, 0.035),
    "paper": Foot("paper", 0.0, 0.10, 0.07),
}
DEFAULT = "centred"
KEYS = ("heel_m", "toe_m", "boundary_m")


def named(name: str) -> Foot:
    if name not in FEET:
        raise ValueError(f"--foot must be one of {', '.join(FEET)}, got {name!r}")
    return FEET[name]


def from_table(where: str, body: dict) -> Foot:
    """A scenario's [robot] section: `foot = NAME`, and any of KEYS over it."""
    base = FEET[DEFAULT]
    values = {}
    for key, value in body.items():
        if key == "foot":
            if not isinstance(value, str) or value not in FEET:
                raise ValueError(f"{where}: 'robot.foot' must be one of {', '.join(FEET)}, got {value!r}")
            base = FEET[value]
        elif key in KEYS:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{where}: 'robot.{key}' must be a number of metres, got {value!r}")
            values[key] = float(value)
        else:
            raise ValueError(f"{where}: unknown key 'robot.{key}' (foot, {', '.join(KEYS)})")
    if not values:
        return base
    merged = {**base.as_dict(), **values, "name": "custom"}
    return Foot(**merged)


def of_session(out: Path) -> Foot:
    """The foot a recorded session ran on: summary.json's, else the plant's
    sole with the centred band (sessions recorded before the foot was a setting)."""
    summary = out / "summary.json"
    if summary.exists():
        s = json.loads(summary.read_text())
        if s.get("foot"):
            return Foot(**s["foot"])
    g = json.loads((out / "plant.json").read_text())["geometry"]
    for f in FEET.values():
        if (f.heel_m, f.toe_m) == (g["sole_heel_m"], g["sole_toe_m"]):
            return f
    return Foot("custom", g["sole_heel_m"], g["sole_toe_m"], FEET[DEFAULT].boundary_m)
