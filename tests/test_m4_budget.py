"""The node's budget on the Cortex-M4F (make firmware; docs/mcu.md): flash,
static RAM and the worst-case stack of the control path, from the ELF's
sections and the compiler's own frame and call-graph figures
(biped_hil.mcu.stack). Also that the stack analysis refuses what it cannot
bound, so that a figure within budget means something."""
import re

import pytest

from biped_hil.mcu import m4, stack
from biped_hil import paths

# The float build (make firmware) and the Q16.16 one (make q16).
BUILDS = [paths.M4_ELF.parent, paths.BUILD / "q16" / "m4"]


@pytest.fixture(scope="module")
def elf():
    return m4.require()


@pytest.mark.parametrize("m4_dir", BUILDS, ids=["float", "q16"])
def test_flash_is_within_64_kib(elf, m4_dir):
    s = stack.sizes(m4_dir / "size.txt")
    assert 0 < s["flash_bytes"] <= stack.FLASH_BUDGET, s


@pytest.mark.parametrize("m4_dir", BUILDS, ids=["float", "q16"])
def test_static_ram_is_within_16_kib(elf, m4_dir):
    s = stack.sizes(m4_dir / "size.txt")
    assert 0 < s["ram_bytes"] <= stack.RAM_BUDGET, s


@pytest.mark.parametrize("m4_dir", BUILDS, ids=["float", "q16"])
def test_the_control_paths_worst_stack_is_within_the_4_kib_stack(elf, m4_dir):
    st = stack.stack_figure(m4_dir / "obj")
    chain = [t.split(":")[-1] for t in st["thread_chain"]]
    # The chain is the node's: from reset through the control cycle.
    assert chain[:2] == ["Reset_Handler", "main"] and "walk_ctrl_step" in chain, chain
    assert st["thread_bytes"] > 1000
    assert st["total_bytes"] <= stack.STACK_BUDGET, st


def test_the_linker_script_reserves_the_budgeted_stack():
    ld = (paths.ROOT / "firmware/port/mps2_an386/mps2_an386.ld").read_text()
    m = re.search(r"_stack_size = (\d+)K;", ld)
    assert m and int(m.group(1)) * 1024 == stack.STACK_BUDGET


def _graph(frames, calls, kinds=None):
    g = stack.Graph()
    g.frame.update(frames)
    g.kind.update(kinds or {t: "static" for t, b in frames.items() if b is not None})
    for src, dst in calls:
        g.calls.setdefault(src, set()).add(dst)
    return g


def test_the_deepest_chain_is_the_sum_of_its_frames():
    g = _graph({"a": 8, "b": 100, "c": 40, "d": 16, "memset": None},
               [("a", "b"), ("a", "c"), ("c", "d"), ("b", "memset")])
    assert stack.worst(g, "a") == (8 + 100 + stack.LIBRARY_LEAF, ["a", "b", "memset"])


@pytest.mark.parametrize("calls,frames,kinds,needle", [
    ([("a", "b"), ("b", "a")], {"a": 8, "b": 8}, None, "recursion"),
    ([("a", "__indirect_call")], {"a": 8, "__indirect_call": None}, None, "through a pointer"),
    ([("a", "b")], {"a": 8, "b": 8}, {"a": "static", "b": "dynamic"}, "dynamic"),
])
def test_what_has_no_bound_is_refused(calls, frames, kinds, needle):
    with pytest.raises(stack.StackError, match=needle):
        stack.worst(_graph(frames, calls, kinds), "a")


def test_the_report_names_a_missing_build(tmp_path, capsys):
    assert stack.main([str(tmp_path)]) == 3
    assert "run 'make firmware'" in capsys.readouterr().err
