"""The node on the emulated Cortex-M4F (QEMU mps2-an386, make firmware):
one function of the bus on both CPUs. A session recorded in-process with
the host build is replayed through the ARM ELF over its UART link, and
every frame the ARM node sends must equal the host node's, to the byte,
in every cycle. Also its command line and exit codes (docs/mcu.md)."""
import subprocess

import pytest

from biped_hil.bus import candump
from biped_hil.mcu import m4
from biped_hil import paths

from conftest import run


@pytest.fixture(scope="module")
def elf():
    return m4.require()


def _record(built, out, *args, duration="10"):
    out.mkdir(parents=True, exist_ok=True)
    r = run([built.INPROC_BIN, "--out", out, "--quiet", "--no-truth", "--duration", duration,
             "--bus-log", out / "bus.log", *args])
    assert r.returncode == 0, r.stderr
    return out / "bus.log"


def test_a_recorded_10s_walk_replays_to_the_byte_on_the_mcu(built, elf, tmp_path):
    log = _record(built, tmp_path / "walk", "--mode", "walk")
    r = m4.replay(log, ["--mode", "walk"])
    assert r.cycles == 10000
    assert (r.identical, r.first_mismatch, r.dropped) == (r.cycles, None, 0), r.detail


def test_the_paper_20n_push_replays_to_the_byte_on_the_mcu(built, elf, tmp_path):
    """+20 N at 1.8 s with compensation: the compensator, the sole limits
    and the touchdown modulation all act."""
    log = _record(built, tmp_path / "push20", "--mode", "walk", "--push", "20", "--comp", "on", duration="6")
    r = m4.replay(log, ["--mode", "walk", "--comp", "on"])
    assert r.cycles == 6000
    assert (r.identical, r.first_mismatch, r.dropped) == (r.cycles, None, 0), r.detail


def test_the_q16_build_replays_to_the_byte_on_the_mcu(built, elf, tmp_path):
    """make q16: the compensator and the touchdown law in Q16.16, on both
    CPUs from the same source; the +20 N case, where both act."""
    q16 = paths.BUILD / "q16"
    out = tmp_path / "q16"
    out.mkdir()
    r = run([q16 / "biped-inproc", "--out", out, "--quiet", "--no-truth", "--duration", "4", "--bus-log",
             out / "bus.log", "--mode", "walk", "--push", "20", "--comp", "on"])
    assert r.returncode == 0, r.stderr
    rep = m4.replay(out / "bus.log", ["--mode", "walk", "--comp", "on"], elf=q16 / "m4" / "biped-fw.elf")
    assert rep.cycles == 4000
    assert (rep.identical, rep.first_mismatch, rep.dropped) == (rep.cycles, None, 0), rep.detail


def _paper_args():
    """The paper's scenario (its foot, base impedance and planned lift): the
    plant's and the node's options."""
    from biped_hil.config import scenario
    sc = scenario.load("paper")
    return sc.plant_args(), [*sc.controller_args(), "--comp", "on"]


@pytest.mark.parametrize("q16", [False, True])
def test_the_paper_foot_15n_push_replays_to_the_byte_on_the_mcu(built, elf, tmp_path, q16):
    """+15 N on the paper's foot with the planned lift: the node takes the
    foot at start on the board as on the host, float and Q16.16."""
    plant, node = _paper_args()
    build = paths.BUILD / "q16" if q16 else paths.BUILD
    out = tmp_path / "paper15"
    out.mkdir()
    r = run([build / "biped-inproc", "--out", out, "--quiet", "--no-truth", "--duration", "3", "--bus-log",
             out / "bus.log", "--push", "15", *plant, *node])
    assert r.returncode == 0, r.stderr
    rep = m4.replay(out / "bus.log", node, elf=build / "m4" / "biped-fw.elf")
    assert rep.cycles == 3000
    assert (rep.identical, rep.first_mismatch, rep.dropped) == (rep.cycles, None, 0), rep.detail


def _qemu(tmp_path, *node_args, timeout=120):
    argv = m4.qemu_argv(tmp_path / "link.sock", node_args, icount=True)
    # No bridge: the link is a socket nobody connects to (QEMU need not wait).
    argv = [a.replace("wait=on", "wait=off") for a in argv]
    r = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    # Semihosting's console is QEMU's stderr, beside QEMU's own warnings
    # (the board's network chip has no peer).
    out = "".join(line for line in (r.stdout + r.stderr).splitlines(keepends=True)
                  if not line.startswith("qemu-system-arm: warning:"))
    return r.returncode, out


def test_the_mcu_node_authenticates_commands(built, elf, tmp_path):
    """--key read through semihosting: a forged SAFE is counted and ignored,
    an authentic one taken in its cycle, as on the host."""
    from biped_hil.bus import protocol, secoc
    secoc.keygen(tmp_path / "key")
    key = secoc.load_key(tmp_path / "key")
    log = _record(built, tmp_path / "stand", duration="0.2")
    board = m4.Board(["--quiet", "--fb-timeout-ms", "60000", "--key", str(tmp_path / "key")])
    states, forged, cycle = {}, None, -1
    try:
        for can_id, data in candump.read(log).frames():
            if can_id not in m4.NODE_IDS:
                board.send(can_id, data)
                continue
            if can_id == m4.SYNC_ID:
                cycle += 1
            elif cycle in (50, 100) and can_id == 0x101:
                # The cycle's feedback is in and the node has its frames
                # out: the command reaches it in the next cycle.
                board.send(*secoc.sign(bytes(16) if cycle == 50 else key, {"fc_counter": cycle, "fc_command": 3},
                                       cycle))
            got = board.recv()
            if got[0] == 0x300:
                st = protocol.decode(*got)
                states[st["st_cycle"]] = st["st_state"]
                forged = st["dg_cmd_forged"] if st["st_diag_sel"] == 8 and 50 < st["st_cycle"] < 100 else forged
            if cycle == 101 and got[0] == 0x300:
                break
    finally:
        board.close()
    assert all(states[c] == 1 for c in range(1, 101)) and forged == 1
    assert states[101] == 2


def test_a_key_file_the_mcu_would_share_is_refused(elf, tmp_path):
    from biped_hil.bus import secoc
    key = tmp_path / "key"
    key.write_text("00" * 16 + "\n")
    key.chmod(0o644)
    with pytest.raises(secoc.KeyFileError, match="chmod 600"):
        m4.qemu_argv(tmp_path / "s", ["--key", str(key)])


def test_help_names_the_link_and_the_hosts_list_of_options(elf, tmp_path):
    # The options' help text is the host's (flash); the parser is the same.
    rc, out = _qemu(tmp_path, "--help")
    assert rc == 0
    assert "slink" in out and "--profile" in out and "build/biped-fw --help" in out


@pytest.mark.parametrize("args,needle", [
    (["--balance", "zmp"], "--balance needs paper or dcm, got 'zmp'"),
    (["--cycles", "0"], "--cycles needs an integer 1..16000000, got '0'"),
    (["--frobnicate"], "unknown option '--frobnicate'"),
    (["--set", "zmp_comp.k_gain=700"], "zmp_comp.k_gain needs 0..600, got '700'"),
    (["--set", "walk_ctrl.dt_s=0.002"], "walk_ctrl.dt_s is derived"),
    (["--foot-heel", "0", "--foot-toe", "0.05"], "--foot-heel + --foot-toe needs a sole of 0.06..0.25 m"),
])
def test_bad_arguments_exit_2_with_one_line(built, elf, tmp_path, args, needle):
    rc, out = _qemu(tmp_path, *args)
    assert rc == 2
    assert needle in out and out.count("\n") == 1
    # One parser on every host: the Linux node says the same.
    host = run([built.FW_BIN, *args])
    assert host.returncode == 2 and host.stderr.split(": ", 1)[1] == out.split(": ", 1)[1]


def test_check_takes_the_options_and_runs_nothing(elf, tmp_path):
    rc, out = _qemu(tmp_path, "--check", "--quiet", "--set", "zmp_comp.k_gain=5", "--foot-heel", "0", "--foot-toe",
                    "0.1", "--foot-boundary", "0.07")
    assert rc == 0 and out.strip() == ""


def test_no_device_on_the_link_exits_4_naming_the_bridge(elf, tmp_path):
    rc, out = _qemu(tmp_path, "--boot-timeout-s", "0.3")
    assert rc == 4
    assert "no device answered SYNC" in out and "bridge" in out


def test_a_missing_elf_names_make_firmware(monkeypatch, tmp_path):
    monkeypatch.setattr(paths, "M4_ELF", tmp_path / "none.elf")
    with pytest.raises(m4.NotInstalled, match="make firmware"):
        m4.require()


def test_node_m4_without_qemu_exits_3_naming_make_setup(monkeypatch, tmp_path, capsys):
    from biped_hil import cli
    monkeypatch.setattr(m4, "QEMU", "qemu-system-arm-not-installed")
    assert cli.main(["run", "--scenario", "walk", "--node", "m4", "--out", str(tmp_path / "o")]) == 3
    assert "make setup" in capsys.readouterr().err


def test_node_m4_in_process_is_a_usage_error(tmp_path, capsys):
    from biped_hil import cli
    assert cli.main(["run", "--scenario", "walk", "--node", "m4", "--transport", "inprocess",
                     "--out", str(tmp_path / "o")]) == 2
    assert "--node m4 runs over SocketCAN" in capsys.readouterr().err


def test_the_bridge_refuses_bad_arguments(built, tmp_path):
    bridge = str(paths.BRIDGE_BIN)
    r = run([bridge])
    assert r.returncode == 2 and "--socket PATH is required" in r.stderr
    r = run([bridge, "--socket", tmp_path / "s", "--frobnicate"])
    assert r.returncode == 2 and "unknown or incomplete option '--frobnicate'" in r.stderr
    r = run([bridge, "--socket", tmp_path / "s", "--connect-timeout-s", "-1"])
    assert r.returncode == 2 and "--connect-timeout-s needs" in r.stderr
    r = run([bridge, "--help"])
    assert r.returncode == 0 and "exit codes" in r.stdout
