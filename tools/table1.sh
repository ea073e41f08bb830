#!/usr/bin/env bash
# The design's Table 1 on a simulated ring corridor: one walk (same seed, same IMU rows), replayed
# with each of the design's tag deployments and without tags; `hips eval` prints one column each.
# Usage: tools/table1.sh [SEED] [BUILD_DIR]     (default: seed 7, build/release)
set -euo pipefail
cd "$(dirname "$0")/.."
SEED=${1:-7}
B=${2:-build/release}
HIPS=$B/firmware/cli/hips
SIM=$B/tools/sim/hips-sim
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
$SIM straight --seed "$SEED" --speed 0.7 --out "$W/cal" > /dev/null
K=$($HIPS calibrate-step "$W/cal/recording.csv" --distance 30 | tail -1 | cut -d= -f2)
TRACKS=()
for cfg in all all-but-one corners corridor; do
  $SIM ring --seed "$SEED" --tags "$cfg" --out "$W/$cfg" > /dev/null
  START=$(sed -n 's/^# start: //p' "$W/$cfg/recording.csv")
  $HIPS replay "$W/$cfg/recording.csv" --start="$START" --step-k "$K" --tags "$W/$cfg/tags.csv" \
    -o "$W/$cfg.csv" -q
  TRACKS+=("$W/$cfg.csv")
done
$HIPS replay "$W/all/recording.csv" --start="$START" --step-k "$K" -o "$W/no-tags.csv" -q
TRACKS+=("$W/no-tags.csv")
echo "Ring corridor, seed $SEED, K=$K: checkpoint errors (m) per tag deployment"
$HIPS eval "$W/all/checkpoints.csv" "${TRACKS[@]}"
