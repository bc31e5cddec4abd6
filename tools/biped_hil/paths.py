"""Where the project's files are: the checkout the package lives in, or
the one BIPED_HIL_ROOT names (a harness installed elsewhere, e.g. by pip
into a user's own environment; the pytest plugin's --biped-root sets it)."""
import os
from pathlib import Path

ROOT_ENV = "BIPED_HIL_ROOT"
ROOT = Path(os.environ.get(ROOT_ENV) or Path(__file__).resolve().parents[2]).resolve()
BUILD = ROOT / "build"
DBC = ROOT / "protocol" / "biped.dbc"
SCENARIOS = ROOT / "scenarios"
VENV_BIN = ROOT / ".venv" / "bin"

FW_BIN = BUILD / "biped-fw"
SIM_BIN = BUILD / "biped-sim"
M4_ELF = BUILD / "m4" / "biped-fw.elf"     # make firmware: the node for QEMU's mps2-an386
Q16_BUILD = BUILD / "q16"                  # make q16: the Q16.16 build beside the float one
Q16_M4_ELF = Q16_BUILD / "m4" / "biped-fw.elf"
BRIDGE_BIN = BUILD / "can-uart-bridge"     # its UART link onto vcan0
GATEWAY_BIN = BUILD / "biped-gateway"      # the fault layer between vcan0 (node) and vcan1 (plant)
# Read where the module is imported, so a Dask worker finds its own build
# (or the one its environment names) rather than the client's path.
INPROC_BIN = Path(os.environ.get("BIPED_HIL_INPROC") or BUILD / "biped-inproc")
