"""biped-hil paper and biped-hil demo, in-process (make paper and make demo
run the same code over SocketCAN): the paper's cases on the paper's foot,
Figures 4-9 as PNG files, a report whose tables are the sessions'
summaries and the figures' claims re-measured from truth.csv, and the
demo's two outcomes with its figure."""
import json

import pytest

from biped_hil.judge import trace
from biped_hil import cli
from biped_hil.report import paper, paper_verdict
from biped_hil.config import scenario

FIGS = ("fig4_zmp_walk.png", "fig4b_base_trajectory.png", "fig5_zmp_15n.png", "fig6_zdd_desired_15n.png",
        "fig7_zmp_20n_off.png", "fig8_feet_20n_off.png", "fig9_zmp_20n_on.png")


@pytest.fixture(scope="module")
def made(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    rc = cli.main(["paper", "--transport", "inprocess", "--out", str(out), "--quiet"])
    return rc, out


def test_paper_writes_the_figures_and_the_report(made):
    rc, out = made
    assert rc == 0
    for name in FIGS:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    report = (out / "report.md").read_text()
    for name in FIGS:
        assert f"]({name})" in report
    summaries = json.loads((out / "summaries.json").read_text())
    assert set(summaries) == {c.key for c in paper.CASES}
    for c in paper.CASES:
        s = summaries[c.key]
        assert s["compensation"] == c.comp and s["transport"] == "inprocess"
        assert c.title in report
        assert s["foot"]["name"] == "paper"
    assert "the paper foot" in report and "## The figures' claims" in report and "## The bound" in report
    assert "## The walking height" in report
    # The claims table is the judge's, one row per claim.
    judged = json.loads((out / "judged.json").read_text())
    assert set(judged) == set(summaries)
    for claim in paper_verdict.claims(paper_verdict.judge_all(out, summaries), _traces(out)):
        assert f"| {claim.figure} | {claim.claim} | {claim.measured} |" in report


def _traces(out):
    return {k: trace.load_trace(out / k) for k in ("push15_on", "push15_on_eq13")}


def _judged(out) -> dict:
    return {k: paper_verdict.truth_judge.judge(out / k, paper_verdict.PUSH_START_S, paper_verdict.PUSH_S)
            for k in ("walk", "push15_on", "push15_off", "push20_on", "push20_off")}


def test_fig4_the_undisturbed_walk_stays_inside_the_boundary(made):
    j = _judged(made[1])["walk"]
    assert not j.fell and j.model_valid
    assert j.undisturbed_max_m < j.boundary_m


def test_fig5_the_push_passes_the_boundary_off_the_toe_and_the_planned_lift_lowers_it(made):
    """The paper's setting (scenarios/paper.toml) as measured: +15 N passes
    x_zmp,b either way and stays off the toe; the planned lift lowers the
    true peak (its 3 mm goal is not met: docs/compensator.md, "What takes the
    lift back") and is back inside sooner, and both walk on."""
    j = _judged(made[1])
    off, on = j["push15_off"], j["push15_on"]
    assert off.peak_m > off.boundary_m and off.peak_toe_gap_m >= paper_verdict.OFF_TOE_MIN_M
    assert on.peak_m > on.boundary_m
    assert off.peak_m - on.peak_m >= 0.0015
    assert on.outside_s < off.outside_s
    for v in (on, off):
        assert not v.fell and v.model_valid and v.steps_after_push >= paper_verdict.STEPS_ON


def test_fig6_the_planned_lift_returns_only_after_the_zmp_is_back(made):
    tr = _traces(made[1])
    assert paper_verdict.lift_braked_outside(tr["push15_on"]) == 0
    assert float(tr["push15_on"].zdd_des.max()) > 0.5        # it did lift


def test_fig7_8_plus_20n_without_compensation_reaches_the_toe_and_tips_the_foot(made):
    off = _judged(made[1])["push20_off"]
    assert off.min_toe_point_gap_m <= paper_verdict.AT_TOE_M
    assert off.fell or off.heel_lifted_s > 0.02


def test_fig9_plus_20n_with_compensation_walks_on(made):
    on = _judged(made[1])["push20_on"]
    assert not on.fell and on.model_valid and on.steps_after_push >= paper_verdict.STEPS_ON
    assert on.min_toe_point_gap_m >= paper_verdict.INSIDE_TOE_M


def test_the_paper_robot_walks_at_the_lowest_height_that_shows_the_papers_own_robot(made):
    """The walking height study (docs/compensator.md, "The paper's robot"):
    paper.toml's height is the lowest of the grid whose robot shows the
    paper's figures without compensation, read off that robot alone; below
    it they fail. There the lift lowers the family's peaks more than at the
    gait's own height, and the walk holds the light probe all over its
    cycle, with compensation and without."""
    from biped_hil.studies import lift_height
    rows = [lift_height.Row(**{k: tuple(v) if isinstance(v, list) else v for k, v in r.items()})
            for r in json.loads((made[1] / "heights.json").read_text())]
    chosen = lift_height.paper_height(rows)
    assert chosen == scenario.load("paper").base_height_m
    below = [r for r in rows if r.height_m < chosen]
    assert below and not any(r.uncompensated_figures for r in below)
    at = next(r for r in rows if r.height_m == chosen)
    own = rows[-1]
    assert own.height_m > chosen
    assert at.family_gain_m - own.family_gain_m >= 0.0005
    assert at.falls[2:] == (0, 0)


def test_fig9_holds_in_a_window_of_its_push_that_the_report_gives(made):
    """toe_window: around +20 N the uncompensated foot reaches its toe point
    at some pushes of every onset, and at some of those the compensated one
    does too (the sole limit binds both, docs/compensator.md); the named
    case is inside the window."""
    from biped_hil.studies import toe_window
    from biped_hil.judge import paper_figures as pf
    rows = json.loads((made[1] / "toe_window.json").read_text())
    assert len(rows) == len(toe_window.PUSHES_N) * len(toe_window.ONSETS_S)
    assert "## Fig. 9 around its push" in (made[1] / "report.md").read_text()

    def at_toe(j):
        return j["min_toe_point_gap_m"] <= pf.AT_TOE_M
    assert any(at_toe(r["off"]) and at_toe(r["on"]) for r in rows)
    named = next(r for r in rows if (r["push_n"], r["onset_s"]) == (20.0, 1.8))
    assert at_toe(named["off"]) and named["on"]["min_toe_point_gap_m"] >= pf.INSIDE_TOE_M


def test_the_bound_with_the_knees_is_the_plants_geometry_and_predicts_the_lift_better(made):
    """lift_bound's knees: the two-link knee puts the thighs and shanks where
    the plant has them, and given the planned lift's own dz it predicts that
    run's true ZMP from the uncompensated twin's better than the rigid model
    (docs/compensator.md, "The bound")."""
    import numpy as np
    from biped_hil.config.foot import of_session
    from biped_hil.config.programs import plant_params
    from biped_hil.judge.gait_metrics import ankle_xz
    from biped_hil.judge.truth_judge import read_truth
    from biped_hil.studies import lift_bound
    out = made[1]
    d = read_truth(out / "push15_off" / "truth.csv")
    pp = plant_params()
    for leg in "lr":
        knee = lift_bound.knee_xz((d["base_x"], d["base_z"]), ankle_xz(d, leg, of_session(out / "push15_off")),
                                  pp["thigh_len_m"]["default"], pp["shank_len_m"]["default"])
        assert np.max(np.abs(0.5 * (d["base_x"] + knee[0]) - d[f"thigh_{leg}_x"])) < 2e-4
        assert np.max(np.abs(0.5 * (d["base_z"] + knee[1]) - d[f"thigh_{leg}_z"])) < 2e-4
    err = {k: lift_bound.model_error_m(lift_bound.demand(out / "push15_off", *paper_verdict.BOUND_WINDOW_S, knees=k),
                                       out / "push15_off", out / "push15_on") for k in (False, True)}
    assert err[True] < 0.75 * err[False]


def test_draw_only_redraws_from_the_sessions_and_refuses_an_empty_folder(made, tmp_path, capsys):
    _, out = made
    before = (out / "report.md").read_text()
    assert cli.main(["paper", "--out", str(out), "--draw-only"]) == 0
    assert (out / "report.md").read_text() == before
    assert cli.main(["paper", "--out", str(tmp_path / "none"), "--draw-only"]) == 2
    assert "run without --draw-only" in capsys.readouterr().err
    # A session folder with its summary but an empty bus log: a message, not a traceback.
    import shutil
    torn = tmp_path / "torn"
    shutil.copytree(out, torn)
    (torn / "walk" / "bus.log").write_text("")
    assert cli.main(["paper", "--out", str(torn), "--draw-only"]) == 2
    assert "bus.log" in capsys.readouterr().err


def test_demo_prints_both_outcomes_and_the_figure(made, capsys):
    out = made[1] / "demo"
    assert cli.main(["demo", "--transport", "inprocess", "--out", str(out), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "+20 N, compensation on [inprocess]: walked on" in text
    assert "+20 N, compensation off [inprocess]: FELL" in text
    assert (out / "demo_zmp_20n.png").stat().st_size > 10_000
    assert str(out / "demo_zmp_20n.png") in text


def test_runs_only_and_draw_only_exclude_each_other(tmp_path):
    assert cli.main(["paper", "--out", str(tmp_path), "--runs-only", "--draw-only"]) == 2
    assert cli.main(["demo", "--out", str(tmp_path), "--runs-only", "--draw-only"]) == 2
