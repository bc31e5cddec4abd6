"""The node's receive path (tools/fuzz/fuzz_rx.c, seeded from a recorded
walk) and the parsers the scenario and fault files feed
(tools/fuzz/fuzz_parse.c, seeded from scenarios/) under libFuzzer with
AddressSanitizer and UndefinedBehaviorSanitizer (make fuzz), each for a
bounded number of executions: no crash, no sanitizer report, no torque
out of the wire's range. Also that the report says so when a run did
crash."""
import subprocess

import pytest

from biped_hil.report import fuzz_report
from biped_hil import paths

FUZZ = paths.BUILD / "fuzz"
RUNS = 200_000


def harness(name: str, corpus: str):
    exe = FUZZ / name
    if not exe.exists() or not (FUZZ / corpus / ".seeded").exists():
        pytest.fail("build/fuzz is missing: run 'make fuzz-build' (make test builds it)")
    return exe, FUZZ / corpus


@pytest.mark.parametrize("name,corpus", [("fuzz-rx", "corpus"), ("fuzz-parse", "parse-corpus")],
                         ids=["receive path", "file parsers"])
def test_the_harness_survives_200k_fuzzed_inputs(tmp_path, name, corpus):
    exe, seeds = harness(name, corpus)
    work = tmp_path / "found"
    work.mkdir()
    r = subprocess.run([str(exe), f"-runs={RUNS}", "-print_final_stats=1", f"-artifact_prefix={tmp_path}/",
                        str(work), str(seeds)], capture_output=True, text=True, timeout=900)
    s = fuzz_report.stats(r.stderr)
    assert r.returncode == 0 and not s["crashed"], r.stderr[-3000:]
    assert s["number_of_executed_units"] >= RUNS
    assert not list(tmp_path.glob("crash-*")) and not list(tmp_path.glob("leak-*"))


def test_the_report_names_a_crash(tmp_path):
    log = tmp_path / "fuzz.log"
    log.write_text("==123==ERROR: AddressSanitizer: heap-buffer-overflow\nstat::number_of_executed_units: 7\n")
    assert fuzz_report.main([str(log), str(tmp_path / "r.md")]) == 1
    assert "YES" in (tmp_path / "r.md").read_text()
    assert fuzz_report.main([str(tmp_path / "none.log"), str(tmp_path / "r.md")]) == 3
