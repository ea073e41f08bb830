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
echo "== Evaluations on the public data sets (../shared/data): the tables, and the open issue's"
echo "   targets (reported, not yet required: see README)"
PY=/usr/bin/python3
for ev in broad oxford; do
  if [ -d ../shared/data ]; then
    $PY tools/datasets/${ev}_eval.py --hips build/ci/firmware/cli/hips --jobs "$JOBS" --check \
      || echo "(${ev}: targets not met yet)"
  else
    echo "(${ev}: ../shared/data absent, skipped)"
  fi
done
if [ "${1:-}" != "--fast" ]; then
  echo "== Debug + AddressSanitizer + UBSan build (-Werror), unit and accuracy tests"
  cmake --preset asan > /dev/null
  cmake --build --preset asan -j "$JOBS"
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --preset asan -j "$JOBS" -L "unit|accuracy" --timeout 1800
fi
