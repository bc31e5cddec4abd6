"""The binaries of a session built with AddressSanitizer and
UndefinedBehaviorSanitizer (make sanitize, build/asan/): the paper's
cases and a fault-injection session in-process, with zero reports. The
same build over SocketCAN, plant, node and gateway, is in
tests/hil/test_hil_sanitizers.py."""
import subprocess

import pytest

from biped_hil.config import faults, scenario
from biped_hil.report import paper
from biped_hil.run import session
from conftest import ROOT

ASAN = ROOT / "build" / "asan"
# Any report ends the binary with a nonzero code: no recovering, no
# continuing after an error, leaks counted.
SAN_ENV = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:exitcode=66",
           "UBSAN_OPTIONS": "halt_on_error=1:print_stacktrace=1:exitcode=67"}


@pytest.fixture
def sanitized(monkeypatch):
    binary = ASAN / "biped-inproc"
    if not binary.exists():
        pytest.fail(f"{binary} is missing: run 'make sanitize'")
    for k, v in SAN_ENV.items():
        monkeypatch.setenv(k, v)
    monkeypatch.setattr(session, "INPROC_BIN", binary)
    return binary


@pytest.mark.parametrize("name", ["biped-inproc", "biped-fw", "biped-sim", "biped-gateway"])
def test_the_build_is_instrumented(name):
    symbols = subprocess.run(["nm", str(ASAN / name)], capture_output=True, text=True, check=True).stdout
    assert "__asan_init" in symbols and "__ubsan_handle_" in symbols


@pytest.mark.parametrize("case", paper.CASES, ids=lambda c: c.key)
def test_the_papers_cases_under_sanitizers(tmp_path, sanitized, case):
    req = session.Request(scenario=paper.case_scenario(case), out=tmp_path, transport="inprocess",
                          duration_s=paper.DURATION_S, comp=case.comp, push_n=case.push_n, quiet=True)
    s = session.run(req)      # a report would have failed the binary, and the session with it
    assert s["duration_s"] == pytest.approx(paper.DURATION_S) and s["bus_frames_missing"] == 0


def test_a_fault_session_under_sanitizers(tmp_path, sanitized):
    req = session.Request(scenario=scenario.load("walk"), out=tmp_path, transport="inprocess", duration_s=4.0,
                          quiet=True, faults=faults.load(ROOT / "scenarios" / "faults" / "mixed.toml"))
    s = session.run(req)
    assert sum(r["dropped"] + r["injected"] for r in s["faults"]["rules"]) > 0 and not s["fell"]


@pytest.mark.parametrize("body,code,words", [
    ("char *volatile p = malloc(4); p[4] = 1; return p[4];", 66, "AddressSanitizer: heap-buffer-overflow"),
    ("volatile int x = 2147483647; volatile int y = x + 1; return y;", 67, "runtime error: signed integer overflow"),
])
def test_the_flags_and_options_turn_a_report_into_a_failure(tmp_path, body, code, words):
    # The control: the Makefile's flags with these options do fail a binary
    # that has an error, so a clean exit above is a clean run.
    flags = subprocess.run(["make", "-s", "san-flags"], cwd=ROOT, capture_output=True, text=True,
                           check=True).stdout.split()
    src = tmp_path / "bad.c"
    src.write_text(f"#include <stdlib.h>\nint main(void) {{ {body} }}\n")
    subprocess.run(["cc", *flags, "-o", str(tmp_path / "bad"), str(src)], check=True)
    r = subprocess.run([str(tmp_path / "bad")], capture_output=True, text=True, env=SAN_ENV)
    assert r.returncode == code and words in r.stderr
