#!/usr/bin/env bash
# Cross build of HIPS for the unit's CPU and the unit tests under qemu-user:
#   tools/cross-build.sh aarch64|armhf [BUILD_DIR]
# Installs what it needs from Debian 12 (multiarch :arm64/:armhf -dev packages, the cross compiler,
# qemu-user), configures with cmake/toolchains/<triple>.cmake, builds, and runs `ctest -L unit`
# through qemu (CMAKE_CROSSCOMPILING_EMULATOR). A separate, bounded CI stage: every step has a
# timeout and the whole script stops after HIPS_CROSS_TIMEOUT seconds (default 900 = 15 min).
# Environment: HIPS_CROSS_JOBS (default 2), HIPS_CROSS_NO_INSTALL=1 (skip apt-get),
#              HIPS_CROSS_CTEST_ARGS (default "-L unit"; "none": build only), HIPS_CROSS_TARGETS
#              (default: all).
set -euo pipefail

arch="${1:-}"
case "$arch" in
  aarch64|arm64) debarch=arm64; triple=aarch64-linux-gnu; qemu=qemu-aarch64 ;;
  armhf|arm) debarch=armhf; triple=arm-linux-gnueabihf; qemu=qemu-arm ;;
  *) echo "usage: $0 aarch64|armhf [BUILD_DIR]" >&2; exit 2 ;;
esac
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${2:-$here/build/cross-$debarch}"
jobs="${HIPS_CROSS_JOBS:-2}"
budget="${HIPS_CROSS_TIMEOUT:-900}"
start=$(date +%s)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

left() {  # seconds left of the budget (at least 1)
  local l=$((budget - ($(date +%s) - start)))
  if [ "$l" -lt 1 ]; then echo "cross-build: time budget of ${budget}s used up" >&2; exit 124; fi
  echo "$l"
}
step() { echo "== [$(( $(date +%s) - start ))s] $*"; }

if [ "${HIPS_CROSS_NO_INSTALL:-0}" != 1 ]; then
  step "installing the $debarch toolchain and libraries"
  export DEBIAN_FRONTEND=noninteractive
  pkgs=(g++-$triple qemu-user libc6-dev:$debarch libstdc++-12-dev:$debarch
        libgtest-dev:$debarch libgpiod-dev:$debarch libhidapi-dev:$debarch
        libeigen3-dev libtomlplusplus-dev libcli11-dev cmake ninja-build pkg-config)
  missing=()
  for p in "${pkgs[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ "${#missing[@]}" -gt 0 ]; then
    if ! dpkg --print-foreign-architectures | grep -qx "$debarch"; then
      $SUDO dpkg --add-architecture "$debarch"
    fi
    timeout "$(left)" $SUDO apt-get update -qq
    timeout "$(left)" $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
fi

step "configuring $build"
timeout "$(left)" cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_TOOLCHAIN_FILE="$here/cmake/toolchains/$triple.cmake" -DHIPS_WERROR=ON \
  ${HIPS_CROSS_CMAKE_ARGS:-}

step "building (-j$jobs)"
if [ -n "${HIPS_CROSS_TARGETS:-}" ]; then
  # shellcheck disable=SC2086
  timeout "$(left)" cmake --build "$build" -j"$jobs" --target ${HIPS_CROSS_TARGETS}
else
  timeout "$(left)" cmake --build "$build" -j"$jobs"
fi
file "$build/firmware/cli/hips" 2>/dev/null || true

if [ "${HIPS_CROSS_CTEST_ARGS:-}" = none ]; then step "done in $(( $(date +%s) - start ))s (no tests)"; exit 0; fi
step "ctest under $qemu"
# shellcheck disable=SC2086
timeout "$(left)" ctest --test-dir "$build" --output-on-failure -j"$jobs" \
  ${HIPS_CROSS_CTEST_ARGS:--L unit} --timeout 300
step "done in $(( $(date +%s) - start ))s"
