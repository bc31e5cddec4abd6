#!/usr/bin/env bash
# make setup: everything a fresh Debian/Ubuntu machine needs, idempotent and
# non-interactive. Run as non-root, it installs nothing system-wide and
# prints the exact command that needs root instead.
set -euo pipefail
cd "$(dirname "$0")/.."

pkgs=(build-essential pkg-config libode-dev libeigen3-dev can-utils iproute2 kmod
      qemu-system-x86 python3-venv valgrind
      gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm   # make firmware, the emulated MCU
      clang)                                                      # make fuzz: libFuzzer, ASan, UBSan

# The VM kernel is only needed where this kernel cannot do vcan.
host_has_vcan() {
    [ -d /sys/module/vcan ] && return 0
    modinfo vcan >/dev/null 2>&1 && return 0
    return 1
}
if ! host_has_vcan; then
    pkgs+=(linux-image-amd64 busybox-static)
fi

missing=()
for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" != 0 ]; then
        echo "make setup: missing system packages; run as root:" >&2
        echo "  sudo apt-get update && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y ${missing[*]}" >&2
        echo "then 'make setup' again." >&2
        exit 1
    fi
    echo "make setup: installing ${missing[*]}"
    apt-get update -q
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}"
else
    echo "make setup: system packages present"
fi

if ! host_has_vcan && ! ls /boot/vmlinuz-* >/dev/null 2>&1; then
    echo "make setup: no kernel image in /boot for the VM runner (linux-image-amd64 did not install one)" >&2
    exit 1
fi

py=${PYTHON:-python3}
if ! "$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    echo "make setup: the harness needs Python >= 3.11 (found: $("$py" --version 2>&1)); run 'make setup PYTHON=python3.11'" >&2
    exit 1
fi
if [ ! -x .venv/bin/python ]; then
    "$py" -m venv .venv
fi
.venv/bin/python -m pip install -q --disable-pip-version-check -r tools/requirements.txt
.venv/bin/python -m pip install -q --disable-pip-version-check --no-deps -e tools
echo "make setup: done (.venv/bin/biped-hil ready)"
