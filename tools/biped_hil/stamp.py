"""The line that says which code a generated report measured.

Every report (make paper, sweep, bench, soak, loss, fuzz, ...) carries it
under its title, so a figure can be traced to its commit, and a report
made from a tree with uncommitted changes says so.
"""
from __future__ import annotations

import subprocess

from .paths import ROOT


def commit() -> str:
    """The short hash of HEAD, with '+changes' for a dirty tree; 'unknown'
    outside a git checkout."""
    def git(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)
    try:
        head = git("rev-parse", "--short", "HEAD")
    except OSError:
        return "unknown"
    if head.returncode != 0:
        return "unknown"
    dirty = git("status", "--porcelain", "--untracked-files=no").stdout.strip()
    return head.stdout.strip() + ("+changes" if dirty else "")


def stamp(command: str) -> str:
    """'Written by `command` at commit `abc1234`.' for a report's header."""
    return f"Written by `{command}` at commit `{commit()}`."
