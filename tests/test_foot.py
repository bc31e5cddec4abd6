"""The foot as one setting of the robot (docs/model.md, "The foot"): the
plant and the node get the same sole and boundary, so the node's sensed ZMP
is the plant's true one within its error on both feet; a foot that cannot
be is refused in one line (exit 2) before anything starts."""
import json

import numpy as np
import pytest

from biped_hil.judge import trace
from biped_hil import cli
from biped_hil.config import foot, scenario
from biped_hil.report import paper
from biped_hil.run import session

from conftest import run

# The sensed ZMP against the truth's while walking (docs/estimation.md): at a
# lift-off or a landing the other foot's last 2 N, which the sensing drops,
# move the truth by up to 2 N / 150 N of the stride.
TYPICAL_ERR_M = 1e-3
WALKING_ERR_M = 3e-3


@pytest.fixture(scope="module", params=["centred", "paper"])
def pushed(built, request, tmp_path_factory):
    sc = scenario.load("paper")
    sc.override_foot(request.param)
    out = tmp_path_factory.mktemp(request.param)
    s = session.run(session.Request(scenario=sc, out=out, duration_s=3.0, push_n=15.0, quiet=True))
    return request.param, out, s


def test_the_plant_and_the_node_run_on_the_same_foot(pushed):
    name, out, s = pushed
    f = foot.FEET[name]
    assert s["foot"] == f.as_dict()
    g = json.loads((out / "plant.json").read_text())["geometry"]
    assert (g["sole_heel_m"], g["sole_toe_m"]) == (f.heel_m, f.toe_m)


def test_the_sensed_zmp_is_the_true_one_on_either_foot(pushed):
    name, out, s = pushed
    tr = trace.load_trace(out)
    n = min(len(tr.t), len(tr.truth))
    ok = tr.ss[:n] & ~np.isnan(tr.zmp_rel_m[:n]) & ~np.isnan(tr.true_zmp_rel_m[:n])
    err = tr.zmp_rel_m[:n][ok] - tr.true_zmp_rel_m[:n][ok]
    assert ok.sum() > 1000
    assert np.percentile(np.abs(err), 99) < TYPICAL_ERR_M, f"{name}: {np.percentile(np.abs(err), 99):.2e} m"
    assert np.max(np.abs(err)) < WALKING_ERR_M, f"{name}: {np.max(np.abs(err)):.2e} m"
    # The push takes it past the boundary, on either foot, where the node's band is the foot's.
    assert s["zmp_true_max_m"] > foot.FEET[name].boundary_m


def test_the_node_takes_the_foot_by_its_own_rule(built):
    ok = run([built.FW_BIN, "--check", *foot.FEET["paper"].node_args()])
    assert ok.returncode == 0, ok.stderr
    for args, needle in ((["--foot-toe", "0.3"], "--foot-toe (fw_app.foot.toe_m) needs 0.03..0.2 m"),
                         (["--foot-heel", "0", "--foot-toe", "0.05"], "a sole of 0.06..0.25 m"),
                         (["--foot-heel", "0", "--foot-toe", "0.1", "--foot-boundary", "0.095"],
                          "--foot-boundary needs 0.005..0.090 m")):
        for binary, extra in ((built.FW_BIN, ["--check"]), (built.INPROC_BIN, ["--out", "/nonexistent"])):
            r = run([binary, *extra, *args])
            assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


@pytest.mark.parametrize("robot,needle", [
    ("toe_m = 0.3", "robot.toe_m needs 0.03..0.2 m"),
    ("foot = \"paper\"\nboundary_m = 0.099", "robot.boundary_m needs 0.005..0.090 m"),
    ("heel_m = 0.0\ntoe_m = 0.04", "robot.heel_m + robot.toe_m needs a sole of 0.06..0.25 m"),
    ("foot = \"round\"", "'robot.foot' must be one of centred, paper"),
    ("ankle_m = 0.1", "unknown key 'robot.ankle_m'"),
])
def test_a_foot_that_cannot_be_exits_2_in_one_line(built, tmp_path, capsys, robot, needle):
    path = tmp_path / "bad.toml"
    path.write_text(f"format = 1\n[controller]\nmode = \"walk\"\n[robot]\n{robot}\n")
    rc = cli.main(["run", "--scenario", str(path), "--out", str(tmp_path / "out"), "--transport", "inprocess"])
    err = capsys.readouterr().err
    assert rc == 2 and needle in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_the_sole_is_the_foots_not_a_plant_parameter(built, capsys, tmp_path):
    rc = cli.main(["run", "--scenario", "walk", "--param", "sole_toe_m=0.1", "--out", str(tmp_path / "o"),
                   "--transport", "inprocess"])
    assert rc == 2 and "the sole is the foot's, set with --foot" in capsys.readouterr().err
