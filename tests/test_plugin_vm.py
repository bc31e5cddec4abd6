"""The plugin's VM path, as a user on a host without CAN meets it: pytest
on a copy of examples/hil_tests (and one test that fails on purpose)
boots one VM, runs the `hil` tests there over vcan0, and reports them
here, JUnit XML and the failure's decoded frames included. On a host with
vcan0 the same run goes without the VM. This is also how `make test` runs
the examples; their M4 run is tests/hil/test_examples_m4.py."""
import shutil
import xml.etree.ElementTree as ET

import pytest

from biped_hil import paths
from biped_hil.run import vm

pytestmark = pytest.mark.usefixtures("built")

FAILS_ON_PURPOSE = '''
import pytest

@pytest.mark.hil(scenario="stand", duration_s=0.5)
def test_fails_on_purpose(hil):
    hil.wait_for("FW_STATUS", cycles=100)
    assert hil.summary()["fell"], "it stood"
'''


def test_the_examples_pass_through_the_plugin_and_a_failure_shows_its_frames(pytester):
    for f in (paths.ROOT / "examples" / "hil_tests").glob("test_*.py"):
        shutil.copy(f, pytester.path / f.name)
    pytester.makepyfile(test_fails_on_purpose=FAILS_ON_PURPOSE)
    xml = pytester.path / "junit.xml"
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "-rA", f"--junitxml={xml}",
                                           f"--basetemp={pytester.path / 'tmp'}", timeout=1500)
    if not vm.host_can_run():
        result.stdout.fnmatch_lines(["*biped-hil: 5 hil tests: this kernel has no CAN, so they run in one VM boot*"])
    result.assert_outcomes(passed=4, failed=1)
    result.stdout.fnmatch_lines(["*it stood*", "*biped-hil session 0*",
                                 "session *: node host, socketcan on vcan0, scenario stand",
                                 "the last 20 frames:", "*cycle *0x* FW_STATUS *st_state=*"])
    cases = {c.get("name"): c for c in ET.parse(xml).getroot().iter("testcase")}
    assert len(cases) == 5 and cases["test_fails_on_purpose"].find("failure") is not None
    assert sum(c.find("failure") is None for c in cases.values()) == 4


def test_a_vm_run_past_biped_vm_timeout_fails_its_tests_naming_it(pytester):
    pytester.makepyfile('import pytest\n\n@pytest.mark.hil(duration_s=0.2)\ndef test_it(hil):\n    pass\n')
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider", "--biped-vm-timeout", "1", timeout=300)
    if vm.host_can_run():
        result.assert_outcomes(passed=1)           # no VM, no timeout
        return
    result.assert_outcomes(failed=1)
    result.stdout.fnmatch_lines(["*biped-hil: the VM did not finish within 1 s*"])
