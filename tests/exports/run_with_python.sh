#!/bin/sh
# run_with_python.sh MODULES SCRIPT [ARGS...]
# Runs SCRIPT with the first Python 3 that can import every module in the comma-separated
# MODULES list (the PATH python3 first, then Debian's /usr/bin/python3). Exits 77 -- ctest's
# SKIP_RETURN_CODE for these tests -- when none can, so an optional tool skips, never fails.
mods="$1"
shift
for py in python3 /usr/bin/python3 /usr/local/bin/python3; do
  command -v "$py" >/dev/null 2>&1 || continue
  if "$py" -c "import sys
for m in sys.argv[1].split(','):
    __import__(m)" "$mods" >/dev/null 2>&1; then
    exec "$py" "$@"
  fi
done
echo "SKIP: no python3 with modules: $mods" >&2
exit 77
