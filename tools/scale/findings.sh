#!/bin/bash
# Issue 14's findings through one `hips` binary (docs/faults.md section 7, the regression table):
#   tools/scale/findings.sh HIPS WORKDIR
# Makes each finding's input in WORKDIR from the bundled walk and prints, per finding, the exit
# code, the output sizes and the first lines of stderr. Run it on a build of 611e64f and on a
# current one to compare.
set -u
H=$1; W=$2; ROOT=$(cd "$(dirname "$0")/../.." && pwd); B=$ROOT/data/bundled
mkdir -p "$W/out"
cd "$W" || exit 1
head -4000 "$B/recording.csv" > rec.csv
printf '\xEF\xBB\xBF' > bom_rec.csv && cat rec.csv >> bom_rec.csv
printf '\xEF\xBB\xBF' > bom_tags.csv && cat "$B/tags.csv" >> bom_tags.csv
head -c 200000 /dev/urandom > junk.csv
{ grep '^#' rec.csv; grep -v '^#' rec.csv | awk '/^t_us/ {print; next} {print; print}'; } > dup.csv
{ head -1 rec.csv; echo '# step-k: 1e300'; tail -n +2 rec.csv; } > stepk.csv
{ head -1 rec.csv; printf '# resumed-from: u1-0001.csv\n# start: 1e300,1e300\n# start-sigma-m: 1\n'
  tail -n +2 rec.csv | grep -v '^# start:'; } > start.csv
{ cat rec.csv; tail -1 rec.csv | sed 's/^[0-9]*,/9000000000000000000,/'; } > gap.csv
"$H" replay "$B/recording.csv" -q -o track.csv 2> /dev/null || "$ROOT"/build/release/firmware/cli/hips replay "$B/recording.csv" -q -o track.csv
awk -F, 'BEGIN {OFS=","} NR == 6 {$2 = "1e308"} {print}' track.csv > track_huge.csv
printf '[hips-calibration]\nversion = 1\n[accelerometer]\nbias = [1e308, 0.0, 0.0]\nmatrix = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n' > cal_huge.toml
printf '[walker]\nstep_k = 0.5\n[output]\nudp = "10.0.0.1:99999"\n' > port.toml
{ echo 'epc,x,y,range_m'; head -c $((10 << 20)) /dev/zero | tr '\0' 'Z'; echo ',0,0,2'; echo 'AA01,0,0,2'; } > bigfield_tags.csv

T=out
s() { echo "== $1"; }
r() { local n=$1; shift; timeout 20 "$@" > $T/$n.out 2> $T/$n.err; echo "rc=$? stdout=$(wc -c < $T/$n.out)B stderr_lines=$(wc -l < $T/$n.err) stderr_bytes=$(wc -c < $T/$n.err)"; head -c 240 $T/$n.err | head -3; }
row2() { [ -f "$1" ] && echo "row 2: $(sed -n 2p "$1" | wc -c) bytes, $(sed -n 2p "$1" | LC_ALL=C tr -d '\n -~' | wc -c) not printable"; }
s "--start=1e300,1e300"; r start $H replay rec.csv --start=1e300,1e300 -q -o $T/t1.csv; row2 $T/t1.csv
s "# start: 1e300 metadata"; r meta_start $H replay start.csv -q -o $T/t2.csv; row2 $T/t2.csv
s "# step-k: 1e300"; r meta_k $H replay stepk.csv -q -o $T/t3.csv
s "every row twice (final pose: repeated, then not)"; r dup $H replay dup.csv -o $T/t4.csv; cut -c1-200 $T/dup.out; $H replay rec.csv -o $T/t4b.csv | cut -c1-200
s "a 9e18 us gap"; r gap $H replay gap.csv -o /dev/null; cut -c1-120 $T/gap.out
s "calibrate-step --distance 1e308"; r distance $H calibrate-step rec.csv --distance 1e308; cut -c1-80 $T/distance.out
s "export --origin 48,11,1e308"; r origin $H export track.csv --origin 48,11,1e308 --format gpx; grep -m1 -o 'lat="[^"]*"' $T/origin.out
s "track |x|=1e308 to GeoJSON"; r huge_x $H export track_huge.csv --origin 48,11 --format geojson; echo "lines with nan: $(grep -c -i nan $T/huge_x.out)"
s "eval > /dev/full"; $H eval "$B/checkpoints.csv" "$B/truth.csv" > /dev/full 2> /dev/null; echo "rc=$?"
s "calibrate-step > /dev/full"; $H calibrate-step rec.csv --distance 10 > /dev/full 2> /dev/null; echo "rc=$?"
s "tag map with a BOM"; r bom_tags $H replay rec.csv --tags bom_tags.csv -q -o /dev/null
s "recording with a BOM"; r bom_rec $H replay bom_rec.csv -o /dev/null
s "random bytes as a recording"; r junk $H replay junk.csv -o /dev/null
s "--tags /dev/zero"; r tags_zero $H replay rec.csv --tags /dev/zero -q -o /dev/null
s "tag map with a 10 MB bad field"; r bigfield $H replay rec.csv --tags bigfield_tags.csv -q -o /dev/null
s "--config /dev/zero"; r config_zero $H replay rec.csv --config /dev/zero -q -o /dev/null
s "calibration bias 1e308"; r cal $H replay rec.csv --calibration cal_huge.toml -o /dev/null
s "[output] udp port 99999"; r port $H replay rec.csv --config port.toml -q -o /dev/null
# The unit (hips run --simulate) with a state file: a planted symlink at state.txt.tmp, x=1e300,
# wall_ns=INT64_MIN.
runit() { rm -rf "$1" && mkdir "$1" && timeout 60 $H run --config "$ROOT/data/demo-unit.toml" --log-dir "$1" --simulate rec.csv --sim-speed 0 > "$1.out" 2>&1; echo "rc=$? $(grep -i -m1 'resum' "$1.out" | cut -c1-150)"; }
runit unit0 > /dev/null
s "state.txt.tmp a symlink"; echo precious > precious.txt; rm -rf unit1 && mkdir unit1 && ln -s "$PWD/precious.txt" unit1/state.txt.tmp
timeout 60 $H run --config "$ROOT/data/demo-unit.toml" --log-dir unit1 --simulate rec.csv --sim-speed 0 > unit1.out 2>&1; echo "rc=$? link target now: $(head -c 40 precious.txt | tr '\n' '|')"
for c in x=1e300 wall_ns=-9223372036854775808; do
  s "state file $c"; rm -rf unit2 && mkdir unit2 && sed "s|^${c%%=*}=.*|$c|; s|^recording=.*|recording=unit2/old.csv|" unit0/state.txt > unit2/state.txt
  timeout 60 $H run --config "$ROOT/data/demo-unit.toml" --log-dir unit2 --simulate rec.csv --sim-speed 0 > unit2.out 2>&1
  echo "rc=$? $(grep -i -m1 'resum' unit2.out | cut -c1-150)"; row2 "$(ls unit2/*.track.csv | head -1)"
done
