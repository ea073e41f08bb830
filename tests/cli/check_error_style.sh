#!/bin/sh
# One error style for every subcommand: given a file that does not exist, each fails (exit not 0)
# with its first stderr line "hips COMMAND: ...FILE...: reason", and leaves no -o file behind.
#   check_error_style.sh HIPS_BINARY SCRATCH_DIR
hips=$1
missing=/nonexistent/input.csv
out=$2/error_style_out
failed=0
run() {  # run COMMAND ARGS...
  cmd=$1
  rm -f "$out"
  err=$("$hips" "$@" 2>&1 >/dev/null); rc=$?
  first=$(printf '%s\n' "$err" | head -1)
  case "$first" in
    "hips $cmd: "*"$missing"*) ;;
    *) echo "hips $cmd: first error line '$first' is not 'hips $cmd: ...$missing...'"; failed=1 ;;
  esac
  if [ $rc -eq 0 ]; then echo "hips $cmd: exit 0 on a missing input"; failed=1; fi
  if [ -e "$out" ]; then echo "hips $cmd: left $out behind"; failed=1; fi
}
run replay "$missing" -o "$out"
run calibrate-step "$missing" --distance 10
run eval "$missing" "$missing"
run calibrate-imu "$missing" -o "$out"
run calibrate-gyro-scale "$missing" --rate 90 -o "$out"
run calibrate-mag "$missing" -o "$out"
run calibrate-walker "$missing" -o "$out"
run export "$missing" --origin 41.9,12.5 --format csv -o "$out"
run cot-send "$missing" --origin 41.9,12.5 --dry-run
run run --config "$missing"
[ $failed -eq 0 ] && echo "every command's error names itself and the file"
exit $failed
