#!/usr/bin/env bash
# Every C++ file of the repository follows .clang-format (the unit test `format`). Usage:
#   check_format.sh SOURCE_DIR CLANG_FORMAT
# Lists each file that differs and exits 1; exits 77 (skipped) without clang-format.
set -euo pipefail
src=$1
fmt=${2:-}
if [ -z "$fmt" ] || ! command -v "$fmt" >/dev/null; then
  echo "format: clang-format not found (Debian 12: apt-get install clang-format): skipped"
  exit 77
fi
cd "$src"
bad=0
while IFS= read -r f; do
  if ! "$fmt" --dry-run --Werror "$f" >/dev/null 2>&1; then
    echo "format: $f differs from .clang-format (clang-format -i $f)"
    bad=1
  fi
done < <(git ls-files 'firmware/*.[ch]pp' 'drivers/*.[ch]pp' 'hal/*.[ch]pp' 'base/*.[ch]pp' \
           'tools/*.[ch]pp' 'tests/*.[ch]pp' 'fuzz/*.[ch]pp' 2>/dev/null ||
         find firmware drivers hal base tools tests fuzz -name '*.[ch]pp')
[ "$bad" -eq 0 ] && echo "format: every C++ file follows .clang-format"
exit "$bad"
