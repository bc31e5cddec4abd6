"""The node's worst-case stack on the Cortex-M4F, from the compiler's own
figures: each function's frame (-fstack-usage) and its calls
(-fcallgraph-info=su), both written beside the objects by make firmware.

The worst case is the deepest chain from the reset handler, plus the
deepest exception on top of it (the hardware's stacked frame with the FPU
context, and the handler's own frame). A chain through a call the
compiler cannot follow (a function pointer) takes every target the table
below names for it, and an indirect call not named there is an error, as
is recursion or a frame of dynamic size: the figure is an upper bound or
nothing.

    python -m biped_hil.mcu.stack build/m4     # the report; exit 1 over budget
"""
from __future__ import annotations

import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

STACK_BUDGET = 4096          # bytes: the linker script's stack region
FLASH_BUDGET = 64 * 1024     # bytes
RAM_BUDGET = 16 * 1024       # bytes
# The hardware's exception frame with the FP context (ARMv7-M: 26 words,
# aligned to 8 bytes), bytes.
EXCEPTION_FRAME = 26 * 4 + 4
# Calls through a pointer, and what they can reach: fw_app_rx, its rx_*
# handlers; the loop (fw_loop.c) and the options' parser, main_m4.c's port_*.
_M4_PORT = re.compile(r"^firmware/port/mps2_an386/main_m4\.c:port_")
INDIRECT = {"fw_app_rx": re.compile(r"^firmware/app/fw_rx\.c:rx_"), "fw_loop_run": _M4_PORT,
            "fw_options_parse": _M4_PORT}
INDIRECT_FILES = {"firmware/app/fw_loop.c:": _M4_PORT, "firmware/app/fw_options.c:": _M4_PORT}
# The C library's functions on the path (newlib's mem*, sqrtf, fabsf) have
# no compiler figure: each is allowed this, the deepest of them (sqrtf's
# wrapper) by their disassembly.
LIBRARY_LEAF = 64
ROOT = "Reset_Handler"
HANDLER = re.compile(r"_Handler$")

_NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
_SIZE = re.compile(r"\\n(\d+) bytes \((\w+)\)")


class StackError(RuntimeError):
    pass


@dataclass
class Graph:
    frame: dict = field(default_factory=dict)     # title -> bytes (None: no compiler figure)
    kind: dict = field(default_factory=dict)      # title -> static | dynamic | bounded
    calls: dict = field(default_factory=dict)     # title -> set of titles


def load(obj_dir: Path) -> Graph:
    g = Graph()
    files = sorted(Path(obj_dir).rglob("*.ci"))
    if not files:
        raise StackError(f"no .ci files under {obj_dir}: run 'make firmware'")
    for f in files:
        text = f.read_text()
        for title, label in _NODE.findall(text):
            m = _SIZE.search(label)
            if m:
                g.frame[title] = int(m.group(1))
                g.kind[title] = m.group(2)
            else:
                g.frame.setdefault(title, None)
        for src, dst in _EDGE.findall(text):
            g.calls.setdefault(src, set()).add(dst)
    return g


def _callees(g: Graph, title: str) -> set:
    out = set(g.calls.get(title, ()))
    if "__indirect_call" in out:
        out.discard("__indirect_call")
        pat = INDIRECT.get(title) or next((p for f, p in INDIRECT_FILES.items() if title.startswith(f)), None)
        if pat is None:
            raise StackError(f"{title} calls through a pointer that biped_hil.mcu.stack.INDIRECT does not name")
        out |= {t for t in g.frame if pat.match(t) and g.frame[t] is not None}
    return out


def worst(g: Graph, root: str) -> tuple[int, list[str]]:
    """The deepest chain from root: (bytes, the chain)."""
    memo: dict[str, tuple[int, list[str]]] = {}
    on_path: set[str] = set()

    def visit(t: str) -> tuple[int, list[str]]:
        if t in memo:
            return memo[t]
        if t in on_path:
            raise StackError(f"recursion through {t}: no bound")
        if g.kind.get(t, "static") != "static":
            raise StackError(f"{t} has a frame of {g.kind[t]} size: no bound")
        on_path.add(t)
        own = g.frame.get(t)
        own = LIBRARY_LEAF if own is None else own
        best = (0, [])
        for c in sorted(_callees(g, t)):
            best = max(best, visit(c), key=lambda r: r[0])
        on_path.discard(t)
        memo[t] = (own + best[0], [t] + best[1])
        return memo[t]
    return visit(root)


def stack_figure(obj_dir: Path) -> dict:
    g = load(obj_dir)
    if ROOT not in g.frame:
        raise StackError(f"{ROOT} is not in the call graph of {obj_dir}")
    depth, chain = worst(g, ROOT)
    handlers = [t for t in g.frame if HANDLER.search(t) and t != ROOT and g.frame[t] is not None]
    irq = max((worst(g, h) for h in handlers), key=lambda r: r[0], default=(0, []))
    return {"thread_bytes": depth, "thread_chain": chain, "exception_bytes": EXCEPTION_FRAME + irq[0],
            "exception_chain": irq[1], "total_bytes": depth + EXCEPTION_FRAME + irq[0]}


def sizes(size_txt: Path) -> dict:
    """Flash and static RAM from arm-none-eabi-size -A (size.txt)."""
    sec = {}
    for line in Path(size_txt).read_text().splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1].isdigit():
            sec[parts[0]] = int(parts[1])
    flash = sum(sec.get(k, 0) for k in (".isr_vector", ".text", ".rodata", ".ARM.exidx", ".data"))
    ram = sec.get(".data", 0) + sec.get(".bss", 0)
    return {"flash_bytes": flash, "ram_bytes": ram}


def report(m4_dir: Path) -> tuple[str, bool]:
    if not (m4_dir / "size.txt").exists():
        raise StackError(f"{m4_dir / 'size.txt'} is missing: run 'make firmware'")
    s = sizes(m4_dir / "size.txt")
    st = stack_figure(m4_dir / "obj")
    ok = s["flash_bytes"] <= FLASH_BUDGET and s["ram_bytes"] <= RAM_BUDGET and st["total_bytes"] <= STACK_BUDGET
    lines = [
        f"flash       {s['flash_bytes']:6d} B of {FLASH_BUDGET} (.isr_vector, .text with .rodata, .ARM.exidx, .data)",
        f"static RAM  {s['ram_bytes']:6d} B of {RAM_BUDGET} (.data + .bss)",
        f"stack       {st['total_bytes']:6d} B of {STACK_BUDGET}: thread {st['thread_bytes']} + exception "
        f"{st['exception_bytes']} (frame {EXCEPTION_FRAME} + handler)",
        "  deepest chain: " + " > ".join(t.split(":")[-1] for t in st["thread_chain"]),
        "  deepest handler: " + " > ".join(t.split(":")[-1] for t in st["exception_chain"]),
        "within budget" if ok else "OVER BUDGET",
    ]
    return "\n".join(lines) + "\n", ok


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0] in ("-h", "--help"):
        print("usage: python -m biped_hil.mcu.stack M4_BUILD_DIR   (e.g. build/m4, after make firmware)",
              file=sys.stderr)
        return 2
    try:
        text, ok = report(Path(argv[0]))
    except (StackError, FileNotFoundError) as e:
        print(f"biped_hil.mcu.stack: {e}", file=sys.stderr)
        return 3
    print(text, end="")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
