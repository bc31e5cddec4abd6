"""biped-hil campaign and sweep --scheduler: the same sessions on a local
process pool and on a Dask cluster (a LocalCluster on 127.0.0.1 started
here, two worker processes) give the same tables; the campaign's files
agree with what ran; bad campaign files are refused with exit 2 before
anything runs, an unreachable scheduler and a failing session with exit
4, and in no failure is a results.csv left behind.
"""
import csv
import json
import os
import signal
import subprocess
import time

import distributed
import pytest

from biped_hil.studies import campaign
from biped_hil import cli

from conftest import ROOT, run

HIL = ROOT / ".venv" / "bin" / "biped-hil"
EXAMPLE = ROOT / "scenarios" / "campaigns" / "example.toml"
EXAMPLE_RANDOM = ROOT / "scenarios" / "campaigns" / "example_random.toml"
# Loopback only; port 9 (discard) has no scheduler behind it.
UNREACHABLE = "tcp://127.0.0.1:9"


@pytest.fixture(scope="module")
def scheduler(built):
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0") as cluster:
        workers = cluster.scheduler_info["workers"]
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert len(workers) == 2 and all(w.startswith("tcp://127.0.0.1:") for w in workers)
        yield cluster.scheduler_address


def _campaign(out, *extra, file=EXAMPLE):
    return run([HIL, "campaign", file, "--out", out, *extra])


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def on_dask(scheduler, tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign-dask")
    return _campaign(out, "--scheduler", scheduler), out


@pytest.fixture(scope="module")
def on_pool(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign-pool")
    return _campaign(out, "--jobs", "2"), out


def test_campaign_on_a_dask_cluster_writes_one_row_per_session(on_dask):
    r, out = on_dask
    assert r.returncode == 0, r.stderr
    assert "on the Dask cluster at tcp://127.0.0.1:" in r.stderr and "16/16 sessions" in r.stderr
    rows = _rows(out / "results.csv")
    assert [int(x["session"]) for x in rows] == list(range(16))
    assert list(rows[0])[:7] == ["session", "push_n", "push_start_s", "comp", "fell", "fall_reason", "fall_time_s"]
    # The grid in file order, the first axis slowest.
    assert [(x["push_n"], x["push_start_s"], x["comp"]) for x in rows[:3]] == [
        ("12.0", "1.8", "True"), ("12.0", "1.8", "False"), ("12.0", "2.125", "True")]
    assert {x["push_n"] for x in rows} == {"12.0", "16.0", "20.0", "24.0"}
    for x in rows:
        assert x["fell"] in ("True", "False")
        assert (x["fell"] == "True") == bool(x["fall_reason"]) == bool(x["fall_time_s"])
        assert "sim_time_s" in x and "fw_cycles" in x and "wall_s" not in x
    # Below the paper's +15 N nothing falls; +24 N (beyond the paper's +20 N) topples the walk without compensation.
    assert all(x["fell"] == "False" for x in rows if x["push_n"] == "12.0")
    assert all(x["fell"] == "True" for x in rows if x["push_n"] == "24.0" and x["comp"] == "False")
    assert not (out / "results.partial.csv").exists()
    assert "fell by push_n" in r.stdout and "results.csv" in r.stdout


def test_a_row_is_what_the_binary_says_for_those_overrides(built, on_dask, tmp_path):
    row = _rows(on_dask[1] / "results.csv")[15]
    assert (row["push_n"], row["push_start_s"], row["comp"]) == ("24.0", "2.125", "False")
    r = run([built.INPROC_BIN, "--out", tmp_path, "--duration", "4", "--push", "24",
             "--push-start", "2.125", "--push-duration", "0.2", "--mode", "walk", "--comp", "off",
             "--quiet", "--end-on-fall"])
    assert r.returncode == 0, r.stderr
    plant = json.loads((tmp_path / "plant.json").read_text())
    assert row["fell"] == str(plant["fell"]) and int(row["cycles"]) == plant["cycles"]
    if plant["fell"]:
        assert row["fall_reason"] == plant["fall_reason"] and float(row["fall_time_s"]) == plant["fall_time_s"]


def test_campaign_json_and_plot(on_dask):
    r, out = on_dask
    doc = json.loads((out / "campaign.json").read_text())
    rows = _rows(out / "results.csv")
    assert doc["design"] == "grid" and doc["scenario"] == "walk" and doc["duration_s"] == 4.0
    assert doc["axes"] == {"push_n": [12.0, 16.0, 20.0, 24.0], "push_start_s": [1.8, 2.125], "comp": [True, False]}
    assert doc["sessions"] == 16 and doc["fell"] == sum(x["fell"] == "True" for x in rows)
    assert doc["columns"] == list(rows[0])
    assert sum(g["sessions"] for g in doc["by_axis"]["comp"]) == 16
    assert len(doc["builds"]) == 1 and doc["wall_s"] > 0
    png = (out / "campaign.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000


def test_the_local_pool_gives_the_same_table(on_dask, on_pool):
    r, out = on_pool
    assert r.returncode == 0, r.stderr
    assert "on a local pool of 2" in r.stderr
    assert (out / "results.csv").read_bytes() == (on_dask[1] / "results.csv").read_bytes()


def test_sweep_on_a_dask_cluster_matches_the_local_pool(scheduler, tmp_path):
    tables = []
    for where in (["--scheduler", scheduler], ["--jobs", "2"]):
        out = tmp_path / where[0].strip("-")
        r = run([HIL, "sweep", "--out", out, "--onset", "1.8", "--no-pulls", "--max-force", "3", "--after", "0.5",
                 *where])
        assert r.returncode == 0, r.stderr
        assert ("on the Dask cluster at" in r.stderr) == (where[0] == "--scheduler")
        doc = json.loads((out / "sweep.json").read_text())
        tables.append((doc["table"], doc["series"]))
    assert tables[0] == tables[1]
    assert tables[0][0] == [{"onset_s": 1.8, "push_off_n": 3, "push_on_n": 3, "push_ratio": 1.0}]


@pytest.mark.parametrize("cmd", ["campaign", "sweep"])
def test_an_unreachable_scheduler_is_one_line_and_exit_4(built, tmp_path, cmd):
    out = tmp_path / "out"
    out.mkdir()
    if cmd == "campaign":
        (out / "results.csv").write_text("an earlier run's\n")
    args = ([EXAMPLE, "--out", out] if cmd == "campaign"
            else ["--out", out, "--onset", "1.8", "--no-pulls", "--max-force", "2"])
    t0 = time.monotonic()
    r = run([HIL, cmd, *args, "--scheduler", UNREACHABLE])
    assert time.monotonic() - t0 < 12
    assert r.returncode == 4
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and f"cannot reach the Dask scheduler at {UNREACHABLE}" in lines[0]
    assert not (out / "results.csv").exists() and not (out / "sweep.json").exists()


def test_a_failing_session_stops_the_campaign_and_leaves_only_the_partial_table(built, tmp_path):
    """The plant refuses a knee outside its stops: the first session has run, the second fails."""
    f = tmp_path / "knee.toml"
    f.write_text('format = 1\nscenario = "walk"\nduration_s = 1.0\n[axes]\nq0_knee_l_rad = [0.6, 3.1, 0.6]\n')
    out = tmp_path / "out"
    r = _campaign(out, "--jobs", "1", file=f)
    assert r.returncode == 4
    last = r.stderr.strip().splitlines()[-1]
    assert "campaign failed at session 1 (q0_knee_l_rad=3.1)" in last and "joint stops" in last
    assert "results.partial.csv" in last
    assert not (out / "results.csv").exists()
    assert [x["session"] for x in _rows(out / "results.partial.csv")] == ["0"]


def test_the_binary_is_found_where_the_session_runs(built, tmp_path):
    """BIPED_HIL_INPROC names the binary for the pool's processes (and a Dask worker's)."""
    env = {**os.environ, "BIPED_HIL_INPROC": "/bin/false"}
    r = run([HIL, "campaign", EXAMPLE, "--out", tmp_path], env=env)
    assert r.returncode == 4
    assert "false exited 1" in r.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "results.csv").exists()


def test_ctrl_c_leaves_only_the_partial_table(built, tmp_path):
    f = tmp_path / "long.toml"
    f.write_text('format = 1\nscenario = "walk"\nduration_s = 1.0\nsamples = 400\nseed = 1\n'
                 '[axes]\npush_n = {min = 0.0, max = 5.0}\n')
    proc = subprocess.Popen([str(HIL), "campaign", str(f), "--out", str(tmp_path), "--jobs", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (tmp_path / "results.partial.csv").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130
    assert "interrupted" in err and "results.partial.csv" in err.strip().splitlines()[-1]
    assert not (tmp_path / "results.csv").exists()
    assert 0 < len(_rows(tmp_path / "results.partial.csv")) < 400


BASE = 'format = 1\nscenario = "walk"\nduration_s = 2.0\n'


@pytest.mark.parametrize("body,key", [
    (BASE + 'bogus = 1\n[axes]\npush_n = [1.0]\n', "'bogus'"),
    (BASE + '[axes]\npush_nn = [1.0]\n', "'axes.push_nn'"),
    (BASE + '[axes]\nfrictio_mu = [0.5]\n', "'axes.frictio_mu'"),
    (BASE + '[axes]\nsole_toe_m = [0.1]\n', "'axes.sole_toe_m': the sole is the foot's"),
    (BASE + '[axes]\npush_n = ["ten"]\n', "'axes.push_n[0]'"),
    (BASE + '[axes]\npush_n = [10.0, 1500.0]\n', "'axes.push_n[1]'"),
    (BASE + '[axes]\nfriction_mu = [11.0]\n', "'axes.friction_mu[0]'"),
    (BASE + '[axes]\nnoise_seed = [-1]\n', "'axes.noise_seed[0]'"),
    (BASE + '[axes]\ncomp = [1]\n', "'axes.comp[0]'"),
    (BASE + '[axes]\nmode = ["run"]\n', "'axes.mode[0]'"),
    (BASE + '[axes]\npush_duration_s = [-0.2]\n', "'axes.push_duration_s[0]'"),
    (BASE + '[axes]\npush_n = []\n', "'axes.push_n'"),
    (BASE + '[axes]\npush_n = 10.0\n', "'axes.push_n'"),
    (BASE + '[axes]\npush_n = {min = 1.0, max = 5.0}\n', "'axes.push_n'"),
    (BASE + 'samples = 4\nseed = 1\n[axes]\nfriction_mu = {min = 0.5, max = 20.0}\n', "'axes.friction_mu.max'"),
    (BASE + 'samples = 4\nseed = 1\n[axes]\npush_n = {min = 5.0, max = 1.0}\n', "'axes.push_n'"),
    (BASE + 'samples = 4\nseed = 1\n[axes]\npush_n = {min = 1.0, mean = 2.0}\n', "'axes.push_n.mean'"),
    (BASE + 'samples = 4\n[axes]\npush_n = [1.0]\n', "'samples'"),
    (BASE + 'samples = 0\nseed = 1\n[axes]\npush_n = [1.0]\n', "'samples'"),
    (BASE + '[axes]\n', "'axes'"),
    ('format = 1\nscenario = "walk"\nduration_s = -1.0\n[axes]\npush_n = [1.0]\n', "'duration_s'"),
    ('format = 1\nscenario = "nowhere"\n[axes]\npush_n = [1.0]\n', "'scenario'"),
    ('format = 1\n[axes]\npush_n = [1.0]\n', "'scenario'"),
    ('scenario = "walk"\n[axes]\npush_n = [1.0]\n', "'format = 1'"),
    (BASE + '[axes]\npush_n = [1.0,\n', "not valid TOML"),
])
def test_bad_campaign_files_exit_2_before_anything_runs(built, tmp_path, capsys, body, key):
    f = tmp_path / "bad.toml"
    f.write_text(body)
    out = tmp_path / "out"
    assert cli.main(["campaign", str(f), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and str(f) in lines[0] and key in lines[0], lines
    assert not out.exists()


def test_a_missing_campaign_file_exits_2(built, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("stale\n")
    assert cli.main(["campaign", str(tmp_path / "none.toml"), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "none.toml" in lines[0] and "no such campaign file" in lines[0]
    assert not (out / "results.csv").exists()


@pytest.mark.parametrize("cmd", ["campaign", "sweep"])
@pytest.mark.parametrize("args", [["--jobs", "-1"], ["--scheduler", "127.0.0.1:8786"], ["--scheduler", "tcp://x"]])
def test_bad_options_exit_2(tmp_path, capsys, cmd, args):
    first = [str(EXAMPLE)] if cmd == "campaign" else []
    assert cli.main([cmd, *first, "--out", str(tmp_path / "o"), *args]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_a_random_campaign_draws_the_same_sessions_from_the_same_seed(built):
    c = campaign.load(EXAMPLE_RANDOM)
    points = c.points()
    assert len(points) == c.samples == 16 and points == campaign.load(EXAMPLE_RANDOM).points()
    assert all(5.0 <= p["push_n"] <= 30.0 and 0.5 <= p["friction_mu"] <= 1.0 for p in points)
    assert {p["noise_seed"] for p in points} <= {1, 2, 3} and {p["comp"] for p in points} == {True, False}
    c.seed += 1
    assert c.points() != points


def test_a_session_carries_every_override(built):
    c = campaign.load(EXAMPLE_RANDOM)
    args = campaign.session_args(c, {"push_n": 12.5, "comp": False, "friction_mu": 0.6, "noise_ft_force_n": 0.5,
                                     "noise_seed": 3})
    joined = " ".join(args)
    assert "--push 12.5" in joined and "--comp off" in joined and "--mode walk" in joined
    assert "--param friction_mu=0.6" in joined and "--param noise_seed=3" in joined
    assert "--duration 4.0" in joined and "--push-start 1.8" in joined


def test_campaign_help():
    r = run([HIL, "campaign", "--help"])
    assert r.returncode == 0 and "results.csv" in r.stdout and "samples" in r.stdout
