"""SIGINT to `biped-hil run`: the children stop, the files end on whole
lines and parse, summary.json says interrupted: true, exit 130. In-process
here; over SocketCAN from a host without CAN the session runs in the VM
and the interrupt has to reach it there (tests/hil/ has the same inside)."""
import json
import signal
import subprocess
import time

import cantools.logreader
from biped_hil.run import vm
from conftest import ROOT

HIL = ROOT / ".venv" / "bin" / "biped-hil"
EXIT_INTERRUPTED = 130


def interrupt_when(out, rows: int, *args, timeout_s=600.0):
    """Starts biped-hil run, sends SIGINT once truth.csv has `rows` rows."""
    p = subprocess.Popen([str(HIL), "run", "--scenario", "walk", "--duration", "1000", "--quiet", "--out", str(out),
                          *args], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + timeout_s
    truth = out / "truth.csv"
    try:
        while not (truth.exists() and truth.read_bytes().count(b"\n") > rows):
            assert p.poll() is None, p.stderr.read()
            assert time.monotonic() < deadline, "the session never got going"
            time.sleep(0.2)
        p.send_signal(signal.SIGINT)
        rc = p.wait(timeout=vm.STOP_WAIT_S + 60)
    finally:
        if p.poll() is None:
            p.kill()
    return rc, p.stderr.read()


def check_whole(out, at_least_s):
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] is True and at_least_s <= s["duration_s"] < 1000
    text = (out / "truth.csv").read_text()
    assert text.endswith("\n")
    header, *rows = text.splitlines()
    assert len(rows) == round(s["duration_s"] * 1000)
    assert all(r.count(",") == header.count(",") for r in rows)
    frames = list(cantools.logreader.Parser(open(out / "bus.log")).iterlines())
    assert frames and all(f is not None for _, f in frames)
    return s


def test_sigint_in_process(tmp_path, built):
    out = tmp_path / "o"
    rc, err = interrupt_when(out, 500, "--transport", "inprocess")
    assert rc == EXIT_INTERRUPTED, err
    assert "interrupted at t=" in err and "Traceback" not in err
    check_whole(out, 0.4)
    # Nothing of the session is left running.
    left = subprocess.run(["pgrep", "-f", "--", str(out)], capture_output=True, text=True).stdout.split()
    assert left == []


def test_sigint_to_a_socketcan_run_from_the_host(tmp_path, built):
    # On a host without CAN the session runs in the VM: the interrupt goes
    # in as a file in the shared output directory, the session stops and
    # writes its files, the VM powers off.
    out = tmp_path / "o"
    rc, err = interrupt_when(out, 300, "--transport", "socketcan")
    assert rc == EXIT_INTERRUPTED, err
    check_whole(out, 0.2)
    assert not (out / vm.STOP_FILE).exists()
    left = subprocess.run(["pgrep", "-f", "--", str(out)], capture_output=True, text=True).stdout.split()
    assert left == []
