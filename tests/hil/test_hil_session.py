"""SocketCAN sessions in lockstep: they agree with the in-process runner byte
for byte, truth.csv and the plant's record of the bus alike; the record is a
real, decodable, in-budget candump log, and an independent candump on the
bus sees nothing the record lacks."""
import json
import subprocess

import can
import pytest

from biped_hil.bus import busload, protocol
from biped_hil.config import scenario
from biped_hil.run import session

from conftest import ROOT

pytestmark = pytest.mark.hil


@pytest.fixture(scope="module")
def sessions(both_transports, tmp_path_factory):
    return both_transports("stand", tmp_path_factory.mktemp("agree"), 2.0)


def test_socketcan_and_inprocess_truth_identical(sessions):
    (s_dir, s_sum), (i_dir, i_sum) = sessions["socketcan"], sessions["inprocess"]
    socketcan_truth = (s_dir / "truth.csv").read_bytes()
    assert len(socketcan_truth.splitlines()) == 2001
    assert socketcan_truth == (i_dir / "truth.csv").read_bytes()
    assert s_sum["fell"] is False and i_sum["fell"] is False
    # Lockstep over the bus lost nothing.
    assert s_sum["controller"]["fb_missed"] == 0 and s_sum["devices"]["cmd_missing"] == 0


def test_the_record_is_the_same_on_both_transports(sessions):
    (s_dir, _), (i_dir, _) = sessions["socketcan"], sessions["inprocess"]
    record = (s_dir / "bus.log").read_bytes()
    # 9 frames a cycle, the controller's outputs of the last one included.
    assert len(record.splitlines()) == 2000 * 9
    assert record == (i_dir / "bus.log").read_bytes()


def test_bus_log_decodes_with_cantools(sessions):
    log = sessions["socketcan"][0] / "bus.log"
    r = subprocess.run([str(ROOT / ".venv" / "bin" / "python"), "-m", "cantools", "decode",
                        str(ROOT / "protocol" / "biped.dbc")], stdin=open(log), capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "LEG_FB_L(" in r.stdout and "FW_STATUS(" in r.stdout and "IMU_DATA(" in r.stdout
    assert "Unknown frame" not in r.stdout
    # Every frame carries a valid E2E CRC.
    import cantools.logreader
    frames = list(cantools.logreader.Parser(open(log)).iterlines())
    bad = [line for line, f in frames if f is None]
    assert bad == []
    for _, f in frames:
        assert protocol.e2e_crc8(f.frame_id, f.data) == f.data[0]


def test_bus_load_measured_from_the_log(sessions):
    s_dir, s_sum = sessions["socketcan"]
    load = busload.log_load(s_dir / "bus.log")
    assert load.cycles == 2000
    assert load.max_pct <= busload.BUDGET_PCT
    assert s_sum["bus_load_max_pct"] == pytest.approx(load.max_pct, abs=0.01)
    # The same frames as the in-process run's log.
    assert load.max_pct == pytest.approx(busload.log_load(sessions["inprocess"][0] / "bus.log").max_pct)


def test_realtime_mode_is_paced_by_the_timer(hil_iface, tmp_path):
    req = session.Request(scenario=scenario.load("stand"), out=tmp_path / "rt", transport="socketcan",
                          realtime=True, duration_s=0.5, quiet=True)
    s = session.run(req)
    fw = json.loads((tmp_path / "rt" / "fw.json").read_text())
    assert fw["cycles"] == 500
    # 500 timer ticks of 1 ms cannot take less than 0.5 s of wall time.
    assert fw["wall_s"] >= 0.499
    assert s["realtime"] is True


def test_an_independent_candump_sees_nothing_the_record_lacks(hil_iface, tmp_path):
    req = session.Request(scenario=scenario.load("stand"), out=tmp_path / "cd", transport="socketcan",
                          duration_s=0.5, quiet=True, candump=True)
    session.run(req)

    def frames(path):
        # ID and data, by python-can's own reader: an outside check of the
        # record. candump's flags digit follows the kernel (FDF since 6.x), the record's is BRS.
        return [(m.arbitration_id, bytes(m.data)) for m in can.CanutilsLogReader(str(path))]
    record, seen = frames(req.out / "bus.log"), frames(req.out / "candump.log")
    # An observer in the emulated VM falls behind (a quarter of the frames
    # lost is common): which is why the record is the plant's.
    assert len(record) == 500 * 9 and len(seen) > 100
    # candump's frames in the record's cycles, in order (it may miss some);
    # within a cycle two senders' frames may reach a third socket either way
    # round: vcan delivers a send socket by socket, and the node answers fast.
    cycles = []
    for f in record:
        if f[0] == 0x080:
            cycles.append([])
        cycles[-1].append(f)
    c = 0
    for f in seen:
        c = next((i for i in range(c, len(cycles)) if f in cycles[i]), None)
        assert c is not None, f"candump saw {f}, which the record lacks in that cycle or any later one"
        cycles[c].remove(f)
