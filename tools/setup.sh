#!/usr/bin/env bash
# Installs every Debian package flexarm needs to build, test, run the HIL demo and
# cross-compile. Debian 12 (bookworm) / Ubuntu 22.04+; run as root (or with sudo).
# Idempotent: packages already present are left alone.
set -euo pipefail

packages=(
  # toolchain and build
  build-essential g++ cmake ninja-build pkg-config git
  clang  # the clang build of the test command (preset clang)
  # libraries (all header-only or Debian-packaged; nothing is downloaded at build time)
  libeigen3-dev libmujoco-dev libqhull-dev libtomlplusplus-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  # static analysis, formatting, API docs (Doxygen: lint.doxygen), the pre-commit hooks
  clang-tidy clang-format cppcheck valgrind doxygen pre-commit
  # plots; tools/quantisation_report.py (scipy: its high-pass filter)
  python3 python3-matplotlib python3-numpy python3-scipy
  # CAN: a real vcan where the host kernel has no CAN: Debian's kernel booted in qemu
  # (tools/with-vcan, docs/vcan.md), or user-mode-linux; and the CAN tools
  qemu-system-x86 linux-image-amd64 busybox-static cpio
  user-mode-linux kmod iproute2 can-utils tshark python3-can util-linux procps
  # load beside the HIL tests (docs/hil.md "Under load")
  stress-ng
  # the system-call budget test (strace) and the jitter benchmark (cyclictest), docs/hil.md "Timing"
  strace rt-tests
  # Cortex-M4F cross build and its emulator
  gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi
  libstdc++-arm-none-eabi-newlib qemu-system-arm
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
if [[ $(id -u) != 0 ]]; then
  command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
# tshark asks whether non-root users may capture; answer for it.
echo "wireshark-common wireshark-common/install-setuid boolean false" | $SUDO debconf-set-selections
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
