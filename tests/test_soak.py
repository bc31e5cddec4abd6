"""make soak's machinery on a few sessions (the 200-session soak is a
make target with a report, not a test): sessions with random faults run,
and the checks catch files that disagree."""
import json

from biped_hil.studies import soak
from conftest import ROOT, run

HIL = ROOT / ".venv" / "bin" / "biped-hil"


def test_a_small_soak_is_complete_and_consistent(tmp_path, built):
    r = run([HIL, "soak", "-n", "4", "--seed", "3", "--out", tmp_path, "--quiet"])
    assert r.returncode == 0, r.stdout + r.stderr
    assert "4/4 sessions complete and consistent" in (tmp_path / "report.md").read_text()
    results = json.loads((tmp_path / "soak.json").read_text())
    assert len(results) == 4 and all(not x["problems"] for x in results)
    assert sum(x["faulted"] for x in results) > 0


def test_the_same_soak_seed_draws_the_same_sessions():
    assert soak.draw(5, 17) == soak.draw(5, 17) and soak.draw(5, 17) != soak.draw(6, 17)


def test_the_checks_catch_torn_and_disagreeing_files(tmp_path, built):
    setup = soak.draw(3, 0)
    out = tmp_path / "s"
    assert soak.run_one(setup, str(out))["problems"] == []
    summary = json.loads((out / "summary.json").read_text())
    plant = json.loads((out / "plant.json").read_text())
    truth = (out / "truth.csv").read_text()
    (out / "truth.csv").write_text(truth[:-40])                  # torn last row
    assert any("ends inside a line" in p for p in soak._check_truth(out, summary, plant))
    (out / "truth.csv").write_text(truth)
    assert soak._check_truth(out, {**summary, "steps": summary["steps"] + 1}, plant)
    log = (out / "bus.log").read_text().splitlines(keepends=True)
    (out / "bus.log").write_text("".join(log[:100] + log[101:]))  # one frame gone
    faults = {**summary["faults"], "to_plant_faulted": 0}
    assert soak._check_record(out, summary, plant, faults)
