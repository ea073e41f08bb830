"""Shared helpers of the data-set importers and evaluations (standard library only).

Exit codes used by every tool here:
  0  success (or a skip without --check)
  1  --check was asked and a target does not hold, or a run failed
  2  bad usage or unusable input (argparse uses 2 as well)
  77 skipped with --check: the data folder or the hips binary is absent (ctest SKIP_RETURN_CODE)
"""

import os
import subprocess
import sys

EXIT_OK = 0
EXIT_FAIL = 1
EXIT_INPUT = 2
# 77 is the automake/ctest convention for "skipped"; without --check a skip exits 0 so that
# an interactive run is not reported as a failure, with --check it must not look like a pass.
EXIT_SKIP = 77

RECORDING_MAGIC = "# hips-recording 1"
RECORDING_COLUMNS = "t_us,kind,v1,v2,v3"

REPO_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DEFAULT_SHARED = os.environ.get("HIPS_SHARED_DIR", os.path.join(REPO_ROOT, "..", "shared"))


class InputError(Exception):
    """Unusable input; the message names the place (file, line, field)."""


def fnum(x):
    """Shortest text that reads back to exactly the same double (17 significant digits at most)."""
    return repr(float(x))


def meta_value(text):
    """Metadata values are single-line free text."""
    return " ".join(str(text).split())


def recording_header(meta):
    """Header lines of a recording (docs/formats.md section 1) for the given (key, value) pairs."""
    lines = [RECORDING_MAGIC]
    for key, value in meta:
        lines.append("# %s: %s" % (key, meta_value(value)))
    lines.append(RECORDING_COLUMNS)
    return "\n".join(lines) + "\n"


def find_hips(arg):
    """The hips executable from --hips or $HIPS_BIN; None when neither names an executable."""
    path = arg or os.environ.get("HIPS_BIN", "")
    if path and os.path.isfile(path) and os.access(path, os.X_OK):
        return os.path.abspath(path)
    return None


def skip(message, check):
    """Prints the skip reason and returns the exit code for it."""
    print("SKIP: " + message)
    sys.stdout.flush()
    return EXIT_SKIP if check else EXIT_OK


def run_replay(hips, recording, track, attitude=None, extra=(), timeout_s=1800):
    """Runs `hips replay RECORDING -o TRACK [--attitude-out FILE]`. Returns (ok, message)."""
    cmd = [hips, "replay", recording, "-o", track]
    if attitude:
        cmd += ["--attitude-out", attitude]
    cmd += list(extra)
    try:
        proc = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              timeout=timeout_s, check=False)
    except subprocess.TimeoutExpired:
        return False, "hips replay timed out after %d s" % timeout_s
    except OSError as exc:
        return False, "cannot run %s: %s" % (hips, exc)
    err = proc.stderr.decode("utf-8", "replace").strip()
    if proc.returncode != 0:
        last = err.splitlines()[-1] if err else "(no message)"
        return False, "hips replay exited with %d: %s" % (proc.returncode, last)
    return True, err


def read_csv_header(path, f, required):
    """Reads the header row of a CSV produced by hips; returns {column: index}."""
    line = f.readline()
    if not line:
        raise InputError("%s:1: empty file (expected a header row)" % path)
    cols = [c.strip() for c in line.strip().split(",")]
    index = {c: i for i, c in enumerate(cols)}
    missing = [c for c in required if c not in index]
    if missing:
        raise InputError("%s:1: header lacks column(s) %s" % (path, ",".join(missing)))
    return index


def final_steps(track_path):
    """The `steps` value of the last data row of a track CSV (docs/formats.md section 3)."""
    with open(track_path, "r", encoding="utf-8", errors="replace") as f:
        index = read_csv_header(track_path, f, ["t_us", "steps"])
        col = index["steps"]
        last = None
        last_no = 0
        for line_no, line in enumerate(f, start=2):
            if line.strip():
                last, last_no = line, line_no
    if last is None:
        raise InputError("%s: track has no data rows" % track_path)
    fields = last.rstrip("\r\n").split(",")
    if col >= len(fields) or not fields[col].strip():
        raise InputError("%s:%d: field steps: missing" % (track_path, last_no))
    text = fields[col].strip()
    try:
        value = float(text)
    except ValueError:
        raise InputError("%s:%d: field steps: not a number (%r)" % (track_path, last_no, text))
    if value != value or value < 0 or value != int(value):
        raise InputError("%s:%d: field steps: not a count (%r)" % (track_path, last_no, text))
    return int(value)


def median(values):
    v = sorted(values)
    n = len(v)
    if n == 0:
        return float("nan")
    return v[n // 2] if n % 2 else 0.5 * (v[n // 2 - 1] + v[n // 2])


def mean(values):
    v = list(values)
    return sum(v) / len(v) if v else float("nan")


# Issue 12's held-out procedure: each data set splits by the number in its file names into an
# even and an odd half. Defaults are chosen on TUNING_HALF (with the robustness benchmark); the
# other half is the held-out check, reported beside it (docs/datasets.md).
HALVES = ("all", "even", "odd")
TUNING_HALF = "even"


def add_half_argument(ap, numbered):
    ap.add_argument("--half", choices=HALVES, default="all",
                    help="only the %s with an even or an odd number; defaults are tuned on the "
                         "%s half, the other is held out (default: %%(default)s)"
                         % (numbered, TUNING_HALF))


def in_half(number, half):
    """True when a trial or walk numbered `number` belongs to `half` (all, even or odd)."""
    if half == "all":
        return True
    if half not in HALVES:
        raise ValueError("half must be one of %s, not %r" % (", ".join(HALVES), half))
    return (number % 2 == 0) == (half == "even")


def half_label(half):
    """What a report prints about the half it covers."""
    if half == "all":
        return "all"
    role = "tuning half" if half == TUNING_HALF else "held-out half"
    return "%s-numbered only, the %s" % (half, role)
