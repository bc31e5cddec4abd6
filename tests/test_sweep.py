"""biped-hil sweep: the push-recovery sweep, in-process over the cores.

One onset (the paper's), pushes only, up to 16 N: the series without
compensation stops at its first fall, 16 N, having survived 15 N (the
paper's +15 N case), and the one with compensation survives all 16.
The files it writes agree with what it found, and bad arguments are
refused with exit 2 before anything runs. The runs of one onset fork from
one shared prefix (biped-inproc --scan): each is its plain run to the
byte; a run that leaves the plant's model is never counted as survived.
--modes sweeps other controllers (balance, stepping, compensator) with one
task per onset and walk, and the default modes are today's sweep to the
byte.
"""
import io
import json
import re
import stat
import subprocess

import pytest

from biped_hil import cli
from biped_hil.bus import protocol
from biped_hil.studies import sweep
from conftest import ROOT


@pytest.fixture(scope="module")
def swept(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    rc = cli.main(["sweep", "--out", str(out), "--onset", "1.8", "--max-force", "16", "--no-pulls"])
    return rc, out


def test_sweep_finds_the_first_fall_in_1_n_steps(swept):
    rc, out = swept
    assert rc == 0
    doc = json.loads((out / "sweep.json").read_text())
    by_mode = {s["comp"]: s for s in doc["series"]}
    off, on = by_mode[False], by_mode[True]
    assert off["max_survived_n"] == 15 and off["first_fall_n"] == 16 and off["runs"] == 16
    assert off["fall_reason"] and off["fall_time_s"] > 2.0
    assert on["max_survived_n"] == 16 and on["first_fall_n"] is None
    assert doc["table"] == [{"onset_s": 1.8, "push_off_n": 15, "push_on_n": 16, "push_ratio": round(16 / 15, 3)}]


def test_sweep_writes_a_table_and_a_plot(swept):
    _, out = swept
    md = (out / "sweep.md").read_text()
    assert "| 1.8000 | 15 | ≥ 16 |" in md
    png = (out / "sweep.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_onsets_cover_one_gait_cycle_from_the_papers():
    o = sweep.onsets(8)
    assert o[0] == 1.8 and len(o) == 8
    assert o[-1] < 1.8 + sweep.GAIT_CYCLE_S
    cycles = [round(v / protocol.CYCLE_S, 6) for v in sweep.onsets(32)]
    assert all(c == int(c) for c in cycles), "every onset a whole control cycle"
    # Evenly spread: within a control cycle of the even spacing.
    assert max(abs(o[k] - (1.8 + k * sweep.GAIT_CYCLE_S / 8)) for k in range(8)) < protocol.CYCLE_S


@pytest.mark.parametrize("args", [["--onsets", "0"], ["--onset", "x"], ["--onset", "0.1"], ["--onset", "nan"],
                                  ["--onset", "inf"], ["--after", "nan"], ["--max-force", "0"],
                                  ["--push-duration", "-1"], ["--after", "0"], ["--jobs", "-2"],
                                  ["--bogus"]])
def test_bad_sweep_arguments_exit_2(tmp_path, args, capsys):
    assert cli.main(["sweep", "--out", str(tmp_path / "s"), *args]) == 2
    assert not (tmp_path / "s").exists()
    err = capsys.readouterr().err
    assert err.strip(), "a refusal says why"


def _same_run(a, b):
    """Two runs' files equal, but for the wall time."""
    pa, pb = (json.loads((d / "plant.json").read_text()) for d in (a, b))
    pa.pop("wall_s"), pb.pop("wall_s")
    assert pa == pb
    assert (a / "fw.json").read_bytes() == (b / "fw.json").read_bytes()
    assert (a / "truth.csv").read_bytes() == (b / "truth.csv").read_bytes()


def test_forked_runs_are_the_plain_runs_to_the_byte(built, tmp_path):
    """Forces 1..4 each way and compensation on and off, from one prefix,
    against the same sessions run from the start."""
    onset, push_s, after_s = 1.8, 0.2, 1.0
    series = [sweep.Series(onset, c, sg) for c in (False, True) for sg in (1, -1)]
    got = sweep.run_onset(onset, series, 4, push_s, after_s, built.INPROC_BIN, tmp_path / "forked")
    assert all(r.forked and r.max_survived_n == 4 for r in got)
    for s in series:
        for f in (1, 4):
            plain = tmp_path / "plain" / f"{s.comp}{s.sign}{f}"
            sweep.run_one(s.sign * f, onset, s.comp, onset + push_s + after_s, push_s, built.INPROC_BIN, plain)
            _same_run(tmp_path / "forked" / sweep._scan_name(s) / str(f), plain)


def test_without_a_shared_prefix_the_series_run_plain(built, tmp_path):
    """biped-inproc --scan exits 5 when the compensator acted before the
    push; the sweep then runs each force from the start, same results."""
    fake = tmp_path / "inproc"
    fake.write_text(f"#!/bin/sh\ncase \"$*\" in *--scan*) exit 5;; esac\nexec {built.INPROC_BIN} \"$@\"\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    series = [sweep.Series(1.8, False, 1)]
    plain = sweep.run_onset(1.8, series, 3, 0.2, 1.0, fake)
    forked = sweep.run_onset(1.8, series, 3, 0.2, 1.0, built.INPROC_BIN)
    assert not plain[0].forked and forked[0].forked
    assert (plain[0].max_survived_n, plain[0].first_fall_n) == (forked[0].max_survived_n, forked[0].first_fall_n)


def _rep(fell=False, valid=True, reasons=()):
    return {"fell": fell, "fall_reason": "base_pitch" if fell else "", "fall_time_s": 3.0, "model_valid": valid,
            "model_invalid_reasons": list(reasons)}


def test_a_run_outside_the_model_is_never_survived():
    s = sweep.Series(1.8, True, 1)
    stood_outside = sweep.series_result(s, [_rep(), _rep(), _rep(valid=False, reasons=["pad_bottomed"])], 40, True)
    assert stood_outside.max_survived_n == 2 and stood_outside.first_invalid_n == 3
    assert stood_outside.first_fall_n is None and stood_outside.invalid_reasons == ["pad_bottomed"]
    # A fall is a fall even where the model gave way on the way down.
    crashed = sweep.series_result(s, [_rep(), _rep(fell=True, valid=False, reasons=["joint_stop_torque"])], 40, True)
    assert crashed.max_survived_n == 1 and crashed.first_fall_n == 2 and crashed.first_invalid_n is None
    rows = sweep.table([stood_outside, sweep.series_result(sweep.Series(1.8, False, 1), [_rep(fell=True)], 40, True)])
    md = sweep.markdown(rows, 40)
    assert "| 1.8000 | 0 | 2 † |" in md and "left the plant's model" in md
    assert rows[0]["push_on_invalid_n"] == 3


# --- --modes: the controller modes swept


@pytest.mark.parametrize("text, name", [("paper", "paper"), ("comp+paper", "paper+comp"), ("dcm", "dcm"),
                                        ("dcm+comp+stepping", "dcm+stepping+comp"),
                                        ("stepping+dcm", "dcm+stepping"), (" paper + comp ", "paper+comp")])
def test_a_mode_is_named_canonically(text, name):
    assert sweep.parse_mode(text).name == name


def test_the_default_modes_are_the_papers_comp_off_and_on():
    modes = sweep.parse_modes(sweep.DEFAULT_MODES)
    assert [m.name for m in modes] == ["paper", "paper+comp"]
    assert sweep.is_default(modes) and sweep.is_default(sweep.parse_modes("paper+comp,paper"))
    assert not sweep.is_default(sweep.parse_modes("paper+comp"))


@pytest.mark.parametrize("modes, bad", [("paper+foo", "paper+foo"), ("paper+dcm+comp", "paper+dcm+comp"),
                                        ("comp", "comp"), ("stepping+comp", "stepping+comp"),
                                        ("dcm+comp+comp", "dcm+comp+comp"), ("paper+paper", "paper+paper"),
                                        ("paper+", "paper+"), ("Paper", "Paper"), ("paper,,dcm", "paper,,dcm"),
                                        ("", "''"), ("paper+comp,comp+paper", "comp+paper")])
def test_bad_modes_exit_2_in_one_line(tmp_path, modes, bad, capsys):
    assert cli.main(["sweep", "--out", str(tmp_path / "s"), "--modes", modes]) == 2
    assert not (tmp_path / "s").exists()
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert bad in err and sweep.MODE_GRAMMAR in err


def test_one_task_per_onset_and_walk_with_the_comp_settings_its_modes_need():
    modes = sweep.parse_modes("paper,paper+comp,dcm+comp,dcm+stepping+comp")
    got = sweep.tasks([1.8, 2.45], modes)
    assert [[(s.onset_s, s.mode, s.sign) for s in t] for t in got[:3]] == [
        [(1.8, "paper", 1), (1.8, "paper", -1), (1.8, "paper+comp", 1), (1.8, "paper+comp", -1)],
        [(1.8, "dcm+comp", 1), (1.8, "dcm+comp", -1)],
        [(1.8, "dcm+stepping+comp", 1), (1.8, "dcm+stepping+comp", -1)]]
    assert len(got) == 6 and {s.onset_s for t in got[3:] for s in t} == {2.45}
    assert [sweep._scan_name(s) for s in sweep.tasks([1.8], sweep.parse_modes("dcm+comp"))[0]] == ["on+", "on-"]
    # The paper's walk runs the commands it always has; the others say which walk.
    cmd = sweep._session_cmd(sweep.INPROC_BIN, sweep.Path("/o"), 1.8, 6.0, 0.2, False)
    assert "--balance" not in cmd and "--stepping" not in cmd
    cmd = sweep._session_cmd(sweep.INPROC_BIN, sweep.Path("/o"), 1.8, 6.0, 0.2, False, "dcm", True)
    assert cmd[-4:] == ["--balance", "dcm", "--stepping", "on"]
    with pytest.raises(ValueError):
        sweep.run_onset(1.8, [sweep.Series(1.8, True, 1), sweep.Series(1.8, True, 1, "dcm")], 2, 0.2, 1.0)


@pytest.fixture(scope="module")
def swept_modes(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep-modes")
    rc = cli.main(["sweep", "--out", str(out / "out"), "--onset", "1.8", "--max-force", "16", "--no-pulls",
                   "--modes", "paper+comp,dcm+comp", "--keep-runs", str(out / "keep")])
    return rc, out


def test_modes_sweep_tabulates_every_mode(swept_modes):
    rc, out = swept_modes
    assert rc == 0
    md = (out / "out" / "sweep.md").read_text()
    head, table = md.split("\n\n", 2)[1:]
    assert head.startswith("Written by `biped-hil sweep` at commit `")    # the report's stamp
    assert table.startswith("| onset (s) | push, paper+comp (N) | push, dcm+comp (N) |\n|---|---|---|\n| 1.8000 | ")
    assert "compensator is worth" not in md, "no walk was swept both without and with compensation"
    doc = json.loads((out / "out" / "sweep.json").read_text())
    assert doc["modes"] == ["paper+comp", "dcm+comp"] and doc["comp_worth"] == []
    assert [(s["mode"], s["balance"], s["stepping"], s["comp"]) for s in doc["series"]] == [
        ("paper+comp", "paper", False, True), ("dcm+comp", "dcm", False, True)]
    assert all(s["forked"] for s in doc["series"])
    assert (out / "out" / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_modes_sweep_paper_comp_is_the_default_sweeps_comp_on(swept, swept_modes):
    default = json.loads((swept[1] / "sweep.json").read_text())["series"]
    modes = json.loads((swept_modes[1] / "out" / "sweep.json").read_text())["series"]
    assert [s for s in modes if s["mode"] == "paper+comp"] == [s for s in default if s["comp"]]


def test_modes_sweep_ran_dcm_with_the_dcm_balance(built, swept_modes):
    """The dcm series' last run, forked, is a plain biped-inproc --balance dcm
    run; the paper's balance at that force is another run."""
    _, out = swept_modes
    dcm = next(s for s in json.loads((out / "out" / "sweep.json").read_text())["series"] if s["mode"] == "dcm+comp")
    force = dcm["runs"]
    forked = out / "keep" / "onset_1.8000-dcm" / "on+" / str(force)
    reps = {}
    for balance in ("dcm", "paper"):
        d = out / f"direct-{balance}"
        d.mkdir()
        r = subprocess.run([str(built.INPROC_BIN), "--out", str(d), "--duration", repr(1.8 + 0.2 + 4.0),
                            "--push-start", "1.8", "--push-duration", "0.2", "--mode", "walk", "--quiet",
                            "--end-on-fall", "--push", str(force), "--comp", "on", "--balance", balance],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        reps[balance] = json.loads((d / "plant.json").read_text())
    got = json.loads((forked / "plant.json").read_text())
    assert (got["fell"], got["fall_time_s"]) == (reps["dcm"]["fell"], reps["dcm"]["fall_time_s"])
    _same_run(forked, out / "direct-dcm")
    assert got["base_x_final_m"] != reps["paper"]["base_x_final_m"]


def test_default_modes_write_todays_table_to_the_byte(swept, tmp_path):
    out = tmp_path / "s"
    assert cli.main(["sweep", "--out", str(out), "--onset", "1.8", "--max-force", "16", "--no-pulls",
                     "--modes", "paper,paper+comp"]) == 0
    assert (out / "sweep.md").read_bytes() == (swept[1] / "sweep.md").read_bytes()
    assert json.loads((out / "sweep.json").read_text())["table"] == \
        json.loads((swept[1] / "sweep.json").read_text())["table"]


def test_without_a_shared_prefix_a_walks_plain_runs_keep_its_balance_and_stepping(built, tmp_path):
    log = tmp_path / "calls"
    fake = tmp_path / "inproc"
    fake.write_text(f"#!/bin/sh\necho \"$*\" >> {log}\ncase \"$*\" in *--scan*) exit 5;; esac\n"
                    f"exec {built.INPROC_BIN} \"$@\"\n")
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    series = [sweep.Series(1.8, True, 1, "dcm", True)]
    plain = sweep.run_onset(1.8, series, 2, 0.2, 1.0, fake)
    forked = sweep.run_onset(1.8, series, 2, 0.2, 1.0, built.INPROC_BIN)
    assert not plain[0].forked and forked[0].forked and plain[0].mode == "dcm+stepping+comp"
    assert (plain[0].max_survived_n, plain[0].first_fall_n, plain[0].fall_time_s) == \
        (forked[0].max_survived_n, forked[0].first_fall_n, forked[0].fall_time_s)
    calls = log.read_text().splitlines()
    assert len(calls) == 1 + plain[0].runs
    assert all("--balance dcm" in c and "--stepping on" in c for c in calls)


def test_progress_names_the_mode(built):
    progress = io.StringIO()
    rs = sweep.sweep([1.8], 2, 0.2, 1.0, 1, pulls=False, progress=progress,
                     modes=sweep.parse_modes("dcm+stepping+comp"))
    assert [r.mode for r in rs] == ["dcm+stepping+comp"]
    assert "onset 1.800 s, dcm+stepping+comp, push: survives" in progress.getvalue()


def test_modes_table_marks_invalid_runs_and_says_what_the_compensator_is_worth():
    def res(mode, sign, reps):
        m = sweep.parse_mode(mode)
        return sweep.series_result(sweep.Series(1.8, m.comp, sign, m.balance, m.stepping), reps, 40, True)
    modes = sweep.parse_modes("dcm,dcm+comp,paper+comp")
    results = [res("dcm", 1, [_rep()] * 2 + [_rep(fell=True)]), res("dcm", -1, [_rep()] * 4 + [_rep(fell=True)]),
               res("dcm+comp", 1, [_rep()] * 3 + [_rep(valid=False, reasons=["pad_bottomed"])]),
               res("dcm+comp", -1, [_rep()] * 40), res("paper+comp", 1, [_rep(fell=True)]),
               res("paper+comp", -1, [_rep()] * 5 + [_rep(fell=True)])]
    rows = sweep.mode_table(results)
    worth = sweep.worth_table(rows, modes)
    assert worth == [{"onset_s": 1.8, "push_dcm_ratio": 1.5, "pull_dcm_ratio": 10.0}]
    md = sweep.modes_markdown(rows, worth, modes, 40)
    assert ("| onset (s) | push, dcm (N) | push, dcm+comp (N) | push, paper+comp (N) | pull, dcm (N) | "
            "pull, dcm+comp (N) | pull, paper+comp (N) |\n") in md
    assert "| 1.8000 | 2 | 3 † | 0 | 4 | ≥ 40 | 5 |\n" in md and "left the plant's model" in md
    assert "What the compensator is worth" in md
    assert "| onset (s) | push, dcm | pull, dcm |\n|---|---|---|\n| 1.8000 | 1.5 | 10.0 |\n" in md


def test_the_paper_robot_of_a_study_is_the_scenarios_whole_setting(built, tmp_path, monkeypatch):
    """A paper scenario's gait and its rows set by name reach every study
    run (sweep and tradeoff take robot_args), after the keys they override."""
    from biped_hil.config import scenario
    text = (scenario.SCENARIOS / "paper.toml").read_text()
    text = re.sub(r"(?m)^base_height_m = .*$", "base_height_m = 0.55", text)
    assert "base_height_m = 0.55" in text
    text += "\n[controller.set]\nzmp_comp.dz_max_m = 0.04\n"
    (tmp_path / "paper.toml").write_text(text)
    real_load = scenario.load
    monkeypatch.setattr(scenario, "load", lambda name: real_load(str(tmp_path / "paper.toml")))
    args = list(sweep.robot_args("paper"))
    assert args[args.index("--base-height") + 1] == "0.55"
    assert args[-2:] == ["--set", "zmp_comp.dz_max_m=0.04"]
    assert args.index("--comp-lift") < args.index("--set")


def test_the_paper_foot_sweep_runs_the_papers_robot(built, tmp_path):
    """--foot paper: every run gets the paper's sole (plant and node) and its
    base impedance and compensator setting; the report says which foot."""
    args = sweep.robot_args("paper")
    assert "sole_toe_m=0.1" in " ".join(args) and "--foot-boundary" in args and "--comp-lift" in args
    assert "--mode" not in args and sweep.robot_args("centred") == ()
    out = tmp_path / "pf"
    rc = cli.main(["sweep", "--out", str(out), "--onset", "1.8", "--max-force", "6", "--no-pulls",
                   "--foot", "paper", "--keep-runs", str(tmp_path / "kept")])
    assert rc == 0
    assert json.loads((out / "sweep.json").read_text())["foot"] == "paper"
    assert "the paper's foot" in (out / "sweep.md").read_text()
    plant = json.loads(next((tmp_path / "kept").rglob("plant.json")).read_text())
    assert (plant["geometry"]["sole_heel_m"], plant["geometry"]["sole_toe_m"]) == (0.0, 0.1)


NOISY = ROOT / "scenarios" / "faults" / "noisy_delayed.toml"


def test_a_faults_mode_runs_under_the_plan_in_a_task_of_its_own():
    modes = sweep.parse_modes("dcm+stepping+comp,dcm+comp+stepping+faults")
    assert [m.name for m in modes] == ["dcm+stepping+comp", "dcm+stepping+comp+faults"]
    assert modes[1].clean == modes[0]
    plan = ("--param", "sensor_delay_cycles=1")
    got = sweep.tasks([1.8], modes, fault_args=plan)
    assert [[(s.mode, s.robot) for s in t] for t in got] == [
        [("dcm+stepping+comp", ())] * 2, [("dcm+stepping+comp+faults", plan)] * 2]
    assert sweep.keep_dir(1.8, "dcm", True, True) == "onset_1.8000-dcm+stepping+faults"


@pytest.mark.parametrize("args,words", [
    (["--modes", "dcm+faults"], "--modes dcm+faults needs --faults FILE.toml"),
    (["--modes", "dcm", "--faults", str(NOISY)], "--faults applies to the +faults modes"),
    (["--modes", "dcm+faults", "--faults", "/no/such.toml"], "--faults: no fault file /no/such.toml"),
])
def test_a_faults_mode_and_its_plan_come_together(tmp_path, args, words, capsys):
    assert cli.main(["sweep", "--out", str(tmp_path / "s"), *args]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and words in err, err
    assert not (tmp_path / "s").exists()


def test_a_sweep_under_the_plan_reports_it_beside_the_clean_mode(built, tmp_path):
    out, kept = tmp_path / "s", tmp_path / "runs"
    assert cli.main(["sweep", "--out", str(out), "--onset", "1.8", "--max-force", "3", "--after", "1",
                     "--modes", "dcm+stepping+comp,dcm+stepping+comp+faults", "--faults", str(NOISY),
                     "--keep-runs", str(kept)]) == 0
    doc = json.loads((out / "sweep.json").read_text())
    assert doc["faults_plan"] == str(NOISY)
    row, = doc["under_faults"]
    assert row["push_dcm+stepping+comp+faults_ratio"] == 1.0 and row["pull_dcm+stepping+comp+faults_ratio"] == 1.0
    assert "## Under the fault plan" in (out / "sweep.md").read_text()
    # The +faults runs ran under the plan: the same push, other truth (the noise, the latency).
    clean, noisy = (kept / sweep.keep_dir(1.8, "dcm", True, f) / "on+" / "1" / "truth.csv" for f in (False, True))
    assert clean.read_bytes() != noisy.read_bytes()
