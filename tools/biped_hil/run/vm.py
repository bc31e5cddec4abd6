"""Hosts without CAN: run a command inside a throwaway VM that has vcan.

virtme-ng boots the host's own root file system as a snapshot under QEMU
(README.md, "Where the bus comes from"), so the same binaries and .venv run
inside; the repository and the output directories are shared read-write. KVM is used where
/dev/kvm works, TCG emulation elsewhere (about 30 s to boot here).
"""
import glob
import os
import shlex
import socket
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

from ..paths import ROOT, VENV_BIN

IN_VM_ENV = "BIPED_HIL_IN_VM"
# A SIGINT on the host cannot reach a process in the guest: the host
# creates this file in the shared output directory, and the guest's session
# takes it for a SIGINT of its own (watch_stop_file).
STOP_FILE = ".biped-hil-interrupt"
STOP_ENV = "BIPED_HIL_STOP_FILE"
STOP_POLL_S = 0.2
STOP_WAIT_S = 180.0        # the guest's session stops, writes its files, and the VM powers off


class VmError(RuntimeError):
    pass


def in_vm() -> bool:
    return os.environ.get(IN_VM_ENV) == "1"


def kernel_has_can() -> bool:
    try:
        socket.socket(socket.PF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
        return True
    except OSError:
        return False


def iface_is_fd(iface: str) -> bool:
    try:
        return Path(f"/sys/class/net/{iface}/mtu").read_text().strip() == "72"
    except OSError:
        return False


def host_can_run(iface: str = "vcan0") -> bool:
    """True when a SocketCAN session can run right here, without a VM."""
    return kernel_has_can() and iface_is_fd(iface)


def kernel_image() -> str:
    images = sorted(glob.glob("/boot/vmlinuz-*"))
    if not images:
        raise VmError("no kernel in /boot for the VM; run 'make setup' (installs linux-image-amd64)")
    return images[-1]


def _kvm_usable() -> bool:
    # The build machines expose /dev/kvm but hang on boot with it, so KVM is
    # opt-in: BIPED_HIL_KVM=1 on a workstation where it works.
    return os.environ.get("BIPED_HIL_KVM") == "1" and os.access("/dev/kvm", os.R_OK | os.W_OK)


# vcan0 is the bus; vcan1 the plant's side of the fault gateway (docs/faults.md).
VCAN_UP = " && ".join(["modprobe vcan"] + [
    f"(ip link show {i} >/dev/null 2>&1 || ip link add dev {i} type vcan) && ip link set {i} mtu 72 "
    f"&& ip link set up {i}" for i in ("vcan0", "vcan1")])


def watch_stop_file() -> None:
    """In the guest: a thread that turns the host's stop file into a SIGINT."""
    path = os.environ.get(STOP_ENV)
    if not in_vm() or not path:
        return

    def watch():
        import signal
        import time
        while not os.path.exists(path):
            time.sleep(STOP_POLL_S)
        os.kill(os.getpid(), signal.SIGINT)
    threading.Thread(target=watch, daemon=True).start()


def _wait(proc: subprocess.Popen, timeout_s: float, stop_file: Path | None) -> int:
    """The VM's exit code; a SIGINT here is passed on through stop_file, and
    the VM is given STOP_WAIT_S to wind down."""
    try:
        return proc.wait(timeout=timeout_s)
    except KeyboardInterrupt:
        if stop_file is None:
            proc.kill()
            raise
        stop_file.touch()
        print("biped-hil: interrupted: stopping the session in the VM (again to stop the VM at once)",
              file=sys.stderr, flush=True)
        try:
            return proc.wait(timeout=STOP_WAIT_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise VmError(f"the VM did not stop within {STOP_WAIT_S:.0f} s of the interrupt") from None
        except KeyboardInterrupt:
            proc.kill()
            proc.wait()
            raise VmError("interrupted twice: the VM was stopped at once, its files may end mid-line") from None
        finally:
            stop_file.unlink(missing_ok=True)


def run_in_vm(argv: list[str], rw_dirs: list[Path], timeout_s: float = 3000, stop_file: Path | None = None,
              cwd: Path | None = None) -> int:
    """Runs argv inside the VM with vcan0 up, in cwd (default: this
    process's); returns its exit code. With stop_file (in one of rw_dirs),
    a SIGINT stops argv in the guest."""
    vng = VENV_BIN / "vng"
    if not vng.exists():
        raise VmError(f"{vng} is missing; run 'make setup'")
    # The guest sees the host's file system, so the caller's working
    # directory (and relative paths in argv) mean the same inside.
    stop = f" && export {STOP_ENV}={shlex.quote(str(stop_file))}" if stop_file else ""
    script = (f"{VCAN_UP} && cd {shlex.quote(str(cwd or os.getcwd()))} && export {IN_VM_ENV}=1{stop} && "
              f"exec {shlex.join(argv)}")
    if stop_file:
        stop_file.unlink(missing_ok=True)
    cmd = [str(vng), "-r", kernel_image(), "--cpus", str(os.cpu_count() or 2), "--memory", "2G"]
    if not _kvm_usable():
        cmd.append("--disable-kvm")
    seen = set()
    for d in [ROOT, *rw_dirs]:
        d = Path(d).resolve()
        d.mkdir(parents=True, exist_ok=True)
        if str(d) not in seen:
            seen.add(str(d))
            cmd += ["--rwdir", str(d)]
    # The kernel's command line carries --exec and truncates it past 2 KB (a
    # long argv, e.g. many test IDs): the guest runs a script file instead.
    fd, script_path = tempfile.mkstemp(prefix="biped-hil-vm-", suffix=".sh", dir=rw_dirs[0] if rw_dirs else None)
    with os.fdopen(fd, "w") as f:
        f.write(script + "\n")
    cmd += ["--exec", f"exec bash {shlex.quote(script_path)}"]
    print(f"biped-hil: this kernel has no CAN: booting a VM with vcan (virtme-ng, "
          f"{'KVM' if _kvm_usable() else 'TCG emulation, ~30 s boot'})", file=sys.stderr, flush=True)
    # vng calls its sibling virtme-run by name.
    env = dict(os.environ, PATH=f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    # QEMU reopens its stdout by path, which would truncate a regular file:
    # a pipe copied through here keeps the log whole.
    # Its own session: Ctrl-C reaches this process, which passes it on.
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, env=env, start_new_session=stop_file is not None)

    def copy():
        for chunk in iter(lambda: proc.stdout.read1(65536), b""):
            sys.stdout.buffer.write(chunk)
            sys.stdout.buffer.flush()
    copier = threading.Thread(target=copy, daemon=True)
    copier.start()
    try:
        rc = _wait(proc, timeout_s, stop_file)
    except subprocess.TimeoutExpired as e:
        proc.kill()
        raise VmError(f"the VM did not finish within {timeout_s:.0f} s") from e
    finally:
        Path(script_path).unlink(missing_ok=True)
    copier.join(timeout=10)
    return rc
