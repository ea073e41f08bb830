#!/usr/bin/env bash
# Installs what is needed, builds HIPS (host Release build) and replays the bundled recorded walk,
# printing where the wearer went. Usage: tools/quickstart.sh
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup-debian.sh
cmake --preset release > /dev/null
cmake --build --preset release --target hips
HIPS=build/release/firmware/cli/hips
B=data/bundled
START=$(sed -n 's/^# start: //p' "$B/recording.csv")
echo
echo "== hips replay $B/recording.csv --start=$START --step-k \$(cat $B/step_k.txt) --tags $B/tags.csv"
mkdir -p out
TAGS=()
if $HIPS replay --help | grep -q -- "--tags" && [ -f "$B/tags.csv" ]; then TAGS=(--tags "$B/tags.csv"); fi
$HIPS replay "$B/recording.csv" --start="$START" --step-k "$(cat $B/step_k.txt)" "${TAGS[@]}" \
  -o out/bundled_track.csv || $HIPS replay "$B/recording.csv" --start="$START" \
  --step-k "$(cat $B/step_k.txt)" -o out/bundled_track.csv
echo
echo "== where the wearer went (every 20th step of out/bundled_track.csv):"
awk -F, 'NR==1 || $12=="start" || $12=="end" || ($12=="step" && $10 % 20 == 0) || $12=="tag" {
  if (NR==1) printf "%10s %8s %8s %8s %6s %s\n", "t_s", "x_m", "y_m", "head_deg", "steps", "event";
  else printf "%10.1f %8.2f %8.2f %8.1f %6d %s\n", $1/1e6, $2, $3, $5, $10, $12 }' out/bundled_track.csv
echo
echo "== checkpoint errors against the simulator's truth:"
$HIPS eval "$B/checkpoints.csv" out/bundled_track.csv
