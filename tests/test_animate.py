"""biped-hil animate: the stick-figure animation of a session, in-process.

The file has one frame per 1/25 s of playback and the size of the figure;
a frame drawn while the push acts shows its arrow, and one drawn before
does not."""
import json
import subprocess
import sys

import numpy as np
import pytest

from biped_hil.report import animate
from biped_hil.config import scenario
from biped_hil.run import session
from biped_hil.paths import ROOT

PUSH_RED = (214, 39, 40)       # matplotlib's tab:red, the arrow's colour


@pytest.fixture(scope="module")
def pushed(built, tmp_path_factory):
    """+20 N at 1.8-2.0 s, cut at 2.2 s: the push and a little after."""
    out = tmp_path_factory.mktemp("animate") / "push20"
    session.run(session.Request(scenario=scenario.load("push20"), out=out, transport="inprocess",
                                duration_s=2.2, quiet=True))
    return out


def _red_pixels(anim) -> int:
    anim.fig.canvas.draw()
    rgb = np.asarray(anim.fig.canvas.buffer_rgba())[..., :3]
    return int(np.sum(np.all(rgb == PUSH_RED, axis=-1)))


def test_a_frame_during_the_push_shows_the_arrow(pushed):
    run = animate.load(pushed)
    anim = animate.Animator(run)
    try:
        before = int(np.searchsorted(run.t, 1.0))
        during = int(np.searchsorted(run.t, 1.9))
        assert run.truth["push_fx"][during] == pytest.approx(20.0)
        anim.draw(before)
        assert not anim.push.get_visible()
        quiet = _red_pixels(anim)          # the legend's sample of the arrow only
        anim.draw(during)
        assert anim.push.get_visible()
        # 20 N at 1 cm per newton: a 20 cm arrow, about 100 pixels long at
        # this view's scale and 3 wide where it is not anti-aliased.
        assert _red_pixels(anim) > quiet + 200
        assert "push +20 N" in anim.text.get_text()
    finally:
        anim.close()


def test_the_gif_has_a_frame_per_25th_of_a_second(pushed, tmp_path):
    from PIL import Image
    path = tmp_path / "walk.gif"
    r = subprocess.run([sys.executable, "-m", "biped_hil.cli", "animate", str(pushed), "--format", "gif",
                        "--speed", "2", "-o", str(path), "--quiet"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    run = animate.load(pushed)
    expected = len(animate.frame_cycles(run, 2.0))
    # 2.2 s played at twice real time, 25 frames a second.
    assert expected == int(2.2 / 2.0 * animate.FPS) + 1
    with Image.open(path) as im:
        assert im.n_frames == expected
        assert im.size == (900, 600)
    assert 50_000 < path.stat().st_size < 20_000_000
    assert f"({expected} frames" in r.stdout


def test_a_folder_without_a_session_is_refused(tmp_path):
    r = subprocess.run([sys.executable, "-m", "biped_hil.cli", "animate", str(tmp_path)],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2
    assert "truth.csv is missing" in r.stderr and "biped-hil run --out DIR" in r.stderr


def test_a_bad_speed_is_refused(pushed):
    r = subprocess.run([sys.executable, "-m", "biped_hil.cli", "animate", str(pushed), "--speed", "0"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2 and "--speed needs 0.05..20" in r.stderr


def test_plant_json_carries_the_geometry(pushed):
    g = json.loads((pushed / "plant.json").read_text())["geometry"]
    assert g["thigh_len_m"] == pytest.approx(0.3) and g["pad_thickness_m"] == pytest.approx(0.01)
