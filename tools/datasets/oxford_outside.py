#!/usr/bin/python3
"""Steps `hips replay` counts outside the walking on the Oxford step-counter walks.

usage: oxford_outside.py --hips HIPS [--data DIR] [--jobs 2] [--half all|even|odd]
                         [--walks SUBSTR]

Each walk's ground truth (truth_steps.csv) gives its first and last true step. A step of the
track more than 1 s before the first or after the last was counted while the walker stood or
handled the phone: starting, or more often fidgeting after the stop (a step detector whose bout
outlives the walk). Prints the walks with any and the totals (steps before / after, walks with
any), the figure a change to the step detector or gait gate must not raise. Same import and
replay as oxford_eval.py (its evaluate_walk), nothing kept.
"""

import argparse
import concurrent.futures
import os
import shutil
import sys
import tempfile

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import dataset_common as common  # noqa: E402
import oxford_eval  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("--hips", help="the hips executable (default: $HIPS_BIN)")
    ap.add_argument("--data", default=os.path.join(common.DEFAULT_SHARED, "data",
                                                   "oxford-step-counter"),
                    help="the data set's folder, holding optimisation/ (default: %(default)s)")
    ap.add_argument("--jobs", type=int, default=2, help="parallel walks (default 2)")
    ap.add_argument("--walks", help="only walks whose name contains this text")
    common.add_half_argument(ap, "walks")
    args = ap.parse_args(argv)

    walks_dir = os.path.join(args.data, "optimisation", "data")
    if not os.path.isdir(walks_dir):
        return common.skip("Oxford step-counter data %s is absent" % walks_dir, False)
    walks = sorted(os.path.join(walks_dir, d) for d in os.listdir(walks_dir)
                   if os.path.isdir(os.path.join(walks_dir, d)))
    walks = [w for w in walks if common.in_half(oxford_eval.walk_number(w), args.half)
             and (not args.walks or args.walks in os.path.basename(w))]
    hips = common.find_hips(args.hips)
    if not hips:
        return common.skip("hips executable not found (--hips %s)" % args.hips, False)
    work = tempfile.mkdtemp(prefix="hips_oxford_outside_")
    try:
        with concurrent.futures.ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            results = list(pool.map(oxford_eval.evaluate_walk, [hips] * len(walks),
                                    [[]] * len(walks), walks, [work] * len(walks)))
    finally:
        shutil.rmtree(work, ignore_errors=True)

    before = after = with_before = with_after = 0
    failed = []
    for r in results:
        if not r.get("outside"):
            failed.append(r["walk"])
            continue
        b, a = r["outside"]
        if b or a:
            print("%-40s before %3d  after %3d" % (r["walk"], b, a))
        before += b
        after += a
        with_before += b > 0
        with_after += a > 0
    print("Oxford (%s, %d walks, hips %s): steps > 1 s before the first true step %d (%d walks), "
          "> 1 s after the last %d (%d walks)"
          % (common.half_label(args.half), len(results), hips, before, with_before, after,
             with_after))
    if failed:
        print("walks without a result: " + ", ".join(failed))
        return common.EXIT_FAIL
    return common.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
