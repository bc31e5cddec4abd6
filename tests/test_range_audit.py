"""The range audit (biped-inproc --range-audit, make audit;
docs/fixed_point.md): every quantity the audit records is in the docs'
table, and what a run sees now still fits the Q format the table gives
it and, unless the table says the bound is passed, its documented bound.
A change that takes a quantity out of its format fails here, and the
table is then due for a new 'make audit'."""
import csv
import math
import re

import pytest

from biped_hil import paths
from biped_hil.studies import range_audit

from conftest import run

DOC = paths.ROOT / "docs" / "fixed_point.md"
ROW = re.compile(r"^\| `([^`]+)` \| [^|]+ \| [^|]+ \| [^|]+ \| ([^|]+) \| Q(\d+)\.(\d+) \|")


def _doc_table() -> dict:
    rows = {}
    for line in DOC.read_text().splitlines():
        m = ROW.match(line)
        if m:
            rows[m.group(1)] = {"passed": "passed" in m.group(2), "ibits": int(m.group(3)) + 1}
    return rows


@pytest.fixture(scope="module")
def seen(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("audit")
    runs = [r for r in range_audit.RUNS if r[0] in ("push20_on", "sweep_dcm_step_push", "sweep_paper_pull")]
    return range_audit.merge([range_audit.record(paths.INPROC_BIN, out, name, args) for name, args in runs])


def test_the_docs_table_covers_every_audited_quantity(seen):
    assert set(_doc_table()) == set(seen)


def test_every_quantity_still_fits_its_documented_q_format(seen):
    doc = _doc_table()
    for name, q in seen.items():
        assert q["cycles"] > 1000, name
        limit = 2.0 ** (doc[name]["ibits"] - 1)
        assert -limit <= q["min"] and q["max"] < limit, (name, q["min"], q["max"], limit)


def test_every_quantity_keeps_its_documented_bound_unless_the_table_says_not(seen):
    doc = _doc_table()
    for name, q in seen.items():
        if not math.isnan(q["bound_lo"]) and not doc[name]["passed"]:
            assert range_audit.within_bound(q), (name, q["min"], q["max"], q["bound_lo"], q["bound_hi"])


def test_the_audit_file_is_one_row_per_quantity_and_an_unwritable_one_is_refused(built, tmp_path):
    r = run([paths.INPROC_BIN, "--out", tmp_path, "--quiet", "--duration", "0.5", "--mode", "walk",
             "--range-audit", tmp_path / "r.csv"])
    assert r.returncode == 0, r.stderr
    rows = list(csv.DictReader(open(tmp_path / "r.csv")))
    assert len(rows) == len(_doc_table()) and {row["cycles"] for row in rows} == {"200"}   # 0.3..0.5 s walking
    r = run([paths.INPROC_BIN, "--out", tmp_path, "--quiet", "--duration", "0.1", "--range-audit",
             tmp_path / "missing" / "r.csv"])
    assert r.returncode == 1 and "cannot write" in r.stderr and "missing/r.csv" in r.stderr
