#!/usr/bin/python3
"""HIPS and VQF side by side on the BROAD trials, per group and per half (issue 12).

usage: vqf_groups.py --hips HIPS [--data DIR] [--jobs 1] [--hips-arg ARG ...] [--markdown]
                     [--check]

For each trial: `hips replay` scored as tools/datasets/broad_eval.py scores it (the same import,
alignment and scoring code), and VQF 9D (PyPI `vqf`, default parameters, online: one
updateBatch over the trial's samples, Ts = 1/rate) on the very same samples and truth. Groups
are those of the data's trials.json (undisturbed / disturbed and the finer ones: rotation,
translation, combined, slow, fast, breaks, the kinds of disturbance); a group's figure is the
plain mean of its trials' RMSEs, as the benchmark defines it. The halves: trials with an even and
with an odd number, each scored on its own (issue 12: a figure that differs much between
halves is tuned, not learnt).

VQF is not part of the project: install it in a venv (`python3 -m venv --system-site-packages
V && V/bin/pip install vqf`; h5py and numpy come from Debian) and run this script with V's
python.

--check: exit 1 unless the mean total RMSE is <= 3.0 deg and, in undisturbed and disturbed,
HIPS's total RMSE is no worse than VQF's. Exit 77 (with --check; 0 without) when the data, hips
or vqf is absent.
"""

import argparse
import concurrent.futures
import os
import shutil
import sys
import tempfile

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "datasets"))

import dataset_common as common  # noqa: E402

try:
    import numpy as np
except ImportError as exc:  # pragma: no cover
    sys.stderr.write("vqf_groups: needs python3-numpy (Debian): %s\n" % exc)
    sys.exit(common.EXIT_INPUT)

import broad_eval  # noqa: E402

HALVES = (("all", lambda n: True), ("even", lambda n: n % 2 == 0), ("odd", lambda n: n % 2 == 1))


def vqf_quat(d):
    """VQF 9D's attitude (N,4), online, default parameters, on a trial loaded by broad_import."""
    import vqf
    f = vqf.VQF(1.0 / float(d["rate"]))
    gyr, acc, mag = (np.ascontiguousarray(d[k]) for k in ("imu_gyr", "imu_acc", "imu_mag"))
    # VQF takes no NaN: a sample the recording lacks keeps the last good one (as hips skips it).
    for a in (gyr, acc, mag):
        bad = ~np.all(np.isfinite(a), axis=1)
        for i in np.flatnonzero(bad):
            a[i] = a[i - 1] if i > 0 else 0.0
    return f.updateBatch(gyr, acc, mag)["quat9D"]


def vqf_score(hdf5_path):
    """BROAD's scores of VQF 9D on one trial."""
    import broad_import
    d = broad_import.load_trial(hdf5_path)
    return broad_eval.score_trial(vqf_quat(d), d["opt_quat"], d["movement"])


def trial_number(name):
    head = name.split("_", 1)[0]
    return int(head) if head.isdigit() else -1


def group_table(rows, table, which):
    """{group: (n, hips (t, h, i), vqf (t, h, i))} over the trials of one half."""
    out = {}
    for half, keep in HALVES:
        if half != which:
            continue
        sel = [r for r in rows if keep(trial_number(r["trial"]))]
        means_h = broad_eval.group_means([{"trial": r["trial"], "score": r["hips"]} for r in sel],
                                         table)
        means_v = broad_eval.group_means([{"trial": r["trial"], "score": r["vqf"]} for r in sel],
                                         table)
        for g, (n, t, h, i) in means_h.items():
            out[g] = (n, (t, h, i), means_v[g][1:])
    return out


def group_order(groups):
    first = ["all", "undisturbed", "disturbed"]
    return [g for g in first if g in groups] + sorted(g for g in groups if g not in first)


def print_tables(rows, table, markdown, out=sys.stdout):
    full = group_table(rows, table, "all")
    even = group_table(rows, table, "even")
    odd = group_table(rows, table, "odd")
    if markdown:
        out.write("| group | n | HIPS total / heading / incl | VQF 9D total / heading / incl | "
                  "HIPS even / odd (total) | VQF even / odd (total) |\n|---|---|---|---|---|---|\n")
    else:
        out.write("%-18s %3s  %-21s  %-21s  %-15s  %-15s\n" % (
            "group", "n", "HIPS t / h / i", "VQF 9D t / h / i", "HIPS even/odd", "VQF even/odd"))

    def half(tab, g, k):
        return "%.2f" % tab[g][k][0] if g in tab else "-"

    for g in group_order(full):
        n, h, v = full[g]
        cells = [g, "%d" % n, broad_eval.fmt3(h), broad_eval.fmt3(v),
                 "%s / %s" % (half(even, g, 1), half(odd, g, 1)),
                 "%s / %s" % (half(even, g, 2), half(odd, g, 2))]
        if markdown:
            out.write("| " + " | ".join(c.strip() if i > 1 else c for i, c in enumerate(cells))
                      + " |\n")
        else:
            out.write("%-18s %3s  %-21s  %-21s  %-15s  %-15s\n" % tuple(cells))
    out.flush()
    return full


def check(full):
    fails = []
    if "all" not in full or not full["all"][1][0] <= broad_eval.TARGET_MEAN_TOTAL_DEG:
        fails.append("mean total RMSE above %.1f deg" % broad_eval.TARGET_MEAN_TOTAL_DEG)
    for g in broad_eval.MAIN_GROUPS:
        if g not in full:
            fails.append("group %s: no trial" % g)
        elif not full[g][1][0] <= full[g][2][0]:
            fails.append("group %s: HIPS %.2f deg worse than VQF's %.2f deg"
                         % (g, full[g][1][0], full[g][2][0]))
    return fails


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("--hips", help="the hips executable (default: $HIPS_BIN)")
    ap.add_argument("--data", default=os.path.join(common.DEFAULT_SHARED, "data", "broad"))
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--hips-arg", action="append", default=[], metavar="ARG")
    ap.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args(argv)
    try:
        import vqf  # noqa: F401
    except ImportError:
        return common.skip("PyPI vqf is not installed for %s" % sys.executable, args.check)
    if not os.path.isdir(args.data):
        return common.skip("BROAD data folder %s is absent" % args.data, args.check)
    files = sorted(os.path.join(args.data, f) for f in os.listdir(args.data)
                   if f.endswith(".hdf5"))
    hips = common.find_hips(args.hips)
    if not files or not hips:
        return common.skip("no trial in %s or no hips executable" % args.data, args.check)
    table = broad_eval.load_groups(args.data)
    work = tempfile.mkdtemp(prefix="hips_vqf_groups_")
    rows = []
    try:
        with concurrent.futures.ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            futs = [(f, pool.submit(broad_eval.evaluate_trial, hips, args.hips_arg, f, work, 0,
                                    False)) for f in files]
            for path, fut in futs:
                r = fut.result()
                if r.get("score") is None:
                    sys.stderr.write("vqf_groups: %s: %s\n" % (r["trial"], r.get("error")))
                    return common.EXIT_FAIL
                rows.append({"trial": r["trial"], "hips": r["score"], "vqf": vqf_score(path)})
                print("  %-46s HIPS %5.2f  VQF %5.2f" % (r["trial"], r["score"]["total"],
                                                         rows[-1]["vqf"]["total"]))
                sys.stdout.flush()
    except common.InputError as exc:
        sys.stderr.write("vqf_groups: %s\n" % exc)
        return common.EXIT_INPUT
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print("\nBROAD, mean of per-trial RMSE (deg), %d trials; halves: even / odd trial numbers"
          % len(rows))
    full = print_tables(rows, table, args.markdown)
    if args.check:
        fails = check(full)
        for f in fails:
            print("CHECK FAILED: " + f)
        if fails:
            return common.EXIT_FAIL
        print("CHECK PASSED: total <= %.1f deg, undisturbed and disturbed no worse than VQF"
              % broad_eval.TARGET_MEAN_TOTAL_DEG)
    return common.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
