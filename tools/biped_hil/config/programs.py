"""What the programs publish about themselves: their parameters by name
and their numeric options, each with unit, range and default
(`--list-params`, `--list-options`). The harness reads them
here, so its checks can never drift from what the binaries accept."""
import json
import subprocess
from functools import lru_cache
from pathlib import Path

from ..paths import FW_BIN, SIM_BIN


class ProgramError(ValueError):
    """A program the harness needs is missing or would not list itself."""


def _listed(binary: Path, flag: str = "--list-params") -> dict:
    """A binary's own list (--list-params or --list-options), by name."""
    if not binary.exists():
        raise ProgramError(f"{binary} is missing; run 'make'")
    r = subprocess.run([str(binary), flag], capture_output=True, text=True)
    try:
        if r.returncode != 0:
            raise ValueError(r.stderr.strip())
        return {p["name"]: p for p in json.loads(r.stdout)}
    except (ValueError, KeyError, TypeError) as e:
        raise ProgramError(f"{binary} {flag} failed ({e}); it may predate this harness: run 'make'") from None


@lru_cache(maxsize=1)
def plant_params() -> dict:
    return _listed(SIM_BIN)


@lru_cache(maxsize=2)
def plant_options(binary: Path = SIM_BIN) -> dict:
    """The plant session's numeric options (--duration, --push, ...) with
    their units and ranges, from the plant itself (--list-options): biped-sim's,
    or the in-process runner's, which shares the plant's table."""
    return _listed(binary, "--list-options")


@lru_cache(maxsize=1)
def node_params() -> dict:
    """The controller's rows by name, from the node itself."""
    return _listed(FW_BIN)
