"""The code's shape: no function in firmware/ or sim/ over 80 lines, the
parameter tables aside. A longer function hides stages that want names
(walk_ctrl_step is the model: a sequence of named stage functions)."""
from pathlib import Path

import lizard

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 80
SOURCES = [p for d in ("firmware", "sim") for p in sorted((ROOT / d).rglob("*"))
           if p.suffix in (".c", ".h", ".cpp", ".hpp")]
# Tables of values, one line per parameter with its reason: long by nature,
# and split they would read worse.
PARAMETER_TABLES = {
    "walk_params_default",
}


def functions():
    for path in SOURCES:
        for f in lizard.analyze_file(str(path)).function_list:
            yield path.relative_to(ROOT), f


def test_the_sources_are_found():
    names = {f.name for _, f in functions()}
    assert len(SOURCES) > 40 and "walk_ctrl_step" in names and "main" in names


def test_no_function_is_over_80_lines():
    long = [f"{path}:{f.start_line} {f.name} ({f.length} lines)" for path, f in functions()
            if f.length > MAX_LINES and f.name not in PARAMETER_TABLES]
    assert not long, "split these into named stages:\n" + "\n".join(long)


def test_the_listed_tables_exist():
    """An exception for a function that is gone (or renamed) is dropped."""
    names = {f.name for _, f in functions()}
    assert PARAMETER_TABLES <= names


def test_the_core_period_is_the_bus_period():
    """The pure core includes no protocol header and carries the control
    period itself; it must be the SYNC's cycle time in the DBC."""
    import re
    from biped_hil import protocol
    text = (ROOT / "firmware" / "core" / "core_util.h").read_text()
    core_s = float(re.search(r"#define CU_PERIOD_S ([0-9.e+-]+)f", text).group(1))
    assert core_s == protocol.CYCLE_S


def test_the_period_has_no_other_home():
    """No module writes the period's figure for its dt_s default."""
    import re
    hits = [f"{p.relative_to(ROOT)}: {line.strip()}" for p in SOURCES for line in p.read_text().splitlines()
            if re.search(r"dt_s\s*=\s*(R|QR_DT)\(0\.001f\)", line)]
    assert not hits, "\n".join(hits)


C_HEADERS = [p for d in ("firmware", "protocol", "tools", "tests/bindings") for p in sorted((ROOT / d).rglob("*.h"))]


def test_headers_have_a_prefixed_guard_extern_c_and_a_short_contract():
    import re
    bad = []
    for path in C_HEADERS:
        text = path.read_text()
        name = path.relative_to(ROOT)
        guard = re.search(r"^#ifndef (\w+)\n#define \1$", text, re.M)
        if not guard or not guard.group(1).startswith("BIPED_"):
            bad.append(f"{name}: its include guard is not BIPED_*")
            continue
        if 'extern "C"' not in text and path.parent.name != "bindings":
            bad.append(f"{name}: no extern \"C\" for its C++ users")
        contract = text[:guard.start()].rstrip("\n").count("\n") + 1
        if contract > 20:
            bad.append(f"{name}: a {contract}-line comment before its guard (20 at most)")
    assert not bad, "\n".join(bad)
