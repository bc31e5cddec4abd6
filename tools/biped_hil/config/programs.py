"""What the programs publish about themselves: their parameters by name,
with unit, range and default (`--list-params`). The harness reads them
here, so its checks can never drift from what the binaries accept."""
import json
import subprocess
from functools import lru_cache
from pathlib import Path

from ..paths import FW_BIN, SIM_BIN


class ProgramError(ValueError):
    """A program the harness needs is missing or would not list itself."""


def _listed(binary: Path) -> dict:
    """A binary's own parameter list (--list-params), by name."""
    if not binary.exists():
        raise ProgramError(f"{binary} is missing; run 'make'")
    out = subprocess.run([str(binary), "--list-params"], capture_output=True, text=True, check=True).stdout
    return {p["name"]: p for p in json.loads(out)}


@lru_cache(maxsize=1)
def plant_params() -> dict:
    return _listed(SIM_BIN)


@lru_cache(maxsize=1)
def node_params() -> dict:
    """The controller's rows by name, from the node itself."""
    return _listed(FW_BIN)
