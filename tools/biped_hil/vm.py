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
import threading
from pathlib import Path

from .paths import ROOT, VENV_BIN

IN_VM_ENV = "BIPED_HIL_IN_VM"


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


VCAN_UP = ("modprobe vcan && (ip link show vcan0 >/dev/null 2>&1 || ip link add dev vcan0 type vcan)"
           " && ip link set vcan0 mtu 72 && ip link set up vcan0")


def run_in_vm(argv: list[str], rw_dirs: list[Path], timeout_s: float = 3000) -> int:
    """Runs argv inside the VM with vcan0 up; returns its exit code."""
    vng = VENV_BIN / "vng"
    if not vng.exists():
        raise VmError(f"{vng} is missing; run 'make setup'")
    # The guest sees the host's file system, so the caller's working
    # directory (and relative paths in argv) mean the same inside.
    script = f"{VCAN_UP} && cd {shlex.quote(os.getcwd())} && export {IN_VM_ENV}=1 && exec {shlex.join(argv)}"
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
    cmd += ["--exec", script]
    print(f"biped-hil: this kernel has no CAN: booting a VM with vcan (virtme-ng, "
          f"{'KVM' if _kvm_usable() else 'TCG emulation, ~30 s boot'})", file=sys.stderr, flush=True)
    # vng calls its sibling virtme-run by name.
    env = dict(os.environ, PATH=f"{VENV_BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    # QEMU reopens its stdout by path (/proc/self/fd/1): were that a regular
    # file, it would be truncated and lose everything printed before the
    # boot. A pipe, copied through here, keeps logs whole.
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, env=env)

    def copy():
        for chunk in iter(lambda: proc.stdout.read1(65536), b""):
            sys.stdout.buffer.write(chunk)
            sys.stdout.buffer.flush()
    copier = threading.Thread(target=copy, daemon=True)
    copier.start()
    try:
        rc = proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired as e:
        proc.kill()
        raise VmError(f"the VM did not finish within {timeout_s:.0f} s") from e
    copier.join(timeout=10)
    return rc
