#!/usr/bin/env bash
# Installs what HIPS needs to build and test on Debian 12 (bookworm), from Debian's packages.
# Run as root or with sudo rights. Idempotent.
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
# file, systemd: the package stage (tools/package-check.sh: systemd-analyze, the package's dependency).
PKGS=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libgtest-dev libgmock-dev
  libgpiod-dev libhidapi-dev libtomlplusplus-dev libcli11-dev
  python3 python3-numpy python3-h5py python3-matplotlib
  clang libclang-rt-14-dev clang-format
  file systemd
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "setup: all packages present"
fi
# Optional: pyulog (PyPI; no Debian package) for the test that reads --ulog-out back with an
# independent ULog reader. Without it that test is skipped.
python3 -c "import pyulog" 2>/dev/null || python3 -m pip install --quiet pyulog 2>/dev/null || \
  echo "setup: pyulog not installed (optional)"
# Optional: pynmea2 (PyPI) for the test that reads the $PHIPS/$PHIPH sentences with an independent
# NMEA 0183 parser (PoseStream.PynmeaReadsThePoseAndHealthSentences). Without it that test skips.
python3 -c "import pynmea2" 2>/dev/null || python3 -m pip install --quiet pynmea2 2>/dev/null || \
  echo "setup: pynmea2 not installed (optional)"
