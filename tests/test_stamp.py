"""The commit stamp every generated report carries under its title."""
import subprocess

from biped_hil import stamp
from biped_hil.paths import ROOT


def test_the_stamp_names_head_and_says_when_the_tree_has_changes():
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True, check=True).stdout.strip()
    assert stamp.commit() == head + ("+changes" if dirty else "")
    assert stamp.stamp("make paper") == f"Written by `make paper` at commit `{stamp.commit()}`."


def test_outside_a_checkout_the_commit_is_unknown(monkeypatch, tmp_path):
    monkeypatch.setattr(stamp, "ROOT", tmp_path)
    assert stamp.commit() == "unknown"
