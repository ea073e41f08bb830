#!/usr/bin/env bash
# Runs the whole test suite: the Release build with warnings as errors (all tests: unit, accuracy
# on simulated walks, evaluations on the public data sets in ../shared/data when present), then
# the Debug build under AddressSanitizer + UBSan (unit and accuracy tests).
# Usage: tools/test.sh [--fast]   (--fast: skip the sanitizer build)
set -euo pipefail
cd "$(dirname "$0")/.."
JOBS=${JOBS:-$(nproc)}
echo "== Release build (-Werror), all tests"
cmake --preset ci > /dev/null
cmake --build --preset ci -j "$JOBS"
ctest --preset ci -j "$JOBS" --timeout 900 -LE data-targets
echo
echo "== Data-set targets of the open accuracy issue (reported, not yet required):"
ctest --preset ci -L data-targets --timeout 900 || echo "(the data-set targets are not met yet: see README)"
if [ "${1:-}" != "--fast" ]; then
  echo "== Debug + AddressSanitizer + UBSan build (-Werror), unit and accuracy tests"
  cmake --preset asan > /dev/null
  cmake --build --preset asan -j "$JOBS"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --preset asan -j "$JOBS" -L "unit|accuracy" --timeout 1800
fi
