"""The session's binaries under ASan and UBSan on the live bus: biped-fw,
biped-sim and biped-gateway from build/asan/, a walk through a fault plan,
with zero reports (any report fails its binary, and the session), and the
same bytes as the sanitized in-process run."""
import pytest

from biped_hil.config import faults, scenario
from biped_hil.run import session
from conftest import ROOT
from test_sanitizers import ASAN, SAN_ENV

pytestmark = pytest.mark.hil


def test_a_fault_session_over_socketcan_under_sanitizers(hil_iface, tmp_path, monkeypatch):
    for k, v in SAN_ENV.items():
        monkeypatch.setenv(k, v)
    for name, binary in (("FW_BIN", "biped-fw"), ("SIM_BIN", "biped-sim"), ("GATEWAY_BIN", "biped-gateway"),
                         ("INPROC_BIN", "biped-inproc")):
        monkeypatch.setattr(session, name, ASAN / binary)
    plan = faults.load(ROOT / "scenarios" / "faults" / "mixed.toml")
    out = {}
    for transport in ("socketcan", "inprocess"):
        req = session.Request(scenario=scenario.load("walk"), out=tmp_path / transport, transport=transport,
                              duration_s=1.0, quiet=True, faults=plan)
        out[transport] = session.run(req)
    assert out["socketcan"]["faults"] == out["inprocess"]["faults"]
    assert (tmp_path / "socketcan" / "truth.csv").read_bytes() == (tmp_path / "inprocess" / "truth.csv").read_bytes()
