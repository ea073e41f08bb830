#!/usr/bin/env bash
# Fuzz stage: configures the clang libFuzzer build (HIPS_FUZZ=ON), builds the fuzz targets,
# runs each on its seed corpus (fuzz/corpus/<target>), prints the executions of each, and exits
# non-zero if any target crashed or broke an invariant.
#   tools/fuzz.sh                     CI: reproducible, a fixed seed and a fixed number of runs
#                                     per target (HIPS_FUZZ_RUNS, default 250000, ~10-30 s), so
#                                     a commit's result does not depend on luck or machine speed
#   tools/fuzz.sh --explore SECONDS   a search: a random seed, SECONDS per target
# Environment: HIPS_FUZZ_BUILD (build dir, default build/fuzz; one already configured with
# HIPS_FUZZ=ON, e.g. the asan preset's build/asan as CI uses it, is reused as it is), HIPS_FUZZ_JOBS (parallel
# targets, default 2), HIPS_FUZZ_TARGETS (space-separated subset), HIPS_FUZZ_BUILD_ONLY=1.
# Crash inputs land in $HIPS_FUZZ_BUILD/artifacts/<target>/; minimise one with
#   build/fuzz/fuzz/fuzz_<target> -minimize_crash=1 -runs=20000 <crash-file>
# and keep it in fuzz/regressions/<target>/ (tests/faults replays it in ctest).
set -u
if [ "${1:-}" = "--explore" ]; then
  SECONDS_PER_TARGET=${2:?usage: tools/fuzz.sh --explore SECONDS}
  MODE_ARGS=(-max_total_time="$SECONDS_PER_TARGET")
  MODE="${SECONDS_PER_TARGET} s a target, random seed"
elif [ -z "${1:-}" ]; then
  RUNS=${HIPS_FUZZ_RUNS:-250000}
  # The time cap only guards a very slow machine (the run is then no longer reproducible).
  MODE_ARGS=(-seed=1 -max_total_time=120)
  MODE="${RUNS} runs a target (recording 1/2, replay 1/40 of it: they replay whole files), seed 1"
else
  echo "usage: tools/fuzz.sh [--explore SECONDS]" >&2
  exit 2
fi
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${HIPS_FUZZ_BUILD:-$ROOT/build/fuzz}
JOBS=${HIPS_FUZZ_JOBS:-2}
TARGETS=${HIPS_FUZZ_TARGETS:-"recording replay tag_map config calibration thingmagic r2000 tsl chafon hid replay_track state_pose"}
CXX_BIN=${HIPS_FUZZ_CXX:-$(command -v clang++-14 || command -v clang++)}
if [ -z "$CXX_BIN" ]; then
  echo "fuzz.sh: clang++ not found (Debian: apt-get install clang-14)" >&2
  exit 2
fi
# Every library is built with coverage instrumentation and the sanitizers, so the fuzzer sees
# (and checks) the parsers' own code; -O1 keeps the stage fast and the stacks readable.
FLAGS="-O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
# Only the parsers' areas are configured: a CI stage that does not depend on the rest.
SKIP="firmware/device;drivers/imu;tools/sim;tools/sim_calib;tools/bench;tools/datasets;tools/plot"
t0=$(date +%s)
mkdir -p "$BUILD"
if grep -qs '^HIPS_FUZZ:BOOL=ON' "$BUILD/CMakeCache.txt"; then
  echo "fuzz.sh: reusing the libFuzzer build in $BUILD"
else
  cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_COMPILER="$CXX_BIN" \
    -DCMAKE_CXX_FLAGS="$FLAGS" -DCMAKE_CXX_FLAGS_DEBUG="" -DHIPS_FUZZ=ON -DHIPS_BUILD_TESTS=OFF \
    -DHIPS_WITH_LINUX_HAL=OFF -DHIPS_WERROR=OFF -DHIPS_SKIP_AREAS="$SKIP" >"$BUILD/configure.log" 2>&1 ||
    { cat "$BUILD/configure.log" >&2; echo "fuzz.sh: configure failed" >&2; exit 2; }
fi
exes=()
for t in $TARGETS; do exes+=("fuzz_$t"); done
if ! cmake --build "$BUILD" -j2 --target "${exes[@]}" >"$BUILD/build.log" 2>&1; then
  tail -40 "$BUILD/build.log" >&2
  echo "fuzz.sh: build failed (log: $BUILD/build.log)" >&2
  exit 2
fi
echo "fuzz.sh: built ${#exes[@]} targets in $(( $(date +%s) - t0 )) s"
[ "${HIPS_FUZZ_BUILD_ONLY:-0}" = 1 ] && exit 0

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
run_one() {  # target -> writes $BUILD/logs/<target>.log, returns the fuzzer's status
  local t=$1
  local work="$BUILD/work/$t" art="$BUILD/artifacts/$t/"
  rm -rf "$work"
  mkdir -p "$work" "$art" "$BUILD/logs"
  # New inputs go to the scratch dir; the committed seeds are only read.
  local runs=()
  if [ -n "${RUNS:-}" ]; then  # ~10-30 s each at the executions per second each target makes
    case $t in
      recording) runs=(-runs=$((RUNS / 2))) ;;
      replay|replay_track) runs=(-runs=$((RUNS / 40))) ;;
      *) runs=(-runs="$RUNS") ;;
    esac
  fi
  "$BUILD/fuzz/fuzz_$t" "$work" "$ROOT/fuzz/corpus/$t" "${MODE_ARGS[@]}" "${runs[@]}" \
    -max_len=8192 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$art" \
    >"$BUILD/logs/$t.log" 2>&1
}
status=0
pids=()
names=()
for t in $TARGETS; do
  run_one "$t" &
  pids+=($!)
  names+=("$t")
  if [ ${#pids[@]} -ge "$JOBS" ]; then
    wait "${pids[0]}" || true
    pids=("${pids[@]:1}")
  fi
done
wait
for t in $TARGETS; do
  log="$BUILD/logs/$t.log"
  done_line=$(grep -E '^#[0-9]+[[:space:]]+DONE' "$log" | tail -1)
  crashes=$(ls "$BUILD/artifacts/$t" 2>/dev/null | wc -l)
  if [ -n "$done_line" ] && [ "$crashes" -eq 0 ]; then
    printf '%-12s %s\n' "$t" "$done_line"
  else
    status=1
    printf '%-12s CRASH (%s input(s) in %s)\n' "$t" "$crashes" "$BUILD/artifacts/$t"
    grep -E 'ERROR:|runtime error|fuzz invariant failed|#[0-9]+ 0x' "$log" | head -12 | sed 's/^/    /'
  fi
done
echo "fuzz.sh: ${#names[@]} targets, ${MODE}, total $(( $(date +%s) - t0 )) s, status $status"
exit $status
