#!/usr/bin/env bash
# Runs the whole test suite, as CI does (.ci/run calls exactly this): the Release build with
# warnings as errors (all tests: unit, accuracy on simulated walks, evaluations on the public data
# sets in ../shared/data when present), the clang build under AddressSanitizer + UBSan (the unit
# tests; the simulated accuracy walks, 1-2.5 min each there, run in Release only, and the
# whole-path fuzz targets drive the estimator under the sanitizers), libFuzzer on every parser
# of outside bytes from that same build (a fixed seed and run count), the aarch64 and armhf
# cross builds with the on-device unit tests under qemu-user, and the Debian packages (amd64
# installed, checked and purged; arm64 built: tools/package.sh).
# It installs what it needs first (tools/setup-debian.sh: apt-get, a no-op when all is present),
# so it runs the same on a fresh Debian 12 machine as on a developer's.
# Usage: tools/test.sh [--fast]   (--fast: the Release stage only)
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup-debian.sh
JOBS=${JOBS:-$(nproc)}
SECONDS=0
# Each stage's title with the minutes spent so far (CI's budget: well under 45 minutes).
stage() { printf '== [%d:%02d] %s\n' $((SECONDS / 60)) $((SECONDS % 60)) "$*"; }
stage "Release build (-Werror), all tests"
cmake --preset ci > /dev/null
cmake --build --preset ci -j "$JOBS"
ctest --preset ci -j "$JOBS" --timeout 900 -LE data-targets
echo
stage "Evaluations on the public data sets (../shared/data): the tables, and their targets"
PY=/usr/bin/python3
for ev in broad:broad oxford:oxford-step-counter; do
  if [ -d "../shared/data/${ev#*:}" ]; then
    $PY "tools/datasets/${ev%%:*}_eval.py" --hips build/release/firmware/cli/hips --jobs "$JOBS" --check
  else
    echo "(${ev%%:*}: ../shared/data/${ev#*:} absent, skipped)"
  fi
done
if [ "${1:-}" != "--fast" ]; then
  stage "clang AddressSanitizer + UBSan build (-Werror, -O1; with the fuzz targets), unit tests"
  cmake --preset asan > /dev/null
  cmake --build --preset asan -j "$JOBS"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --preset asan -j "$JOBS" -L unit --timeout 1800
  stage "Fuzzing: every target, reproducible runs under ASan + UBSan (tools/fuzz.sh)"
  HIPS_FUZZ_BUILD="$PWD/build/asan" tools/fuzz.sh   # the fuzz targets were built in the stage above
  # The unit's CPUs, built for each and run under qemu-user, each bounded by the script's time
  # budget. aarch64 (the package's): the estimator, navigator, RFID and device loop (IMU drivers
  # on simulated chips). armhf, where long and size_t are 32 bits: the estimator and the device
  # loop, which reach the navigator, the RFID link and the time arithmetic.
  for arch in aarch64 armhf; do
    stage "$arch cross build, on-device unit tests under qemu-user (tools/cross-build.sh)"
    targets="test_estimation test_navigator test_rfid test_device"
    [ "$arch" = armhf ] && targets="test_estimation test_device"
    HIPS_CROSS_TARGETS="$targets" \
    HIPS_CROSS_CTEST_ARGS="-L unit -R ^(Models|Rotation|AttitudeEkf|AttitudeFilter|ComplementaryFilter|Gaits|StepDetection|StepLength|GaitPeriod|Activity|Pdr|Navigator|Geodetic|TagMap|Strategies|Passes|Heading|Trust|NoAlloc|DeviceLoop|PoseStream|StateFile|SdNotify|DeviceConfig|DeviceBus|DeviceLogs|DeviceOutput|DeviceImu|RecordingRows)" \
      tools/cross-build.sh "$arch"
  done
  # After the cross builds: the amd64 package from the Release build (build/release), the arm64 one
  # from the aarch64 build folder, so each only adds the `hips` target and the packing.
  stage "Debian packages: amd64 installed, checked, run as the service user, purged; arm64 built"
  pkg_start=$(date +%s)
  deb=$(HIPS_PACKAGE_BUILD_DIR="$PWD/build/release" tools/package.sh amd64 build/package | tail -1)
  tools/package-check.sh "$deb"
  deb=$(tools/package.sh arm64 build/package | tail -1)
  scratch=$(mktemp -d)
  dpkg-deb -x "$deb" "$scratch"
  file -b "$scratch/usr/bin/hips" | tee -a /dev/stderr | grep -q "ARM aarch64" ||
    { echo "package: $deb does not hold an aarch64 binary" >&2; exit 1; }
  rm -rf "$scratch"
  stage "packages done in $(( $(date +%s) - pkg_start )) s"
fi
stage "all stages passed"
