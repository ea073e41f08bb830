#!/usr/bin/python3
"""Attitude evaluation of `hips replay` on the BROAD trials, scored as the benchmark defines it.

usage: broad_eval.py --hips HIPS [--data DIR] [--work DIR] [--jobs 2] [--trials SUBSTR]
                     [--half all|even|odd] [--check]

For each trial: import (broad_import.py), run `hips replay recording.csv -o /dev/null
--attitude-out att.csv`, align the attitude row at t_us with the sample at the same t_us, and
score q_err = q_est * conj(q_gt): total 2 acos|w|, heading 2 atan(|z/w|), inclination
2 acos(sqrt(w^2 + z^2)); RMSE in degrees over the samples with movement true and non-NaN truth.
A group's figure is the plain mean of its trials' RMSEs.

--check: exit 1 unless mean total RMSE over all trials <= 3.0 deg and each of the groups
undisturbed / disturbed has a total RMSE below the tuned Fusion figure (2.66 / 5.23 deg), every
scored sample has an estimate, and at most 1 step per minute is counted over all trials (nobody
walks in BROAD: the track's `steps`; issue 12's target). On a subset (--half, --trials) a group
the subset holds less than half of is not compared with those figures, which are means over all
its trials (the odd half holds one of the six disturbed trials, 27, the hardest):
tools/attitude/vqf_groups.py compares with VQF on the same trials. Exit 77 (with --check; 0 without) when the data or hips is absent.

--half even|odd: only the trials whose number (the file name's leading digits) is even or odd.
Defaults are tuned on the even half; the odd half is held out (docs/datasets.md).
"""

import argparse
import concurrent.futures
import json
import math
import os
import shutil
import sys
import tempfile

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import dataset_common as common  # noqa: E402

try:
    import numpy as np
except ImportError as exc:  # pragma: no cover
    sys.stderr.write("broad_eval: needs python3-numpy (Debian): %s\n" % exc)
    sys.exit(common.EXIT_INPUT)

# Reference figures of shared/data/broad/README.md (mean of per-trial RMSE on these 13 trials, deg:
# total, heading, inclination).
REFERENCES = [
    ("VQF 9D", {"all": (2.67, 2.55, 0.60), "undisturbed": (1.49, 1.37, 0.49),
                "disturbed": (4.04, 3.93, 0.72)}),
    ("Fusion tuned", {"all": (3.85, 3.46, 1.51), "undisturbed": (2.66, 2.33, 1.24),
                      "disturbed": (5.23, 4.79, 1.82)}),
    ("Madgwick", {"all": (5.71, 4.57, 2.85), "undisturbed": (4.57, 3.59, 2.56),
                  "disturbed": (7.04, 5.72, 3.18)}),
]
TARGET_MEAN_TOTAL_DEG = 3.0
# The BROAD trials are an IMU rotated, moved, tapped and shaken by hand: nobody walks. Issue 12:
# at most one counted step per minute of such motion (over all trials).
TARGET_MAX_STEPS_PER_MIN = 1.0
MAIN_GROUPS = ("undisturbed", "disturbed")


# ---------------------------------------------------------------------------- quaternion scoring
def quat_conj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_mul(a, b):
    """Hamilton product of (N,4) arrays, scalar first."""
    w1, x1, y1, z1 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    w2, x2, y2, z2 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                     w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                     w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], axis=-1)


def normalise(q):
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return q / n


def error_angles(q_est, q_gt):
    """Per-sample (total, heading, inclination) errors in radians of q_err = q_est * conj(q_gt)."""
    q_err = quat_mul(normalise(np.asarray(q_est, float)), quat_conj(normalise(np.asarray(q_gt, float))))
    w = np.abs(q_err[..., 0])
    z = np.abs(q_err[..., 3])
    total = 2.0 * np.arccos(np.clip(w, 0.0, 1.0))
    # 2 atan(|z/w|) written with atan2 so that w = 0 gives pi rather than a division by zero.
    heading = 2.0 * np.arctan2(z, w)
    incl = 2.0 * np.arccos(np.clip(np.sqrt(w * w + z * z), 0.0, 1.0))
    return total, heading, incl


def rmse_deg(err_rad, mask):
    sel = err_rad[mask]
    if sel.size == 0:
        return float("nan")
    return math.degrees(math.sqrt(float(np.mean(sel * sel))))


def score_trial(q_est, q_gt, movement):
    """RMSEs (deg) over movement samples with finite truth. Samples of the scored set without an
    estimate (NaN q_est) are not scored but counted in `missing`."""
    q_est = np.asarray(q_est, float)
    q_gt = np.asarray(q_gt, float)
    truth_ok = np.all(np.isfinite(q_gt), axis=1)
    scored = np.asarray(movement, bool) & truth_ok
    est_ok = np.all(np.isfinite(q_est), axis=1)
    use = scored & est_ok
    total, heading, incl = error_angles(np.where(est_ok[:, None], q_est, 1.0),
                                        np.where(truth_ok[:, None], q_gt, 1.0))
    return {"total": rmse_deg(total, use), "heading": rmse_deg(heading, use),
            "incl": rmse_deg(incl, use), "scored": int(use.sum()),
            "missing": int((scored & ~est_ok).sum())}


def align(t_truth, t_att, q_att):
    """q_est for each truth time: the attitude row at exactly the same t_us (the last one if the
    file repeats a time), NaN where there is none."""
    t_truth = np.asarray(t_truth, dtype=np.int64)
    t_att = np.asarray(t_att, dtype=np.int64)
    out = np.full((t_truth.size, 4), np.nan)
    if t_att.size == 0:
        return out
    order = np.argsort(t_att, kind="stable")
    ts = t_att[order]
    qs = np.asarray(q_att, float)[order]
    # last row of each run of equal times
    last = np.r_[ts[1:] != ts[:-1], True]
    ts, qs = ts[last], qs[last]
    pos = np.searchsorted(ts, t_truth)
    pos_c = np.minimum(pos, ts.size - 1)
    hit = ts[pos_c] == t_truth
    out[hit] = qs[pos_c[hit]]
    return out


# ---------------------------------------------------------------------------------- file reading
def read_attitude(path, max_reported=10, log=sys.stderr):
    """Reads `t_us,qw,qx,qy,qz`. Bad rows are reported with their line number and skipped.
    Returns (t int64 array, q (N,4) array, stats dict)."""
    ts, qs = [], []
    bad = 0
    nonunit = 0
    with open(path, "r", encoding="utf-8", errors="replace") as f:
        idx = common.read_csv_header(path, f, ["t_us", "qw", "qx", "qy", "qz"])
        cols = [idx["qw"], idx["qx"], idx["qy"], idx["qz"]]
        ct = idx["t_us"]
        width = max(cols + [ct]) + 1
        for line_no, line in enumerate(f, start=2):
            fields = line.rstrip("\r\n").split(",")
            if len(fields) < width:
                if line.strip():
                    bad += 1
                    if bad <= max_reported and log:
                        log.write("%s:%d: expected %d fields; row skipped\n" % (path, line_no, width))
                continue
            try:
                t = int(fields[ct])
                q = [float(fields[c]) for c in cols]
            except ValueError:
                bad += 1
                if bad <= max_reported and log:
                    log.write("%s:%d: t_us not an integer or q not numbers; row skipped\n"
                              % (path, line_no))
                continue
            if not all(math.isfinite(v) for v in q):
                bad += 1
                if bad <= max_reported and log:
                    log.write("%s:%d: non-finite quaternion; row skipped\n" % (path, line_no))
                continue
            n = math.sqrt(sum(v * v for v in q))
            if abs(n - 1.0) > 1e-3:
                nonunit += 1
            ts.append(t)
            qs.append(q)
    return (np.array(ts, dtype=np.int64), np.array(qs, dtype=float).reshape(-1, 4),
            {"bad_rows": bad, "non_unit": nonunit, "rows": len(ts)})


def read_truth(path):
    """Reads truth_quat.csv written by broad_import.py."""
    ts, qs, mv = [], [], []
    with open(path, "r", encoding="ascii") as f:
        idx = common.read_csv_header(path, f, ["t_us", "qw", "qx", "qy", "qz", "movement"])
        cols = [idx[c] for c in ("qw", "qx", "qy", "qz")]
        for line_no, line in enumerate(f, start=2):
            fields = line.rstrip("\n").split(",")
            try:
                ts.append(int(fields[idx["t_us"]]))
                qs.append([float(fields[c]) if fields[c] else float("nan") for c in cols])
                mv.append(fields[idx["movement"]].strip() == "1")
            except (ValueError, IndexError):
                raise common.InputError("%s:%d: malformed truth row" % (path, line_no))
    return np.array(ts, dtype=np.int64), np.array(qs, dtype=float).reshape(-1, 4), np.array(mv, bool)


# ---------------------------------------------------------------------------------------- groups
def load_groups(data_dir):
    """{trial: [group, ...]} from trials.json, or None when absent/unreadable."""
    path = os.path.join(data_dir, "trials.json")
    try:
        with open(path, "r", encoding="utf-8") as f:
            j = json.load(f)
        return {name: list(t.get("groups", [])) for name, t in j["trials"].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def groups_of(trial, table):
    """Groups of a trial: trials.json when it lists the trial, else the file name's second part."""
    if table and trial in table:
        return [g for g in table[trial] if g != "all_trials"]
    parts = trial.split("_")
    return [parts[1]] if len(parts) > 1 and parts[1] in MAIN_GROUPS else []


def group_means(results, table):
    """{group: (n, total, heading, incl)} over trials with a score; 'all' is every trial."""
    members = {"all": []}
    for r in results:
        if r.get("score") is None:
            continue
        members["all"].append(r)
        for g in groups_of(r["trial"], table):
            members.setdefault(g, []).append(r)
    out = {}
    for g, rs in members.items():
        out[g] = (len(rs), common.mean(r["score"]["total"] for r in rs),
                  common.mean(r["score"]["heading"] for r in rs),
                  common.mean(r["score"]["incl"] for r in rs))
    return out


def check_targets(results, means, expected_trials, group_sizes=None):
    """List of failed targets (empty when all hold). `group_sizes`: on a subset of the trials,
    each group's number of trials in the whole set; a group the subset holds less than half of
    is not compared with the reference figures, which are means over all its trials (one hard
    trial against a mean over easier ones says nothing of the filter)."""
    fails = []
    failed_runs = [r["trial"] for r in results if r.get("score") is None]
    if failed_runs:
        fails.append("trial(s) without a score: " + ", ".join(failed_runs))
    if len(results) < expected_trials:
        fails.append("only %d of %d trials evaluated" % (len(results), expected_trials))
    missing = [r["trial"] for r in results if r.get("score") and r["score"]["missing"] > 0]
    if missing:
        fails.append("scored samples without an attitude estimate in: " + ", ".join(missing))
    steps, minutes, rate = steps_per_minute(results)
    if not rate <= TARGET_MAX_STEPS_PER_MIN:
        fails.append("%d steps counted in %.1f min of motion without walking (%.2f/min > %.1f)"
                     % (steps, minutes, rate, TARGET_MAX_STEPS_PER_MIN))
    if "all" not in means or not means["all"][0]:
        fails.append("no trial scored")
        return fails
    total = means["all"][1]
    if not total <= TARGET_MEAN_TOTAL_DEG:
        fails.append("mean total RMSE %.2f deg > %.1f deg" % (total, TARGET_MEAN_TOTAL_DEG))
    fusion = dict(REFERENCES)["Fusion tuned"]
    for g in MAIN_GROUPS:
        if group_sizes and 2 * (means[g][0] if g in means else 0) < group_sizes.get(g, 0):
            continue
        if g not in means:
            fails.append("group %s: no trial scored" % g)
            continue
        if not means[g][1] < fusion[g][0]:
            fails.append("group %s: total RMSE %.2f deg not below tuned Fusion's %.2f deg"
                         % (g, means[g][1], fusion[g][0]))
    return fails


def read_track_steps(path):
    """(steps counted, minutes of recording) of a hips track."""
    first = last = None
    with open(path) as f:
        cols = common.read_csv_header(path, f, ["t_us", "steps"])
        for line in f:
            if line.strip():
                last = line
                first = first or line
    if last is None:
        raise common.InputError("%s: track has no data rows" % path)
    t = [int(x.split(",")[cols["t_us"]]) for x in (first, last)]
    return common.final_steps(path), (t[1] - t[0]) * 1e-6 / 60.0


def steps_per_minute(results):
    steps = sum(r.get("steps", 0) for r in results)
    minutes = sum(r.get("minutes", 0.0) for r in results)
    return steps, minutes, (steps / minutes if minutes > 0 else 0.0)


# ------------------------------------------------------------------------------------ evaluation
def evaluate_trial(hips, hips_args, hdf5_path, work_dir, shifts=0, keep=True):
    """Imports, replays and scores one trial (runs in a worker process); without `keep` its
    files (~20 MB a trial) are removed as soon as it is scored."""
    import broad_import  # local: the worker imports h5py only when it needs it

    trial = broad_import.trial_name(hdf5_path)
    out = os.path.join(work_dir, trial)
    res = {"trial": trial, "score": None, "error": None}
    try:
        summary = broad_import.import_trial(hdf5_path, out, log=None)
        res["dropped_rows"] = summary["dropped_rows"]
        att = os.path.join(out, "att.csv")
        track = os.path.join(out, "track.csv")
        ok, msg = common.run_replay(hips, summary["recording"], track, attitude=att,
                                   extra=hips_args)
        if not ok:
            res["error"] = msg
            return res
        if not os.path.exists(att):
            res["error"] = "hips replay wrote no attitude file"
            return res
        res["steps"], res["minutes"] = read_track_steps(track)
        t_att, q_att, astats = read_attitude(att, log=None)
        res["att"] = astats
        t_gt, q_gt, mv = read_truth(summary["truth"])
        q_est = align(t_gt, t_att, q_att)
        res["score"] = score_trial(q_est, q_gt, mv)
        if shifts:
            # Diagnostic only (the score above is the benchmark's): the total RMSE when the
            # estimate of sample k+s is compared with the truth of sample k.
            step = int(t_gt[1] - t_gt[0]) if t_gt.size > 1 else 0
            res["shift_total"] = {
                s: score_trial(align(t_gt, t_att - s * step, q_att), q_gt, mv)["total"]
                for s in range(-shifts, shifts + 1)}
    except (common.InputError, OSError, ValueError) as exc:
        res["error"] = str(exc)
    except Exception as exc:  # noqa: BLE001 - one bad trial must not stop the others
        res["error"] = "internal error: %s: %s" % (type(exc).__name__, exc)
    finally:
        if not keep:
            shutil.rmtree(out, ignore_errors=True)
    return res


def trial_number(path):
    """The number a BROAD trial file starts with (02_undisturbed_... -> 2)."""
    digits = os.path.basename(path).split("_")[0]
    if not digits.isdigit():
        raise common.InputError("%s: file name does not start with a trial number" % path)
    return int(digits)


def fmt3(v):
    return "%5.2f / %5.2f / %5.2f" % v


def print_report(results, means, table, out=sys.stdout):
    w = max([len(r["trial"]) for r in results] + [10])
    out.write("\nBROAD attitude RMSE per trial, deg (movement samples, non-NaN truth)\n")
    out.write("%-*s  %7s %7s %7s  %7s %7s  %s\n" % (w, "trial", "total", "heading", "incl",
                                                  "scored", "missing", "notes"))
    for r in results:
        s = r.get("score")
        notes = []
        if r.get("error"):
            notes.append("ERROR: " + r["error"])
        a = r.get("att") or {}
        if a.get("bad_rows"):
            notes.append("%d bad attitude rows" % a["bad_rows"])
        if a.get("non_unit"):
            notes.append("%d non-unit q" % a["non_unit"])
        if s:
            out.write("%-*s  %7.2f %7.2f %7.2f  %7d %7d  %s\n" % (
                w, r["trial"], s["total"], s["heading"], s["incl"], s["scored"], s["missing"],
                "; ".join(notes)))
        else:
            out.write("%-*s  %7s %7s %7s  %7s %7s  %s\n" % (w, r["trial"], "-", "-", "-", "-", "-",
                                                          "; ".join(notes)))
    out.write("\nGroups: mean of trial RMSEs, deg, total / heading / inclination\n")
    head = "%-18s %3s  %-21s" % ("group", "n", "hips")
    for name, _ in REFERENCES:
        head += "  %-21s" % name
    out.write(head + "\n")
    order = ["all", "undisturbed", "disturbed"]
    order += sorted(g for g in means if g not in order)
    for g in order:
        if g not in means:
            continue
        n, t, h, i = means[g]
        line = "%-18s %3d  %-21s" % (g, n, fmt3((t, h, i)))
        for _, ref in REFERENCES:
            line += "  %-21s" % (fmt3(ref[g]) if g in ref else "")
        out.write(line + "\n")
    steps, minutes, rate = steps_per_minute(results)
    out.write("\nSteps counted (nobody walks in BROAD): %d in %.1f min, %.2f per minute (%s)\n"
              % (steps, minutes, rate, ", ".join("%s %d" % (r["trial"][:2], r.get("steps", 0))
                                                 for r in results)))
    if table is None:
        out.write("(trials.json not found: groups taken from the file names)\n")
    out.flush()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("--hips", help="the hips executable (default: $HIPS_BIN)")
    ap.add_argument("--data", default=os.path.join(common.DEFAULT_SHARED, "data", "broad"),
                    help="folder of the BROAD .hdf5 files (default: %(default)s)")
    ap.add_argument("--work", help="keep imported recordings and attitude files here "
                                   "(default: a temporary folder, removed afterwards)")
    ap.add_argument("--jobs", type=int, default=2, help="parallel trials (default 2)")
    ap.add_argument("--trials", help="only trials whose name contains this text")
    common.add_half_argument(ap, "trials")
    ap.add_argument("--hips-arg", action="append", default=[], metavar="ARG",
                    help="extra argument for hips replay (repeatable), e.g. "
                         "--hips-arg=--attitude --hips-arg=complementary")
    ap.add_argument("--diag-shift", type=int, default=0, metavar="N",
                    help="diagnostic: also print the mean total RMSE when the estimate of sample "
                         "k+s is scored against the truth of sample k, s = -N..N (a lag check; "
                         "the official score is always s = 0)")
    ap.add_argument("--check", action="store_true",
                    help="exit 1 unless the targets hold (see the header of this file)")
    args = ap.parse_args(argv)

    if not os.path.isdir(args.data):
        return common.skip("BROAD data folder %s is absent" % args.data, args.check)
    files = sorted(os.path.join(args.data, f) for f in os.listdir(args.data)
                   if f.endswith(".hdf5"))
    if not files:
        return common.skip("no .hdf5 trial in %s" % args.data, args.check)
    expected = len(files)
    all_trials = [os.path.splitext(os.path.basename(f))[0] for f in files]
    try:
        files = [f for f in files if common.in_half(trial_number(f), args.half)]
    except common.InputError as exc:
        sys.stderr.write("broad_eval: %s\n" % exc)
        return common.EXIT_INPUT
    if args.trials:
        files = [f for f in files if args.trials in os.path.basename(f)]
    if not files:
        sys.stderr.write("broad_eval: no trial of half %s has a name containing %r\n"
                         % (args.half, args.trials or ""))
        return common.EXIT_INPUT
    hips = common.find_hips(args.hips)
    if not hips:
        return common.skip("hips executable not found (--hips %s, HIPS_BIN=%s)"
                           % (args.hips, os.environ.get("HIPS_BIN", "")), args.check)
    table = load_groups(args.data)

    work = args.work or tempfile.mkdtemp(prefix="hips_broad_")
    os.makedirs(work, exist_ok=True)
    print("BROAD: %d trial(s) (%s) from %s, hips %s %s, work %s"
          % (len(files), common.half_label(args.half), args.data, hips,
             " ".join(["replay"] + args.hips_arg), work))
    sys.stdout.flush()
    try:
        jobs = max(1, args.jobs)
        with concurrent.futures.ProcessPoolExecutor(max_workers=jobs) as pool:
            futs = [pool.submit(evaluate_trial, hips, args.hips_arg, f, work,
                                args.diag_shift, bool(args.work)) for f in files]
            results = []
            for fut in futs:
                r = fut.result()
                s = r.get("score")
                print("  %s: %s" % (r["trial"], ("total %.2f deg" % s["total"]) if s
                                    else "ERROR " + str(r["error"])))
                sys.stdout.flush()
                results.append(r)
    finally:
        if not args.work:
            shutil.rmtree(work, ignore_errors=True)

    means = group_means(results, table)
    print_report(results, means, table)
    if args.diag_shift:
        scored = [r for r in results if r.get("shift_total")]
        print("\nDiagnostic: mean total RMSE (deg) scoring the estimate of sample k+s against "
              "the truth of sample k")
        for s in range(-args.diag_shift, args.diag_shift + 1):
            print("  s=%+d  %.3f" % (s, common.mean(r["shift_total"][s] for r in scored)))
    sizes = None
    if len(files) < expected:
        print("(subset of trials: the reference figures are for all %d; a group held less than "
              "half is not compared with them; tools/attitude/vqf_groups.py runs VQF on the same "
              "trials)" % expected)
        sizes = {}
        for name in all_trials:
            for g in groups_of(name, table):
                sizes[g] = sizes.get(g, 0) + 1
    if args.check:
        fails = check_targets(results, means, len(files), sizes)
        if fails:
            print("CHECK FAILED:")
            for f in fails:
                print("  - " + f)
            return common.EXIT_FAIL
        print("CHECK PASSED: mean total <= %.1f deg, %s, <= %.1f steps per minute"
              % (TARGET_MEAN_TOTAL_DEG, "each group held at least half below tuned Fusion"
                 if sizes else "each group below tuned Fusion", TARGET_MAX_STEPS_PER_MIN))
    if any(r.get("score") is None for r in results):
        print("some trials failed (see ERROR above)")
        return common.EXIT_FAIL
    return common.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
