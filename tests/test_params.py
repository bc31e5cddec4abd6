"""The parameter tables: every field of a module's parameters is in its
table or named as derived, every default lies in its range, and the
printed table is the code's (build/param-table)."""
import re
import subprocess

from biped_hil.paths import BUILD, ROOT

# The fields a module's *_params_default derives from its table, or takes
# from another module's own defaults.
DERIVED = {"walk_ctrl": {"model", "dcm", "base_stiffness", "contact_z_m", "weight_n"}, "gait": set(),
           "estimator": {"model"}}
HEADERS = {"walk_ctrl": ("firmware/core/walk_ctrl.h", "walk_params_t"),
           "gait": ("firmware/core/gait.h", "gait_params_t"),
           "estimator": ("firmware/core/estimator.h", "est_params_t")}


def _tables() -> dict:
    """{module: {field: [(default, lo, hi, why)]}}; a placed field's range is None."""
    out = subprocess.run([str(BUILD / "param-table")], capture_output=True, text=True, check=True).stdout
    tables, rows = {}, None
    for line in out.splitlines():
        if line.startswith("## "):
            rows = tables.setdefault(re.search(r"`(\w+)`", line).group(1), {})
        m = re.match(r"\| `(\w+)(?:\[\w+\])?` \| ([^|]+) \| [^|]* \| ([^|]+) \| (.+) \|$", line)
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
        missing = _struct_fields(header, type_name) - set(rows) - derived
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
