#!/bin/sh
# Every subcommand `hips --help` lists answers --help (usage on stdout, exit 0) and --version
# (exactly "hips VERSION", the package version, exit 0).
#   check_every_command.sh HIPS_BINARY EXPECTED_VERSION MIN_COMMANDS
hips=$1 version=$2 min=$3
commands=$("$hips" --help | awk '/^commands:/ {on = 1; next} on && /^  [a-z]/ {print $1}')
n=0 failed=0
for c in $commands; do
  n=$((n + 1))
  help=$("$hips" "$c" --help 2>/dev/null); rc=$?
  if [ $rc -ne 0 ]; then
    echo "hips $c --help: exit $rc"; failed=1
  elif ! printf '%s\n' "$help" | grep -qi usage; then
    echo "hips $c --help: no usage on stdout"; failed=1
  fi
  out=$("$hips" "$c" --version 2>&1); rc=$?
  if [ $rc -ne 0 ] || [ "$out" != "hips $version" ]; then
    echo "hips $c --version: exit $rc, printed '$out', expected 'hips $version'"; failed=1
  fi
done
out=$("$hips" --version); rc=$?
[ $rc -eq 0 ] && [ "$out" = "hips $version" ] || { echo "hips --version: exit $rc, '$out'"; failed=1; }
if [ "$n" -lt "$min" ]; then echo "only $n commands listed by hips --help (expected $min)"; failed=1; fi
[ $failed -eq 0 ] && echo "$n commands answer --help and --version ($version)"
exit $failed
