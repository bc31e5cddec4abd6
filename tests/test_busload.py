"""The bus budget: the frame-length formulas, the DBC schedule within 70 %,
and the load measured from a recorded log by the project's own tool."""
import subprocess

import pytest

from biped_hil.bus import busload, protocol

from conftest import ROOT, run


def test_classic_frame_formula():
    # docs/protocol.md: an 8-byte classic frame is 111 bits nominal, 135 with worst-case stuffing.
    assert busload.classic_frame_bits(8) == 135
    assert busload.classic_frame_bits(0) == 47 + 8


def test_fd_frame_formula_grows_with_payload_and_crc():
    arb, d8 = busload.fd_frame_bits(8)
    _, d16 = busload.fd_frame_bits(16)
    _, d20 = busload.fd_frame_bits(20)
    assert arb == 34
    assert d16 - d8 == 64 + 16   # 8 more bytes plus their worst-case stuff bits
    assert d20 - d16 == 32 + 8 + 4 + 1   # 4 bytes, stuffing, CRC-21 instead of CRC-17, one more fixed stuff bit
    assert busload.fd_dlc_bytes(9) == 12 and busload.fd_dlc_bytes(17) == 20
    with pytest.raises(ValueError):
        busload.fd_dlc_bytes(65)


def test_schedule_fits_the_budget():
    rows, average = busload.schedule_load()
    assert {r.name for r in rows} == {m.name for m in protocol.database().messages}
    assert busload.worst_cycle_pct() <= busload.BUDGET_PCT
    assert average <= busload.worst_cycle_pct()


def test_classic_can_would_not_fit():
    """Why the bus is CAN FD: the same frames, as classic frames, at 1 Mbit/s."""
    bits = sum(busload.classic_frame_bits(min(m.length, 8)) * (-(-m.length // 8)) for m in protocol.database().messages)
    assert bits / 1e6 / 1e-3 * 100 > 100


def test_log_load_matches_the_schedule(tmp_path, built):
    out = tmp_path / "run"
    out.mkdir()
    r = run([built.INPROC_BIN, "--out", out, "--duration", "0.2", "--bus-log", out / "bus.log", "--quiet"])
    assert r.returncode == 0, r.stderr
    load = busload.log_load(out / "bus.log")
    assert load.cycles == 200
    assert load.bad_lines == 0
    cyclic = [m for m in protocol.database().messages if m.cycle_time == 1]
    bus = busload.BusConfig.from_dbc()
    expected = 100 * sum(bus.frame_time_s(m.length) for m in cyclic) / busload.CYCLE_S
    assert load.max_pct == pytest.approx(expected, rel=1e-9)
    assert load.max_pct <= busload.BUDGET_PCT


def test_busload_cli(tmp_path):
    hil = ROOT / ".venv" / "bin" / "biped-hil"
    r = run([hil, "busload"])
    assert r.returncode == 0 and "worst cycle" in r.stdout
    r = run([hil, "busload", "--log", tmp_path / "missing.log"])
    assert r.returncode == 2 and "no such log" in r.stderr
    garbage = tmp_path / "garbage.log"
    garbage.write_text("not a candump line\n(1.0) vcan0 080##10000000000\n")
    r = run([hil, "busload", "--log", garbage])
    assert r.returncode == 0 and '"unparsed_lines": 1' in r.stdout


def test_log_load_assigns_frames_by_their_cycle_not_their_order(tmp_path, built):
    """A recorder on an SMP kernel may log a feedback frame behind the next
    SYNC; the frame still belongs to the cycle its counter names."""
    out = tmp_path / "run"
    out.mkdir()
    assert run([built.INPROC_BIN, "--out", out, "--duration", "0.01", "--bus-log", out / "bus.log",
                "--quiet"]).returncode == 0
    lines = (out / "bus.log").read_text().splitlines()
    imu = next(i for i, line in enumerate(lines) if " 1A0##" in line)
    next_sync = next(i for i in range(imu, len(lines)) if " 080##" in lines[i])
    moved = lines[:imu] + lines[imu + 1:next_sync + 1] + [lines[imu]] + lines[next_sync + 1:]
    (out / "moved.log").write_text("\n".join(moved) + "\n")
    # A recorder that lost a SYNC: that cycle's frames still count in it.
    sync3 = [i for i, line in enumerate(moved) if " 080##" in line][3]
    (out / "lost.log").write_text("\n".join(moved[:sync3] + moved[sync3 + 1:]) + "\n")
    a, b, c = (busload.log_load(out / f) for f in ("bus.log", "moved.log", "lost.log"))
    # Sums of the same frames in another order: equal to the last bits.
    assert a.cycles == b.cycles == 10
    assert a.max_pct == pytest.approx(b.max_pct, rel=1e-12) == pytest.approx(a.mean_pct, rel=1e-12)
    assert c.cycles == 10 and c.max_pct == pytest.approx(a.max_pct)


def test_the_record_is_checked_against_the_cycle_counters(tmp_path, built):
    """Every cyclic frame in every cycle, by the counter it carries: a
    complete record lacks none, a line taken out is found (cycle and ID),
    and a torn line is counted, not skipped."""
    out = tmp_path / "run"
    out.mkdir()
    assert run([built.INPROC_BIN, "--out", out, "--duration", "0.05", "--bus-log", out / "bus.log",
                "--quiet"]).returncode == 0
    lines = (out / "bus.log").read_text().splitlines()
    full = busload.check_record(out / "bus.log")
    assert (full.cycles, full.missing, full.bad_lines) == (50, 0, 0)
    gone = next(i for i, line in enumerate(lines) if " 191##" in line and i > 100)
    torn = lines[:gone] + lines[gone + 1:]
    torn[200] = torn[200][:17]
    (out / "torn.log").write_text("\n".join(torn) + "\n")
    c = busload.check_record(out / "torn.log")
    assert c.missing == 2 and c.bad_lines == 1 and "ID 0x191" in c.first_missing


def test_a_session_summary_says_its_record_is_complete(tmp_path, built):
    from biped_hil.config import scenario
    from biped_hil.run import session
    s = session.run(session.Request(scenario=scenario.load("walk"), out=tmp_path / "w", duration_s=1.0,
                                    quiet=True))
    assert s["bus_frames_missing"] == 0 and s["bus_log_bad_lines"] == 0 and s["bus_log_cycles"] == 1000


def test_the_figures_take_each_frame_by_the_cycle_it_carries(tmp_path, built):
    """A record that lacks a FW_STATUS, holds one twice, one out of place and
    one that will not decode: every other cycle keeps its own figures, the
    lacking cycle is marked missing, and the bad frame is counted."""
    import numpy as np
    from biped_hil.judge import gait_metrics
    out = tmp_path / "run"
    out.mkdir()
    assert run([built.INPROC_BIN, "--out", out, "--duration", "1.5", "--bus-log", out / "bus.log",
                "--quiet"]).returncode == 0
    lines = (out / "bus.log").read_text().splitlines()
    status = [i for i, line in enumerate(lines) if " 300##" in line]
    gone, twice, moved = status[800], status[900], status[1000]
    edited = list(lines)
    edited.insert(moved + 30, edited.pop(moved))         # behind the next cycle's frames
    edited.insert(twice + 1, lines[twice])
    edited.insert(twice, lines[twice].split("##")[0] + "##00102")   # 2 bytes of a 32-byte frame
    del edited[gone]
    (out / "edited.log").write_text("\n".join(edited) + "\n")

    a, b = gait_metrics.cycles(out / "bus.log"), gait_metrics.cycles(out / "edited.log")
    assert a["undecodable"] == 0 and b["undecodable"] == 1
    assert len(a["present"]) == len(b["present"]) == 1500
    lost = [int(k) for k in np.flatnonzero(~b["present"])]
    assert lost == [800]
    keep = np.arange(1500) != 800
    for key in ("support", "phase", "comp_active", "fz_l", "fz_r"):
        assert np.array_equal(a[key][keep], b[key][keep]), key
    assert np.array_equal(a["zmp_rel_m"][keep], b["zmp_rel_m"][keep], equal_nan=True)
    assert np.isnan(b["zmp_rel_m"][800]) and b["support"][800] == 0
    s = gait_metrics.zmp_from_bus_log(out / "edited.log")
    assert s.cycles == 1499 and s.undecodable == 1
