"""The parameter tables: every field of a module's parameters is in its
table or named as derived, every default lies in its range, and the
printed table is the code's (build/param-table)."""
import json
import re
import subprocess

import pytest

from biped_hil.paths import BUILD, ROOT

# The fields a module's *_params_default derives from its table, or takes
# from another module's own defaults.
DERIVED = {"walk_ctrl": {"model", "dcm", "base_stiffness", "contact_z_m", "weight_n"}, "gait": set(),
           "gait_contact": set(), "estimator": {"model"}, "zmp": set(), "stand_ctrl": {"model", "q_ref_rad"},
           "dcm": set(), "step_adjust": {"st"}, "step_timing": set(), "zmp_comp": set(),
           # the node's modules' own parameters, and what is not a number
           "fw_app": {"dt_s", "stand", "gait", "contact", "walk", "step_adjust", "est", "zmp", "comp"}}
# fw_config_t's member -> the module whose table holds its fields.
MEMBERS = {"gait": "gait", "contact": "gait_contact", "est": "estimator", "walk": "walk_ctrl", "stand": "stand_ctrl",
           "step_adjust": "step_adjust", "zmp": "zmp", "comp": "zmp_comp"}
HEADERS = {"walk_ctrl": ("firmware/core/walk_ctrl.h", "walk_params_t"),
           "gait": ("firmware/core/gait.h", "gait_params_t"),
           "gait_contact": ("firmware/core/gait.h", "gait_contact_params_t"),
           "estimator": ("firmware/core/estimator.h", "est_params_t"),
           "zmp": ("firmware/core/zmp.h", "zmp_params_t"),
           "stand_ctrl": ("firmware/core/stand_ctrl.h", "stand_params_t"),
           "dcm": ("firmware/core/dcm.h", "dcm_params_t"),
           "step_adjust": ("firmware/core/step_adjust.h", "sa_params_t"),
           "step_timing": ("firmware/core/step_timing.h", "st_params_t"),
           "zmp_comp": ("firmware/core/zmp_comp.h", "zc_params_t"),
           "fw_app": ("firmware/app/fw_app.h", "fw_config_t")}


def _param_table() -> str:
    return subprocess.run([str(BUILD / "param-table")], capture_output=True, text=True, check=True).stdout


def _tables() -> dict:
    """{module: {field: [(default, lo, hi, why)]}}; a placed field's range is None."""
    tables, rows = {}, None
    for line in _param_table().splitlines():
        if line.startswith("## The node's settings"):
            rows = None
        elif line.startswith("## "):
            rows = tables.setdefault(re.search(r"`(\w+)`", line).group(1), {})
        m = re.match(r"\| `(\w+(?:\.\w+)?)(?:\[\w+\])?` \| ([^|]+) \| [^|]* \| ([^|]+) \| (.+) \|$", line)
        if m and rows is not None:
            default = float(m.group(2).split()[0])
            rng = None if m.group(3).strip() == "(placed)" else tuple(float(v) for v in m.group(3).split(".."))
            rows.setdefault(m.group(1), []).append((default, rng, m.group(4)))
    return tables


def _struct_fields(header: str, type_name: str) -> set[str]:
    text = (ROOT / header).read_text()
    end = text.index("} " + type_name + ";")
    body = text[text.rindex("typedef struct {", 0, end) + len("typedef struct {"):end]
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    fields = set()
    for decl in body.split(";"):
        decl = decl.strip()
        if decl:
            names = decl.split(None, 1)[1]
            fields |= {re.sub(r"\[.*?\]", "", n).strip() for n in names.split(",")}
    return fields


def test_every_parameter_has_its_one_home(built):
    tables = _tables()
    assert set(tables) == set(HEADERS)
    for module, (header, type_name) in HEADERS.items():
        rows, derived = tables[module], DERIVED[module]
        members = {name.split(".")[0] for name in rows}    # foot.heel_m: a row of the member foot
        missing = _struct_fields(header, type_name) - members - derived
        assert not missing, f"{type_name} fields in no table and not derived: {sorted(missing)}"
        assert not set(rows) & derived


def test_every_default_lies_in_its_range_with_a_reason(built):
    for module, rows in _tables().items():
        for name, entries in rows.items():
            for default, rng, why in entries:
                assert rng is None or rng[0] <= default <= rng[1], f"{module}.{name}: {default} outside {rng}"
                assert len(why) > 3, f"{module}.{name} has no reason"


def test_param_table_refuses_arguments(built):
    r = subprocess.run([str(BUILD / "param-table"), "--bogus"], capture_output=True, text=True)
    assert r.returncode == 2 and "usage: param-table" in r.stderr


def _node_params() -> dict:
    out = subprocess.run([str(BUILD / "biped-fw"), "--list-params"], capture_output=True, text=True, check=True)
    return {p["name"]: p for p in json.loads(out.stdout)}


def _row_name(module: str, field: str) -> str:
    """param-table's field as the node names it: [WALK_AX_X] -> .x"""
    return module + "." + re.sub(r"\[(?:\w+_)?(\w+)\]", lambda m: "." + m.group(1).lower(), field)


def test_the_nodes_parameters_are_the_tables_rows(built):
    """Every row but the placed ones, by name, with the table's range and its
    default (the node's where FW_CORE_SETTINGS departs from the module's)."""
    listed, seen, module, text = _node_params(), set(), None, _param_table()
    settings = {f"{MEMBERS[mem]}.{field}": float(v) for mem, field, v in
                re.findall(r"^\| `(\w+)\.(\w+)` \| ([^|]+) \|", text[text.index("## The node's settings"):], re.M)}
    for line in text.splitlines():
        if line.startswith("## The node's settings"):
            break
        if line.startswith("## "):
            module = re.search(r"`(\w+)`", line).group(1)
        m = re.match(r"\| `([\w.\[\]]+)` \| ([-\d.e+]+)[^|]* \| ([^|]*) \| ([-\d.e+]+) \.\. ([-\d.e+]+) \|", line)
        if not m:
            continue
        name = _row_name(module, m.group(1))
        p = listed[name]
        seen.add(name)
        assert p["unit"] == m.group(3).strip(), name
        expected = {"default": settings.get(name, float(m.group(2))), "min": float(m.group(4)),
                    "max": float(m.group(5))}
        for key, value in expected.items():
            assert p[key] == pytest.approx(value, rel=1e-5, abs=1e-12), f"{name}.{key}"
    assert seen == set(listed), f"listed but in no table: {sorted(set(listed) - seen)}"


def test_derived_rows_are_listed_but_not_settable(built):
    listed = _node_params()
    for name in ("walk_ctrl.dt_s", "zmp_comp.m0_kg", "gait.ankle_height_m", "dcm.omega_rad_s", "zmp_comp.boundary_m"):
        assert not listed[name]["settable"], name
        r = subprocess.run([str(BUILD / "biped-fw"), "--check", "--set", f"{name}=0.5"], capture_output=True, text=True)
        assert r.returncode == 2 and f"{name} is derived" in r.stderr, r.stderr
    assert sum(p["settable"] for p in listed.values()) >= 100


# Each named option and the row it sets.
ALIASES = {"--steps": "gait.n_steps", "--touchdown-depth": "gait.touchdown_depth_m",
           "--step-length": "gait.step_len_m", "--single-support": "gait.t_ss_s",
           "--double-support": "gait.t_ds_s", "--base-height": "gait.base_z_m",
           "--base-omega-x": "walk_ctrl.base_omega_rad_s.x", "--base-zeta": "walk_ctrl.base_zeta",
           "--dcm-gain": "dcm.gain", "--step-gain": "step_adjust.step_gain_ahead",
           "--comp-gain": "zmp_comp.k_gain", "--comp-brake": "zmp_comp.brake_m_s2", "--comp-hold": "zmp_comp.hold_s",
           "--hold-at": "fw_app.hold_at_s", "--foot-heel": "fw_app.foot.heel_m",
           "--foot-toe": "fw_app.foot.toe_m", "--foot-boundary": "fw_app.foot.boundary_m"}


def test_a_named_option_takes_its_rows_range(built):
    listed = _node_params()
    for option, name in ALIASES.items():
        r = subprocess.run([str(BUILD / "biped-fw"), option, "x"], capture_output=True, text=True)
        m = re.search(re.escape(f"{option} ({name}) needs ") + r"(?:an integer )?([-\d.e]+)\.\.([-\d.e]+)", r.stderr)
        assert r.returncode == 2 and m, f"{option}: {r.stderr!r}"
        assert (float(m.group(1)), float(m.group(2))) == pytest.approx((listed[name]["min"], listed[name]["max"]))


def test_the_nodes_settings_lie_in_their_rows(built):
    """FW_CORE_SETTINGS departs from a module's default, never from its range."""
    tables, text = _tables(), _param_table()
    section = text[text.index("## The node's settings"):]
    settings = re.findall(r"^\| `(\w+)\.(\w+)` \| ([^|]+) \|", section, re.M)
    assert len(settings) >= 5
    for member, field, value in settings:
        (_, (lo, hi), _), = tables[MEMBERS[member]][field]
        assert lo <= float(value) <= hi, f"{member}.{field} = {value} outside {lo}..{hi}"
