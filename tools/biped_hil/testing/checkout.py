"""Whether the project's checkout can give a session: the plugin asks
before it imports the harness, whose modules read the checkout at import."""
from __future__ import annotations


def project_problem(node: str) -> str | None:
    """What is missing for a session, as one line naming the fix, or None."""
    from .. import paths as p
    if not p.DBC.exists():
        return (f"biped-hil: no project checkout at {p.ROOT} (no protocol/biped.dbc): pass --biped-root=DIR "
                f"or set {p.ROOT_ENV}")
    need = [p.FW_BIN, p.SIM_BIN, p.INPROC_BIN] + ([p.M4_ELF, p.BRIDGE_BIN] if node == "m4" else [])
    missing = [str(b) for b in need if not b.exists()]
    if missing:
        fix = "make firmware" if node == "m4" and not p.M4_ELF.exists() else "make"
        return f"biped-hil: {', '.join(missing)} missing: run '{fix}' in {p.ROOT}"
    return None


def no_iface(iface: str) -> str:
    """The one line for a SocketCAN session where the interface is missing."""
    return (f"no CAN FD interface '{iface}' here: mark the test 'hil' (the plugin runs it in a VM where the "
            "kernel has no CAN) or create it with 'make vcan'")
