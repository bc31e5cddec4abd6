"""Where the project's files are, from the package's own location."""
import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "build"
DBC = ROOT / "protocol" / "biped.dbc"
SCENARIOS = ROOT / "scenarios"
VENV_BIN = ROOT / ".venv" / "bin"

FW_BIN = BUILD / "biped-fw"
SIM_BIN = BUILD / "biped-sim"
M4_ELF = BUILD / "m4" / "biped-fw.elf"     # make firmware: the node for QEMU's mps2-an386
BRIDGE_BIN = BUILD / "can-uart-bridge"     # its UART link onto vcan0
GATEWAY_BIN = BUILD / "biped-gateway"      # the fault layer between vcan0 (node) and vcan1 (plant)
# Read where the module is imported, so a Dask worker finds its own build
# (or the one its environment names) rather than the client's path.
INPROC_BIN = Path(os.environ.get("BIPED_HIL_INPROC") or BUILD / "biped-inproc")
