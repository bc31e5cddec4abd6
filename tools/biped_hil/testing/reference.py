"""The plugin's reference, from its docstrings: the fixtures, the command
line, the session options and the handle. docs/writing-tests.md carries
it between two markers; tests/test_plugin.py holds the two equal, and
`python -m biped_hil.testing.reference --write` refreshes the doc."""
from __future__ import annotations

import argparse
import inspect
import sys
from dataclasses import MISSING, fields
from pathlib import Path

BEGIN = "<!-- reference: python -m biped_hil.testing.reference --write -->"
END = "<!-- end of the reference -->"
FIXTURES = (("hil_session", "(**options)"), ("hil", ""), ("hil_iface", ""), ("hil_bus", "(ids=None)"))


def _doc(obj) -> str:
    obj = getattr(obj, "_get_wrapped_function", lambda: obj)()     # a pytest fixture's own function
    return " ".join((inspect.getdoc(obj) or "").split())


def _fixtures() -> list[str]:
    from . import plugin
    out = ["### Fixtures", ""]
    out += [f"- `{name}{call}`: {_doc(getattr(plugin, name))}" for name, call in FIXTURES]
    return out + ["- marker `@pytest.mark.hil(**options)`: the test runs over SocketCAN (in the VM where "
                  "the kernel has no CAN); its options are the `hil` fixture's session options.", ""]


def _command_line() -> list[str]:
    from . import plugin
    out = ["### Command-line options", "", "| option | default | what |", "|---|---|---|"]
    for flag, kw in plugin.OPTIONS:
        default = "off" if kw.get("action") == "store_true" else f"`{kw.get('default')}`"
        out.append(f"| `{flag}` | {default} | {kw['help']} |")
    return out + [""]


def _session_options() -> list[str]:
    from .options import SessionOptions
    out = ["### Session options (`hil_session(...)`, `@pytest.mark.hil(...)`)", "",
           "| option | default | what |", "|---|---|---|"]
    for f in fields(SessionOptions):
        default = "`{}`" if f.default is MISSING else f"`{f.default!r}`"
        out.append(f"| `{f.name}` | {default} | {f.metadata['doc']} |")
    return out + ["", "`None` keeps the scenario's value.", ""]


def _member(name: str, obj) -> str:
    if isinstance(obj, property):
        return f"- `.{name}`: {_doc(obj.fget)}"
    target = obj.__func__ if isinstance(obj, classmethod) else obj
    sig = str(inspect.signature(target)).replace("(self, ", "(").replace("(self)", "()")
    sig = sig.replace("(cls, ", "(").replace("'", "").replace('"', "")     # postponed annotations' quotes
    return f"- `.{name}{sig}`: {_doc(target)}"


def _handle() -> list[str]:
    from .handle import Hil
    out = ["### The handle, `biped_hil.testing.Hil`", "", _doc(Hil), "",
           "- `.options`: its SessionOptions, the command line's defaults filled in; "
           "`.out`: its folder; `.req`: the harness's request (`.req.key`: the key file)"]
    out += [_member(n, v) for n, v in vars(Hil).items() if not n.startswith("_")]
    return out + [""]


def markdown() -> str:
    return "\n".join([BEGIN, "", *_fixtures(), *_command_line(), *_session_options(), *_handle(), END])


def doc_section(text: str) -> str | None:
    """The reference as a doc carries it, or None without the markers."""
    if BEGIN not in text or END not in text:
        return None
    return text[text.index(BEGIN):text.index(END) + len(END)]


def main(argv=None) -> int:
    from .. import paths
    ap = argparse.ArgumentParser(prog="python -m biped_hil.testing.reference",
                                 description="print the plugin's reference, or --write it into the doc")
    ap.add_argument("--write", action="store_true", help="refresh docs/writing-tests.md in place")
    args = ap.parse_args(argv)
    if not args.write:
        print(markdown())
        return 0
    doc = Path(paths.ROOT) / "docs" / "writing-tests.md"
    text = doc.read_text()
    old = doc_section(text)
    if old is None:
        print(f"{doc}: no reference markers ({BEGIN} ... {END})", file=sys.stderr)
        return 1
    doc.write_text(text.replace(old, markdown()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
