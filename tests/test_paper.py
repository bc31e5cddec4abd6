"""biped-hil paper and biped-hil demo, in-process (make paper and make demo
run the same code over SocketCAN): the five cases, Figures 4-9 as PNG
files, a report whose table is the sessions' summaries, and the demo's
two outcomes with its figure."""
import json

import pytest

from biped_hil import cli, paper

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
    # The table says what the sessions found.
    assert summaries["push20_off"]["fell"] and not summaries["push20_on"]["fell"]
    row = next(line for line in report.splitlines() if line.startswith("| +20 N, compensation off"))
    assert "| yes |" in row and summaries["push20_off"]["fall_reason"] in row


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
    _, out = made
    # The demo's sessions are the paper's +20 N pair: draw the demo from them.
    assert cli.main(["demo", "--out", str(out), "--draw-only"]) == 0
    text = capsys.readouterr().out
    assert "+20 N, compensation on [inprocess]: walked on" in text
    assert "+20 N, compensation off [inprocess]: FELL" in text
    assert (out / "demo_zmp_20n.png").stat().st_size > 10_000
    assert str(out / "demo_zmp_20n.png") in text


def test_runs_only_and_draw_only_exclude_each_other(tmp_path):
    assert cli.main(["paper", "--out", str(tmp_path), "--runs-only", "--draw-only"]) == 2
    assert cli.main(["demo", "--out", str(tmp_path), "--runs-only", "--draw-only"]) == 2
