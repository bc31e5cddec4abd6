"""The code's shape: no function in firmware/, sim/ or tools/ over 80
lines, the parameter tables aside (a longer function hides stages that want names;
walk_ctrl_step is the model: a sequence of named stage functions), code
comments of three lines at most, headers with a short contract, and no
reference to a document the repository does not hold; the harness's
subpackages in layers, each importing only the ones below it."""
from pathlib import Path

import lizard

ROOT = Path(__file__).resolve().parents[1]
MAX_LINES = 80
SOURCES = [p for d in ("firmware", "sim", "tools") for p in sorted((ROOT / d).rglob("*"))
           if p.suffix in (".c", ".h", ".cpp", ".hpp") and "egg-info" not in p.parts[-2]]
PYTHON = [p for p in sorted((ROOT / "tools").rglob("*.py")) if ".egg-info" not in str(p)]
# Tables of values, one line per parameter with its reason: long by nature,
# and split they would read worse.
# None is left: the defaults are set from the modules' table macros.
PARAMETER_TABLES: set[str] = set()


def functions():
    for path in [*SOURCES, *PYTHON]:
        for f in lizard.analyze_file(str(path)).function_list:
            yield path.relative_to(ROOT), f


def test_the_sources_are_found():
    names = {f.name for _, f in functions()}
    assert len(SOURCES) > 40 and len(PYTHON) > 40
    assert {"walk_ctrl_step", "main", "summarize", "fw_loop_run"} <= names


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
    from biped_hil.bus import protocol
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


COMMENTED = [p for d in ("firmware", "sim", "protocol", "tools", "tests/bindings") for p in sorted((ROOT / d).rglob("*"))
             if p.suffix in (".c", ".h", ".cpp", ".hpp")]
MAX_COMMENT_LINES = 3


def comment_blocks(text: str):
    """(first line, lines) of each comment block after the file's first
    (its contract): a /* */ comment, or a run of // lines."""
    import re
    blocks = []
    for m in re.finditer(r"/\*.*?\*/", text, re.S):
        blocks.append((text.count("\n", 0, m.start()) + 1, m.group(0).count("\n") + 1, m.start()))
    run = []
    for i, line in enumerate(text.splitlines() + [""], 1):
        if line.strip().startswith("//"):
            run.append(i)
        elif run:
            blocks.append((run[0], len(run), sum(len(x) + 1 for x in text.splitlines()[:run[0] - 1])))
            run = []
    blocks.sort(key=lambda b: b[2])
    if blocks and not re.sub(r"#pragma once|\s", "", text[:blocks[0][2]]):
        blocks = blocks[1:]
    return [(line, n) for line, n, _ in blocks]


def test_code_comments_are_three_lines_at_most():
    """A comment gives the reason in a few lines; a longer argument is
    design and belongs in docs/."""
    long = [f"{p.relative_to(ROOT)}:{line} ({n} lines)" for p in COMMENTED
            for line, n in comment_blocks(p.read_text()) if n > MAX_COMMENT_LINES]
    assert not long, "shorten these comments (or move the argument to docs/):\n" + "\n".join(long)


def test_no_reference_outside_the_repository():
    """The repository stands alone: no design document, issue or shared
    folder of the team's is cited in code or docs."""
    import re
    texts = [p for p in sorted(ROOT.rglob("*")) if p.is_file() and p.suffix in
             (".c", ".h", ".cpp", ".hpp", ".py", ".md", ".toml", ".sh", ".dbc") or p.name == "Makefile"]
    texts = [p for p in texts if not any(part in (".git", ".venv", "build", "out") for part in p.relative_to(ROOT).parts)]
    pattern = re.compile(r"DESIGN(\.md)?\s*(§|section)|\bissue\s*#?\d+|\.\./shared")
    hits = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in texts for m in pattern.finditer(p.read_text(errors="replace"))]
    hits = [h for h in hits if "test_code_shape.py" not in h]
    assert not hits, "\n".join(hits)


def test_python_comments_are_three_lines_at_most():
    runs = []
    for p in [p for d in ("tools", "tests") for p in sorted((ROOT / d).rglob("*.py"))]:
        run = []
        for i, line in enumerate(p.read_text().splitlines() + [""], 1):
            if line.strip().startswith("#") and not line.startswith("#!"):
                run.append(i)
                continue
            if len(run) > MAX_COMMENT_LINES:
                runs.append(f"{p.relative_to(ROOT)}:{run[0]} ({len(run)} lines)")
            run = []
    assert not runs, "shorten these comments (or move the argument to docs/):\n" + "\n".join(runs)


MAX_DOC_LINES = 300


def test_each_design_doc_reads_in_one_sitting():
    long = [f"{p.relative_to(ROOT)} ({n} lines)" for p in sorted((ROOT / "docs").glob("*.md"))
            if (n := len(p.read_text().splitlines())) > MAX_DOC_LINES]
    assert not long, f"over {MAX_DOC_LINES} lines, split or tighten:\n" + "\n".join(long)


# The harness's subpackages, lowest first: a module imports from its own
# package and the ones before it, never after (the front door, cli, last).
LAYERS = ("paths", "stamp", "progress", "bus", "config", "judge", "mcu", "run", "testing", "studies", "report", "bench", "cli")


def _imports(path: Path, pkg: list[str]) -> set[str]:
    """The biped_hil modules and packages a module imports, anywhere in it."""
    import ast
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and (node.level or (node.module or "").startswith("biped_hil")):
            base = ".".join(pkg[:len(pkg) - node.level + 1] + [node.module] if node.module else
                            pkg[:len(pkg) - node.level + 1]) if node.level else node.module
            out |= {f"{base}.{a.name}" for a in node.names} | {base}
    return out


def _harness_modules() -> dict[str, set[str]]:
    tools = ROOT / "tools"
    mods = {}
    for p in PYTHON:
        parts = list(p.relative_to(tools).with_suffix("").parts)
        if parts[0] != "biped_hil" or parts[-1] == "__init__":
            continue
        mods[".".join(parts)] = _imports(p, parts[:-1])
    return {m: {t for t in ts if t in mods and t != m} for m, ts in mods.items()}


def _layer(module: str) -> int:
    return LAYERS.index(module.split(".")[1])


def test_the_harness_is_layered():
    mods = _harness_modules()
    assert len(mods) > 30 and all(m.split(".")[1] in LAYERS for m in mods), sorted(mods)
    up = [f"{m} imports {t}" for m, ts in mods.items() for t in ts if _layer(t) > _layer(m)]
    assert not up, "a lower layer imports a higher one:\n" + "\n".join(up)


def test_the_harness_has_no_import_cycle():
    mods, state, cycles = _harness_modules(), {}, []

    def visit(m, path):
        state[m] = "open"
        for t in sorted(mods[m]):
            if state.get(t) == "open":
                cycles.append(" -> ".join(path[path.index(t):] + [t]))
            elif t not in state:
                visit(t, path + [t])
        state[m] = "done"
    for m in sorted(mods):
        if m not in state:
            visit(m, [m])
    assert not cycles, "\n".join(cycles)
