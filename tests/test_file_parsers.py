"""The scenario and fault-file parsers under generated input (Hypothesis):
whatever a file holds, loading it gives a scenario or a fault plan, or the
parser's own one-line error naming the file, never another exception; and
every rule a fault file becomes is one the fault layer's C parser takes.
The C side of these parsers is fuzzed by tools/fuzz/fuzz_parse.c."""
import ctypes
import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from biped_hil.config import faults, scenario
from biped_hil.config.faults import GROUPS
from biped_hil.config.scenario import PLANT_SECTIONS, _SESSION_SCHEMA
from bindings import fwapp

EXAMPLES = 1000
SETTINGS = settings(max_examples=EXAMPLES, derandomize=True, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

SECTIONS = {**{s: keys for s, keys in PLANT_SECTIONS.items()}, **{s: list(k) for s, k in _SESSION_SCHEMA.items()}}
FRAME_KEYS = ["ids", "drop", "flip", "dup", "delay", "delay_cycles", "reorder", "from_s", "to_s"]
FLOOD_KEYS = ["per_cycle", "kind", "id", "from_s", "to_s"]

scalars = st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=False, allow_infinity=False, width=32),
                    st.booleans(), st.sampled_from(["walk", "stand", "paper", "dcm", "junk", "replay", "feedback",
                                                    "LEG_FB_L", "*", "0x181", "", "x"]),
                    st.text(max_size=8))
values = st.one_of(scalars, st.lists(scalars, max_size=4))


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    # A JSON string is a TOML basic string: the same escapes.
    return json.dumps(v)


def table(keys):
    return st.dictionaries(st.one_of(st.sampled_from(keys), st.from_regex(r"[a-z_]{1,8}", fullmatch=True)),
                           values, max_size=6)


@st.composite
def documents(draw):
    lines = [] if draw(st.booleans()) and draw(st.booleans()) else [f"format = {draw(st.sampled_from([1, 1, 2]))}"]
    for name in draw(st.lists(st.sampled_from([*SECTIONS, "nonsense"]), max_size=4, unique=True)):
        lines.append(f"[{name}]")
        lines += [f"{k} = {toml_value(v)}" for k, v in draw(table(SECTIONS.get(name, ["a"]))).items()]
    if draw(st.booleans()):
        lines.append("[faults]")
        if draw(st.booleans()):
            lines.append(f"seed = {toml_value(draw(scalars))}")
        for kind, keys in (("frames", FRAME_KEYS), ("flood", FLOOD_KEYS)):
            for body in draw(st.lists(table(keys), max_size=3)):
                if kind == "frames" and draw(st.booleans()):
                    body["ids"] = draw(st.lists(st.sampled_from([*GROUPS, "LEG_FB_L", "IMU_DATA", "0x181", 385,
                                                                  "*", "nope"]), min_size=0, max_size=4))
                lines.append(f"[[faults.{kind}]]")
                lines += [f"{k} = {toml_value(v)}" for k, v in body.items()]
    return "\n".join(lines) + "\n"


def c_accepts(rule: str) -> bool:
    err = ctypes.create_string_buffer(200)
    return fwapp.lib().shim_fault_rule(rule.encode(), err, 200) == 0


@SETTINGS
@given(text=st.one_of(documents(), st.text(max_size=200)))
def test_any_scenario_file_loads_or_names_its_error(tmp_path_factory, built, text):
    path = tmp_path_factory.mktemp("sc") / "gen.toml"
    path.write_text(text)
    try:
        sc = scenario.load(str(path))
    except scenario.ScenarioError as e:
        assert str(path) in str(e) and "\n" not in str(e).strip()
        return
    assert sc.name == "gen"
    sc.controller_args() and sc.plant_args()
    for rule in sc.faults.rules if sc.faults else []:
        assert c_accepts(rule), rule


@SETTINGS
@given(text=documents())
def test_any_fault_file_loads_or_names_its_error(tmp_path_factory, built, text):
    path = tmp_path_factory.mktemp("f") / "gen.toml"
    path.write_text(text)
    try:
        plan = faults.load(path)
    except faults.FaultError as e:
        assert str(path) in str(e)
        return
    assert all(c_accepts(r) for r in plan.rules), plan.rules
