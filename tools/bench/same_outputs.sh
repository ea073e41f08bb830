#!/bin/bash
# Replays the same inputs with two `hips` binaries and compares what they print: the track file and
# the summary, byte for byte. A change meant to be performance only must leave all of them alone.
#
# usage: tools/bench/same_outputs.sh OLD_HIPS NEW_HIPS [SIM] [WORK_DIR]
#   SIM       hips-sim that makes the simulated inputs (default build/release/tools/sim/hips-sim)
#   WORK_DIR  where inputs and outputs go (default: a new temporary directory, kept)
#   PYTHON    (environment) the Python with numpy and h5py that imports them (default /usr/bin/python3,
#             Debian's python3-numpy and python3-h5py)
# Inputs: the bundled walk (its tags and demo config); six simulated walks (ring, office with
# corner tags, steel without compass, 25 deg off the declared mount, a slow straight, standing
# work); BROAD 07 and 30 and four Oxford walks where ../shared/data and python3-h5py are present.
# Exit: 0 all the same, 1 some differ, 2 bad usage or an input could not be made.
set -euo pipefail

die() { echo "same_outputs: $*" >&2; exit 2; }
[ $# -ge 2 ] || die "usage: same_outputs.sh OLD_HIPS NEW_HIPS [SIM] [WORK_DIR]"
root=$(cd "$(dirname "$0")/../.." && pwd)
old=$(realpath "$1"); new=$(realpath "$2")
sim=$(realpath "${3:-$root/build/release/tools/sim/hips-sim}")
work=${4:-$(mktemp -d /tmp/same_outputs.XXXXXX)}
for b in "$old" "$new" "$sim"; do [ -x "$b" ] || die "$b: not an executable"; done
mkdir -p "$work"
data=$root/../shared/data
py=${PYTHON:-/usr/bin/python3}

make_sim_inputs() {
  "$sim" ring --seed 3 --out "$work/ring" > /dev/null
  "$sim" office --seed 7 --tags corners --out "$work/office" > /dev/null
  "$sim" steel --seed 5 --no-mag --out "$work/steel" > /dev/null
  "$sim" office --seed 11 --mount-error 0,0,25 --out "$work/mount" > /dev/null
  "$sim" straight --seed 2 --speed 0.4 --out "$work/slow" > /dev/null
  "$sim" work --seed 4 --out "$work/work" > /dev/null
}

make_dataset_inputs() {
  if [ ! -d "$data" ] || ! "$py" -c "import h5py, numpy" 2> /dev/null; then
    echo "same_outputs: no ../shared/data or no python3-h5py: BROAD and Oxford left out" >&2
    return
  fi
  local t
  for t in 07_undisturbed_fast_rotation_B 30_disturbed_stationary_magnet_C; do
    "$py" "$root/tools/datasets/broad_import.py" "$data/broad/$t.hdf5" "$work/broad_${t%%_*}"
  done
  local ox=$data/oxford-step-counter/optimisation/data
  for t in Nexus_Jamie_Hard_InHand_1 Pixel_Jamie_Hard_InHand_1 Samsung_Carmelo_Hard_BackPocket_1 \
           Samsung_Dario_Hard_BackPocket_1; do
    "$py" "$root/tools/datasets/oxford_import.py" "$ox/$t" "$work/oxford_$t"
  done
}

# replay BIN DIR NAME ARGS...: the track to DIR/NAME.csv, what it prints to DIR/NAME.txt
replay() {
  local bin=$1 dir=$2 name=$3; shift 3
  "$bin" replay "$@" -o "$dir/$name.csv" > "$dir/$name.txt" 2>&1 || true
}

compare() {
  local dir=$1; shift
  replay "$old" "$dir" old "$@"
  replay "$new" "$dir" new "$@"
  if cmp -s "$dir/old.csv" "$dir/new.csv" && cmp -s "$dir/old.txt" "$dir/new.txt"; then
    echo "same  ${dir#"$work"/}"
  else
    echo "DIFF  ${dir#"$work"/}"
    differ=$((differ + 1))
  fi
}

make_sim_inputs || die "hips-sim could not make the simulated walks"
make_dataset_inputs || die "a BROAD or Oxford walk could not be imported"
differ=0
mkdir -p "$work/bundled"
compare "$work/bundled" "$root/data/bundled/recording.csv" --config "$root/data/demo-unit.toml" \
  --start=0,0,0 --tags "$root/data/bundled/tags.csv"
for dir in "$work"/*/; do
  dir=${dir%/}
  [ -f "$dir/recording.csv" ] || continue
  tags=(); [ -f "$dir/tags.csv" ] && tags=(--tags "$dir/tags.csv")
  compare "$dir" "$dir/recording.csv" "${tags[@]}"
done
echo "$differ differ (inputs and outputs in $work)"
[ "$differ" -eq 0 ]
