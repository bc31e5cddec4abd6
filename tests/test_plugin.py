"""The biped_hil pytest plugin, tested with pytester as a user would meet
it: its options, its one-line refusals, a failing in-process test's
report, JUnit XML, and the reference in docs/writing-tests.md. Each run
is a pytest of its own (runpytest_subprocess): the plugin comes in
through its entry point, as it does for a user. The VM path is
tests/test_plugin_vm.py."""
import shutil
import xml.etree.ElementTree as ET

import pytest

from biped_hil import paths
from biped_hil.testing import plugin, reference

pytestmark = pytest.mark.usefixtures("built")

SHORT_STAND = 'scenario="stand", duration_s=0.3, transport="inprocess"'


def _run(pytester, *args):
    return pytester.runpytest_subprocess("-p", "no:cacheprovider", *args, timeout=600)


def _one_line_error(result, *words):
    """A refusal is one line on stderr (pytest's 'ERROR: ' prefix) naming the fix."""
    lines = [line for line in result.stderr.lines if line.strip()]
    assert len(lines) == 1, result.stderr.lines
    assert all(w in lines[0] for w in words), lines[0]


def test_every_option_is_in_pytests_help(pytester):
    result = _run(pytester, "--help")
    assert result.ret == 0
    text = result.stdout.str()
    assert "HIL sessions of the biped node and plant" in text
    assert all(flag in text for flag, _ in plugin.OPTIONS) and "--biped-vm-report" not in text


@pytest.mark.parametrize("args, words", [
    (["--biped-node", "arm"], ["--biped-node arm", "host or m4"]),
    (["--biped-transport", "udp"], ["--biped-transport udp", "socketcan or inprocess"]),
    (["--biped-node", "m4", "--biped-transport", "inprocess"], ["m4", "drop --biped-transport inprocess"]),
])
def test_a_bad_option_fails_with_one_line_naming_the_fix(pytester, args, words):
    pytester.makepyfile("def test_nothing():\n    pass\n")
    result = _run(pytester, *args)
    assert result.ret == pytest.ExitCode.USAGE_ERROR
    _one_line_error(result, *words)


def _fake_root(tmp_path, with_dbc: bool):
    root = tmp_path / "checkout"
    (root / "protocol").mkdir(parents=True)
    if with_dbc:
        shutil.copy(paths.DBC, root / "protocol" / "biped.dbc")
    return root


@pytest.mark.parametrize("with_dbc, words", [(True, ["missing", "run 'make' in"]),
                                             (False, ["no project checkout", "--biped-root"])])
def test_a_missing_build_fails_with_one_line_naming_the_fix(pytester, tmp_path, with_dbc, words):
    pytester.makepyfile(f"import pytest\n\n@pytest.mark.hil({SHORT_STAND})\ndef test_it(hil):\n    pass\n")
    result = _run(pytester, "--biped-root", str(_fake_root(tmp_path, with_dbc)), "-q")
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines([f"*biped-hil: *{words[0]}*{words[1]}*"])


def test_an_unknown_session_option_fails_the_test_with_one_line(pytester):
    pytester.makepyfile("def test_it(hil_session):\n    hil_session(colour='red')\n")
    result = _run(pytester, "-q")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*biped-hil: unknown session option colour; the options: *scenario*"])


def test_a_missing_interface_fails_a_test_that_opens_the_bus_itself(pytester):
    pytester.makepyfile("def test_it(hil_bus):\n    hil_bus()\n")
    result = _run(pytester, "-q", "--biped-iface", "vcan9")
    result.assert_outcomes(errors=1)
    result.stdout.fnmatch_lines(["*no CAN FD interface 'vcan9' here*make vcan*"])


FAILING = f'''
import pytest

@pytest.mark.hil({SHORT_STAND})
def test_it_waits_and_then_fails(hil):
    status = hil.wait_for("FW_STATUS", lambda s: s["st_cycle"] >= 20, cycles=100)
    assert status.cycle >= 20
    assert hil.summary()["fell"], "the robot did not fall"
'''


def test_a_failing_test_reports_the_sessions_frames_figures_and_files(pytester):
    pytester.makepyfile(FAILING)
    xml = pytester.path / "junit.xml"
    result = _run(pytester, "-q", f"--junitxml={xml}", f"--basetemp={pytester.path / 'tmp'}")
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines([
        "*the robot did not fall*", "*biped-hil session 0*", "session *: node host, inprocess, scenario stand",
        "summary: duration_s 0.3, fell False*", "truth.csv: */truth.csv", "bus.log:   */bus.log",
        "the last 20 frames:", "*cycle *0x* FW_STATUS *st_state=*"])
    case = ET.parse(xml).getroot().find(".//testcase")
    assert case.find("failure") is not None
    props = {p.get("name"): p.get("value") for p in case.iter("property")}
    kept = props["biped_hil_session_0"]
    assert (pytester.path / "tmp").exists() and shutil.os.path.exists(f"{kept}/truth.csv")


PASSING = f'''
import pytest

@pytest.mark.hil({SHORT_STAND})
def test_it(hil):
    hil.wait_for("FW_STATUS", cycles=50)
    assert hil.options.transport == "inprocess" and not hil.summary()["fell"]
    print("OUT", hil.out)
'''


@pytest.mark.parametrize("keep", [False, True])
def test_a_passed_tests_folder_goes_unless_biped_keep(pytester, keep):
    pytester.makepyfile(PASSING)
    result = _run(pytester, "-q", "-s", *(["--biped-keep"] if keep else []))
    result.assert_outcomes(passed=1)
    out = next(line.split(" ", 1)[1] for line in result.stdout.lines if line.startswith("OUT "))
    assert shutil.os.path.exists(out) == keep


def test_biped_transport_sets_the_default_a_marker_can_override(pytester):
    pytester.makepyfile('''
import pytest

@pytest.mark.hil(scenario="stand", duration_s=0.2)
def test_default(hil):
    assert hil.options.transport == "inprocess" and hil.options.node == "host"
    assert hil.options.iface == "vcan7"
''')
    result = _run(pytester, "-q", "--biped-transport", "inprocess", "--biped-iface", "vcan7")
    result.assert_outcomes(passed=1)


def test_the_docs_carry_the_reference_from_the_docstrings():
    doc = (paths.ROOT / "docs" / "writing-tests.md").read_text()
    assert reference.doc_section(doc) == reference.markdown(), \
        "docs/writing-tests.md's reference is stale: run .venv/bin/python -m biped_hil.testing.reference --write"


def test_every_public_member_of_the_handle_has_a_docstring():
    from biped_hil.testing import Hil
    bare = [n for n, v in vars(Hil).items() if not n.startswith("_")
            and not reference._doc(v.fget if isinstance(v, property) else getattr(v, "__func__", v))]
    assert not bare, bare
