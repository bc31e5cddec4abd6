"""biped-hil tradeoff: the paper's four push outcomes over a grid of the
walking controller's base impedance.

The judge is checked on hand-made figures, one condition at a time, so
each outcome is seen to fail on its own rule; one real grid point (the
default W = 8 rad/s, Z = 1) runs through the command and must give what the
current controller gives there; bad arguments are refused with exit 2 and
one line before anything runs, a missing binary with exit 3.
"""
import contextlib
import copy
import io
import json

import pytest

from biped_hil import cli
from biped_hil.studies import tradeoff


def _run(true_max, fell=False, valid=True, steps=6, pitch=0.03, fall_t=None):
    return {"zmp_max_m": true_max, "zmp_true_max_m": true_max, "fell": fell, "model_valid": valid,
            "model_invalid_reasons": [] if valid else ["pad_bottomed"], "steps_after_push": steps,
            "support_pitch_max_rad": pitch, "fall_time_s": (fall_t or 2.5) if fell else None}


# Every outcome met: the paper's picture.
PAPER = {"6_on": _run(0.030), "15_on": _run(0.040), "15_off": _run(0.042),
         "20_off": _run(0.047, fell=True, pitch=0.2, steps=1), "20_on": _run(0.041, steps=6)}


def _with(**changes):
    runs = copy.deepcopy(PAPER)
    for name, fields in changes.items():
        runs[name].update(fields)
    return tradeoff.judge(runs)["outcomes"]


def _only_fails(outcomes, which):
    assert outcomes == {o: o != which for o in tradeoff.OUTCOMES}


def test_the_papers_picture_meets_all_four():
    j = tradeoff.judge(PAPER)
    assert j["outcomes"] == {"i": True, "ii": True, "iii": True, "iv": True}
    assert j["figures"]["20_off"]["fell"] and j["figures"]["6_on"]["zmp_true_max_m"] == 0.030


def test_i_fails_outside_the_band_only():
    _only_fails(_with(**{"6_on": {"zmp_true_max_m": 0.0351}}), "i")
    assert _with(**{"6_on": {"zmp_true_max_m": 0.035}})["i"]
    _only_fails(_with(**{"6_on": {"zmp_true_max_m": None}}), "i")
    # Inside the band but fallen, or standing outside the plant's model: not the paper's (i).
    _only_fails(_with(**{"6_on": {"fell": True}}), "i")
    _only_fails(_with(**{"6_on": {"model_valid": False}}), "i")


@pytest.mark.parametrize("changes", [
    {"15_on": {"zmp_true_max_m": 0.0425}},                  # the compensated peak not lower
    {"15_on": {"zmp_true_max_m": 0.042}},                   # ... nor when equal
    {"15_on": {"zmp_true_max_m": 0.034}},                   # inside the band
    {"15_off": {"zmp_true_max_m": 0.045}},                  # on the toe
    {"15_off": {"fell": True}},
    {"15_on": {"model_valid": False}},                      # stood outside the model: not survived
])
def test_ii_fails_on_each_of_its_conditions(changes):
    _only_fails(_with(**changes), "ii")


def test_ii_says_why_it_failed():
    runs = copy.deepcopy(PAPER)
    runs["15_on"]["zmp_true_max_m"], runs["15_off"]["zmp_true_max_m"] = 0.047, 0.046
    assert tradeoff.judge(runs)["why"]["ii"] == "4.70 / 4.60: both at the toe, on ≥ off"
    runs["15_off"]["fell"] = True
    assert tradeoff.judge(runs)["why"]["ii"] == "4.70 / fell"


def test_iii_passes_on_a_tip_without_a_fall():
    assert _with(**{"20_off": {"fell": False, "support_pitch_max_rad": 0.06}})["iii"]
    runs = copy.deepcopy(PAPER)
    runs["20_off"].update(fell=False, support_pitch_max_rad=0.06)
    assert tradeoff.judge(runs)["why"]["iii"] == "4.70, tip 0.060 rad"
    _only_fails(_with(**{"20_off": {"fell": False, "support_pitch_max_rad": 0.05}}), "iii")
    _only_fails(_with(**{"20_off": {"zmp_true_max_m": 0.0449}}), "iii")   # fell, but never reached the toe
    # A fall is a fall even where the model gave way on the way down.
    assert _with(**{"20_off": {"model_valid": False}})["iii"]


def test_iv_needs_a_valid_survival_and_five_steps():
    _only_fails(_with(**{"20_on": {"model_valid": False}}), "iv")
    _only_fails(_with(**{"20_on": {"fell": True, "fall_time_s": 3.1}}), "iv")
    _only_fails(_with(**{"20_on": {"steps_after_push": 4}}), "iv")
    assert _with(**{"20_on": {"steps_after_push": 5}})["iv"]


def test_the_choice_most_outcomes_then_nearest_the_default():
    def pt(w, z, met):
        return {"omega_x": w, "zeta": z, "met": met}
    points = [pt(3, 1, 2), pt(12, 0.5, 2), pt(10, 1, 2), pt(8, 3, 1)]
    assert tradeoff.choose(points) == pt(10, 1, 2)
    assert tradeoff.choose(points + [pt(3, 3, 3)]) == pt(3, 3, 3)
    # Halving is as far as doubling: the lower W breaks the tie.
    assert tradeoff.choose([pt(16, 1, 2), pt(4, 1, 2)]) == pt(4, 1, 2)


def test_physical_units():
    assert tradeoff.k0(8) == pytest.approx(11.3 * 64)
    assert tradeoff.b0(8, 1) == pytest.approx(2 * 11.3 * 8)


@pytest.fixture(scope="module")
def default_point(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("tradeoff")
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        rc = cli.main(["tradeoff", "--omega", "8", "--zeta", "1", "--out", str(out), "--jobs", "1"])
    return rc, out, err.getvalue()


def test_the_default_setting_as_the_controller_gives_it(default_point):
    """W 8, Z 1: the ZMP reaches the toe even at +6 N, so (i) and (ii)
    fail; +20 N without compensation falls and with it walks on."""
    rc, out, _ = default_point
    assert rc == 0
    doc = json.loads((out / "tradeoff.json").read_text())
    (p,) = doc["points"]
    assert (p["omega_x"], p["zeta"]) == (8.0, 1.0)
    assert p["outcomes"] == {"i": False, "ii": False, "iii": True, "iv": True}
    runs = p["runs"]
    mm3 = 3e-3
    assert runs["6_on"]["zmp_true_max_m"] == pytest.approx(0.0474, abs=mm3)
    assert runs["6_on"]["zmp_max_m"] == pytest.approx(0.0473, abs=mm3)
    assert runs["15_on"]["zmp_true_max_m"] == pytest.approx(0.0471, abs=mm3)
    assert runs["15_off"]["zmp_true_max_m"] == pytest.approx(0.0451, abs=mm3)
    assert runs["20_off"]["zmp_true_max_m"] == pytest.approx(0.0458, abs=mm3)
    assert runs["20_off"]["fell"] and runs["20_off"]["fall_time_s"] == pytest.approx(2.53, abs=0.1)
    assert runs["20_off"]["support_pitch_max_rad"] > tradeoff.TIP_RAD
    for name in ("6_on", "15_on", "15_off", "20_on"):
        assert runs[name]["outcome"] == "survived"
    assert runs["20_on"]["steps_after_push"] == 7
    assert doc["chosen"] == {"omega_x": 8.0, "zeta": 1.0, "met": 2, "outcomes": p["outcomes"]}


def test_the_outputs_agree_with_the_point(default_point):
    _, out, err = default_point
    md = (out / "tradeoff.md").read_text()
    assert "| 8 | 1 | 723 | 181 | ✗ 4.7" in md and "2/4 **←**" in md
    assert "Closest to the paper: W = 8 rad/s, Z = 1" in md and "it misses (i)" in md
    assert "both at the toe, on ≥ off" in md and "✓ 7 steps" in md
    png = (out / "tradeoff.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    progress = [line for line in err.splitlines() if line.startswith("tradeoff [")]
    assert progress == [progress[0]] and progress[0].startswith("tradeoff [1/1] W 8 rad/s, Z 1: 2/4")


@pytest.mark.parametrize("args,needle", [
    (["--omega", "0.4"], "--omega needs a comma list of numbers in 0.5..20 rad/s"),
    (["--omega", "8,21"], "--omega needs a comma list of numbers in 0.5..20 rad/s"),
    (["--omega", "8,,10"], "--omega needs"),
    (["--omega", "fast"], "--omega needs"),
    (["--zeta", "0.05"], "--zeta needs a comma list of numbers in 0.1..5"),
    (["--zeta", "nan"], "--zeta needs"),
    (["--zeta", "1,6"], "--zeta needs"),
    (["--jobs", "-1"], "--jobs needs"),
])
def test_bad_arguments_exit_2_in_one_line(tmp_path, args, needle, capsys):
    assert cli.main(["tradeoff", "--out", str(tmp_path / "t"), "--quiet", *args]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "t").exists()


def test_out_a_file_exit_2(tmp_path, capsys):
    (tmp_path / "f").write_text("")
    assert cli.main(["tradeoff", "--out", str(tmp_path / "f")]) == 2
    assert "--out" in capsys.readouterr().err


def test_missing_binary_exit_3(tmp_path, capsys):
    rc = cli.main(["tradeoff", "--out", str(tmp_path / "t"), "--binary", str(tmp_path / "nope")])
    assert rc == 3
    err = capsys.readouterr().err
    assert "run make first" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "t").exists()


def test_the_paper_foot_judges_by_its_own_band_and_toe():
    band, toe = tradeoff.limits("paper")
    assert (band, toe) == (0.07, 0.095)
    assert tradeoff.limits("centred") == (0.035, 0.045)
    runs = {n: dict(r) for n, r in PAPER.items()}
    # The centred picture's 15 N maxima sit in the paper foot's band: (ii) fails there.
    assert tradeoff.judge(runs)["outcomes"]["ii"] and not tradeoff.judge(runs, "paper")["outcomes"]["ii"]
