#!/bin/sh
# The command line every subcommand shares (docs/formats.md section 5):
# - an unknown option: exit 2, "hips COMMAND: reason" then the --help hint, nothing on stdout;
# - --help: exit 0, the help on stdout, nothing on stderr;
# - "-" as the input reads stdin and "-o -" writes stdout, byte for byte as with files.
#   check_command_line.sh HIPS_BINARY SOURCE_DIR SCRATCH_DIR
hips=$1 src=$2 tmp=$3/command_line
mkdir -p "$tmp"
rec=$src/data/bundled/recording.csv tags=$src/data/bundled/tags.csv
failed=0
fail() { echo "$*"; failed=1; }
commands=$("$hips" --help | awk '/^commands:/ {on = 1; next} on && /^  [a-z]/ {print $1}')
[ -n "$commands" ] || fail "hips --help lists no command"
for c in $commands; do
  "$hips" "$c" --no-such-option >"$tmp/out" 2>"$tmp/err"; rc=$?
  [ $rc -eq 2 ] || fail "hips $c --no-such-option: exit $rc, expected 2"
  [ -s "$tmp/out" ] && fail "hips $c --no-such-option: wrote to stdout"
  case "$(head -1 "$tmp/err")" in
    "hips $c: "*--no-such-option*) ;;
    *) fail "hips $c --no-such-option: first error line '$(head -1 "$tmp/err")'" ;;
  esac
  grep -qx "Run 'hips $c --help' for the options." "$tmp/err" || fail "hips $c: no --help hint"
  "$hips" "$c" --help >"$tmp/out" 2>"$tmp/err"; rc=$?
  [ $rc -eq 0 ] || fail "hips $c --help: exit $rc"
  [ -s "$tmp/err" ] && fail "hips $c --help: wrote to stderr: $(head -1 "$tmp/err")"
  grep -q "^Usage: hips $c" "$tmp/out" || fail "hips $c --help: no 'Usage: hips $c' line"
done
# replay: the recording from stdin, the track to stdout, equal to the files' run.
"$hips" replay "$rec" --tags "$tags" -q -o "$tmp/track.csv" || fail "replay of the file failed"
"$hips" replay - --tags "$tags" -q -o "$tmp/track_stdin.csv" <"$rec" || fail "replay - failed"
cmp -s "$tmp/track.csv" "$tmp/track_stdin.csv" || fail "replay - < REC differs from replay REC"
cat "$rec" | "$hips" replay - --tags "$tags" -q -o - >"$tmp/track_pipe.csv" || fail "replay - -o - failed"
cmp -s "$tmp/track.csv" "$tmp/track_pipe.csv" || fail "replay - -o - from a pipe differs from the file's track"
# export: reads the track once per pass, so stdin is copied to a file first.
for fmt in geojson gpx csv; do
  "$hips" export "$tmp/track.csv" --origin 41.9,12.5 --format $fmt -o "$tmp/file.$fmt" ||
    fail "export $fmt of the file failed"
  cat "$tmp/track.csv" | "$hips" export - --origin 41.9,12.5 --format $fmt -o - >"$tmp/stdin.$fmt" ||
    fail "export - -o - ($fmt) failed"
  cmp -s "$tmp/file.$fmt" "$tmp/stdin.$fmt" || fail "export - ($fmt) differs from export TRACK"
done
# eval: a track from stdin scores as the file does (its column is named stdin).
"$hips" eval "$src/data/bundled/checkpoints.csv" "$tmp/track.csv" | sed 1d >"$tmp/eval_file" ||
  fail "eval of the file failed"
"$hips" eval "$src/data/bundled/checkpoints.csv" - <"$tmp/track.csv" | sed 1d >"$tmp/eval_stdin" ||
  fail "eval - failed"
cmp -s "$tmp/eval_file" "$tmp/eval_stdin" || fail "eval - differs from eval TRACK"
# A usage error creates no output file.
rm -f "$tmp/none.csv"
"$hips" replay "$rec" --step-k 9 -o "$tmp/none.csv" 2>/dev/null; rc=$?
[ $rc -eq 2 ] || fail "replay --step-k 9: exit $rc, expected 2"
[ -e "$tmp/none.csv" ] && fail "replay --step-k 9 left its -o file"
[ $failed -eq 0 ] && echo "every command: --help exit 0, unknown option exit 2 in one style; - is stdin/stdout"
exit $failed
