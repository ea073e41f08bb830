#!/usr/bin/python3
"""Imports one walk of the Oxford step-counter data set into the hips recording format.

usage: oxford_import.py WALK_DIR OUT_DIR

WALK_DIR is optimisation/data/<Phone>_<User>_<Surface>_<Position>_<n>/ holding accelerometer.csv
(t_ns,accuracy,ax,ay,az) and stepcounter.csv (t_ns,foot1,foot2). Writes:
  OUT_DIR/recording.csv      acc rows only (no gyr, no mag), t_us relative to the first sample
  OUT_DIR/truth_steps.txt    the true step count: 0->1 changes of either foot switch
  OUT_DIR/truth_steps.csv    t_us,foot of each true step (same time origin as the recording)
When optimisation/stats.csv is found (two levels up), its total is compared and any disagreement
reported on stderr.
"""

import argparse
import csv
import math
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import dataset_common as common  # noqa: E402


def walk_fields(name):
    """(phone, user, surface, position, n) from a walk folder name; None parts if it differs."""
    parts = name.split("_")
    if len(parts) == 5:
        return tuple(parts)
    return (None, None, None, None, None)


def placement_key(position):
    """The data set spells some placements two ways (ArmBand/Armband, Backpocket/BackPocket)."""
    return (position or "unknown").lower()


def _report(log, state, msg, max_reported=20):
    state["bad"] += 1
    if log and state["bad"] <= max_reported:
        log.write(msg + "\n")


def read_accelerometer(path, log=sys.stderr):
    """Rows of accelerometer.csv as (t_ns int, (ax, ay, az)). Times are Python ints throughout:
    t_ns ~ 5.8e14 does not survive a trip through a double at nanosecond resolution.
    Bad rows (field count, number syntax, NaN, time going back) are reported and skipped."""
    rows = []
    state = {"bad": 0, "backwards": 0}
    prev = None
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        for line_no, line in enumerate(f, start=1):
            text = line.strip()
            if not text:
                continue
            fields = text.split(",")
            if len(fields) != 5:
                _report(log, state, "%s:%d: expected 5 fields (t_ns,accuracy,ax,ay,az), got %d; "
                        "row skipped" % (path, line_no, len(fields)))
                continue
            try:
                t = int(fields[0])
            except ValueError:
                _report(log, state, "%s:%d: field t_ns: not an integer; row skipped"
                        % (path, line_no))
                continue
            try:
                a = tuple(float(x) for x in fields[2:5])
            except ValueError:
                _report(log, state, "%s:%d: field ax/ay/az: not a number; row skipped"
                        % (path, line_no))
                continue
            if not all(math.isfinite(x) for x in a):
                _report(log, state, "%s:%d: field ax/ay/az: not finite; row skipped"
                        % (path, line_no))
                continue
            if prev is not None and t < prev:
                state["backwards"] += 1
                _report(log, state, "%s:%d: field t_ns: earlier than the row before; row skipped"
                        % (path, line_no))
                continue
            prev = t
            rows.append((t, a))
    return rows, state


def count_steps(path, log=sys.stderr):
    """True steps of stepcounter.csv: each 0->1 change of either foot between consecutive rows.
    The state of the first row is not a change (a foot already down at the start is no step).
    Returns (count, [(t_ns, foot)], bad_rows)."""
    events = []
    state = {"bad": 0}
    prev = None
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        for line_no, line in enumerate(f, start=1):
            text = line.strip()
            if not text:
                continue
            fields = [x.strip() for x in text.split(",")]
            if len(fields) != 3:
                _report(log, state, "%s:%d: expected 3 fields (t_ns,foot1,foot2); row skipped"
                        % (path, line_no))
                continue
            try:
                t = int(fields[0])
                s = (int(fields[1]), int(fields[2]))
            except ValueError:
                _report(log, state, "%s:%d: not integers; row skipped" % (path, line_no))
                continue
            if s[0] not in (0, 1) or s[1] not in (0, 1):
                _report(log, state, "%s:%d: foot state not 0/1; row skipped" % (path, line_no))
                continue
            if prev is not None:
                for foot in (0, 1):
                    if prev[foot] == 0 and s[foot] == 1:
                        events.append((t, foot + 1))
            prev = s
    return len(events), events, state["bad"]


def load_stats(path):
    """{walk: true steps} from optimisation/stats.csv (header `#dir, ..., steps`)."""
    out = {}
    with open(path, "r", encoding="utf-8", errors="replace", newline="") as f:
        for line_no, row in enumerate(csv.reader(f), start=1):
            if not row or row[0].lstrip().startswith("#"):
                continue
            try:
                out[row[0].strip()] = int(row[-1])
            except (ValueError, IndexError):
                raise common.InputError("%s:%d: field steps: not an integer" % (path, line_no))
    return out


def stats_path_for(walk_dir):
    return os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(walk_dir))), "stats.csv")


def import_walk(walk_dir, out_dir, log=sys.stderr):
    """Imports one walk; returns a summary dict. Raises InputError when nothing usable is left."""
    walk = os.path.basename(os.path.normpath(walk_dir))
    acc_path = os.path.join(walk_dir, "accelerometer.csv")
    step_path = os.path.join(walk_dir, "stepcounter.csv")
    for p in (acc_path, step_path):
        if not os.path.isfile(p):
            raise common.InputError("%s: file missing" % p)
    rows, astate = read_accelerometer(acc_path, log)
    if not rows:
        raise common.InputError("%s: no usable accelerometer row" % acc_path)
    steps, events, step_bad = count_steps(step_path, log)

    phone, user, surface, position, _ = walk_fields(walk)
    # Time origin: the first accelerometer sample. Relative microseconds keep every value small
    # and exact wherever the estimator turns a time difference into a double; the absolute
    # origin is kept in the metadata (t0_ns) so nothing is lost.
    t0 = rows[0][0]
    meta = [
        ("device", "Oxford step counter %s (%s phone)" % (walk, phone or "unknown")),
        ("mount", "phone carried %s; phone frame, orientation unknown and changing "
                  "(not the waist mount)" % (position or "unknown")),
        ("source", "Oxford-step-counter/DataSet optimisation (Brynes, Salvi, Velardo, Tarassenko), "
                   "CC BY 4.0; imported by tools/datasets/oxford_import.py"),
        ("t0_ns", str(t0)),
    ]
    os.makedirs(out_dir, exist_ok=True)
    rec = os.path.join(out_dir, "recording.csv")
    dup = 0
    prev_us = None
    fn = common.fnum
    lines = [common.recording_header(meta)]
    for t, a in rows:
        t_us = (t - t0 + 500) // 1000  # round half up, integers only
        if prev_us is not None and t_us == prev_us:
            dup += 1  # two samples within one microsecond: keep the first (acc rows must differ)
            continue
        prev_us = t_us
        lines.append("%d,acc,%s,%s,%s\n" % (t_us, fn(a[0]), fn(a[1]), fn(a[2])))
    with open(rec, "w", encoding="ascii", newline="\n") as out:
        out.write("".join(lines))
    with open(os.path.join(out_dir, "truth_steps.txt"), "w", encoding="ascii") as out:
        out.write("%d\n" % steps)
    with open(os.path.join(out_dir, "truth_steps.csv"), "w", encoding="ascii") as out:
        out.write("t_us,foot\n")
        for t, foot in events:
            # floor division rounds half up for times before t0 as well
            out.write("%d,%d\n" % ((t - t0 + 500) // 1000, foot))

    stats_steps = None
    sp = stats_path_for(walk_dir)
    if os.path.isfile(sp):
        try:
            stats_steps = load_stats(sp).get(walk)
        except common.InputError as exc:
            if log:
                log.write("%s\n" % exc)
        if stats_steps is not None and stats_steps != steps and log:
            log.write("%s: %d steps counted from %s, stats.csv says %d\n"
                      % (walk, steps, step_path, stats_steps))
    duration_us = (rows[-1][0] - t0 + 500) // 1000
    return {"walk": walk, "phone": phone, "user": user, "surface": surface, "position": position,
            "samples": len(rows) - dup, "duration_us": duration_us,
            "bad_rows": astate["bad"], "backwards": astate["backwards"], "duplicates": dup,
            "step_bad_rows": step_bad, "truth_steps": steps, "stats_steps": stats_steps,
            "recording": rec}


def main(argv=None):
    ap = argparse.ArgumentParser(description="Import one Oxford step-counter walk as a hips "
                                             "recording.")
    ap.add_argument("walk_dir", metavar="WALK_DIR")
    ap.add_argument("out_dir", metavar="OUT_DIR")
    args = ap.parse_args(argv)
    try:
        s = import_walk(args.walk_dir, args.out_dir)
    except (common.InputError, OSError) as exc:
        sys.stderr.write("oxford_import: %s\n" % exc)
        return common.EXIT_INPUT
    rate = s["samples"] / (s["duration_us"] * 1e-6) if s["duration_us"] > 0 else float("nan")
    agree = ""
    if s["stats_steps"] is not None:
        agree = " (stats.csv: %d%s)" % (s["stats_steps"],
                                        "" if s["stats_steps"] == s["truth_steps"] else " DISAGREES")
    print("%s: %d acc samples, %.1f s, mean %.0f Hz, %d bad rows; true steps %d%s -> %s"
          % (s["walk"], s["samples"], s["duration_us"] * 1e-6, rate, s["bad_rows"],
             s["truth_steps"], agree, args.out_dir))
    return common.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
