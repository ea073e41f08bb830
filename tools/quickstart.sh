#!/usr/bin/env bash
# Installs what is needed, builds HIPS (host Release build: `hips` and every tool the README and
# docs/ commands use) and replays the bundled recorded walk with its RFID tags, printing where the
# wearer went. Usage: tools/quickstart.sh
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup-debian.sh
cmake --preset release > /dev/null
# hips; the walk simulator; the calibration recordings and their stand-alone fitting; the benchmark.
cmake --build --preset release --target hips hips-sim hips-sim-calib hips-calibrate hips-bench
HIPS=build/release/firmware/cli/hips
B=data/bundled
mkdir -p out
echo
echo "== hips replay $B/recording.csv --config data/demo-unit.toml --start=0,0,0 -o out/bundled_track.csv"
$HIPS replay "$B/recording.csv" --config data/demo-unit.toml --start=0,0,0 -o out/bundled_track.csv
echo
echo "== where the wearer went (out/bundled_track.csv: start, every 20th step, tag corrections, end)"
awk -F, 'NR==1 {printf "%8s %8s %8s %9s %6s  %s\n", "t_s", "x_m", "y_m", "head_deg", "steps", "event"; next}
  $12=="start" || $12=="end" || $12=="tag" || ($12=="step" && $10 % 20 == 0) {
  printf "%8.1f %8.2f %8.2f %9.1f %6d  %s\n", $1/1e6, $2, $3, $5, $10, $12 }' out/bundled_track.csv
echo
echo "== checkpoint errors against the simulator's truth (m)"
$HIPS eval "$B/checkpoints.csv" out/bundled_track.csv
