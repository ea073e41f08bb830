#!/usr/bin/python3
"""Robustness benchmark of the estimator (issue 12): randomized walkers and non-walking motion.

Draws (fixed seed) walkers across the human range and runs each through hips-sim and
`hips replay`, PDR only (no tags), K calibrated on the same walker's straight 30 m:

  walkers  speed 0.3-2.0 m/s, Weinberg K 0.35-0.55 (the simulator's --walker-k), heel strike
           gain 0-1.2 (0: a smooth shuffle), and the unit's mounting: a third as declared, a
           third turned round the belt by up to 40 deg, a third by any yaw and tilted up to 45 deg,
           none of it told to the estimator (hips-sim --mount-error).
           Walk: the office scenario (corridor, room visits, U-turns, turns on the spot);
           hips-sim --stand-upright: each walk sets off from a stand (mid-stance), so the true
           step count has no first "contact" after a centimetre of walking.
           Gait: hips-sim --gait-variety --gait-seed (the walker's seed), so each walker has its
           own gait shape (pelvis rotations and their phases, surge, a double-humped bounce,
           left/right asymmetry of step amplitude and time, 1.5-5 % step-time variability; the
           ranges: tools/sim/README.md, Gait variety), the same in all its walks;
           --no-gait-variety: the simulator's one default gait for everybody (the draw before
           the variety, the same figures as its simulator).
  chores   hips-sim work: 2 min of standing work (pivot, trunk twist, bend, crouch, sit/stand,
           weight shift, hose work), then 10 m, in the session's own gait (--gait-variety).
  walk-work  hips-sim walk-work --duration-scale 0.5: 1 min of the same chores, each begun
           0-1.5 s after the last step of a 3-12 m walk (as the step settles), walking on 0-2 s
           after it; walkers as above (K, heel strikes, mounting) at 0.5-1.5 m/s, in their own
           gait; --chores sessions unless --walk-work N (own random sequence: the other cases
           are the same).
  uturn    the 10 m walk test (hips-sim uturn: stand, 10 m, a U-turn, 10 m back, stand), 3
           trials (--uturn-trials) by each walker above with its mounting, heel strikes and K,
           its speed within +-5 % from trial to trial, its turn a pivot-like one of 2-4 steps or
           a walking arc (half the walkers each); K from `hips calibrate-step` on the walker's
           first trial (its path length), as a study would calibrate; each walker's trials in its
           own gait (the same --gait-seed).

Prints the median and the worst decile (the 90th percentile of the absolute value) of:
  steps %       (counted - true) / true on the walks
  PDR mean/max  mean and worst checkpoint error, % of the distance walked
  distance      (sum of the counted steps' lengths - path walked) / path walked, %: the
                along-track part
  PDR, lengths exact per bout   the same PDR figures with each walking bout's steps scaled to
                the distance really walked in it: the part of the error the steps' directions
                make (heading, mounting, turns); the difference from PDR is the lengths' part
  heading       worst error of the direction walked between checkpoints > 5 m apart, deg
  mounting      the walking direction from the body x axis that the replay reports as found from
                the gait, minus the true one (the horizontal direction of the sensor's x axis
                from the walker's, at the first truth row, standing), deg; walks where the gait
                gave no estimate are counted apart
  false/min     steps counted during the chores, per minute of chores
  false/min of work right after a walk   per walk-work session: the steps counted beyond the
                true ones of each walk and the chore after it (a held last step released in
                the chore is no false step; false_steps_after_walks), per minute of chores; and
                per chore kind, false steps / chores, with the walks' true steps not counted
                (each would hide a false one)
and, on the walk tests (median and worst decile of the absolute value, and the mean):
  steps %       (counted - true) / true per trial
  distance %    (sum of the step lengths - path) / path, K from the walker's first trial (the
                other trials)
  U-turn deg    the track's heading change between the legs (the direction of its displacement
                over leg 1, start to turn, and over leg 2, from 1.5 s after the turn, or from
                when the track has placed the steps taken by then if later (a pivot's steps are
                held until the walk goes on), to 3 s after the stop) minus the true one
                (uturn.csv)

Not a test: it asserts nothing. Usage:
  tools/robustness/robustness.py --hips build/release/firmware/cli/hips \\
      --sim build/release/tools/sim/hips-sim [--walkers 160] [--chores 60] [--walk-work N]
      [--seed 12] [--jobs 1] [--no-gait-variety]
"""
import argparse
import bisect
import csv
import math
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor


def run(cmd):
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        raise RuntimeError("%s: exit %d: %s" % (" ".join(cmd), p.returncode, p.stderr.strip()))
    return p.stdout


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def track_rows(path):
    rows = []
    for r in read_csv(path):
        rows.append((int(r["t_us"]), float(r["x"]), float(r["y"]), int(r["steps"]), r["event"]))
    return rows


def position_at(rows, t_us):
    last = rows[0]
    for r in rows:
        if r[0] > t_us:
            break
        last = r
    return last


def draw_walker(rnd, i, kind, seed, speeds):
    """Walker i: a third worn as declared, a third turned up to 40 deg round the belt, a third
    turned any way and tilted up to 45 deg; speed within `speeds`, K, heel strikes."""
    worn = i % 3
    yaw = rnd.uniform(-40.0, 40.0) if worn == 1 else rnd.uniform(-180.0, 180.0) if worn else 0.0
    tilt = rnd.uniform(0.0, 45.0) if worn == 2 else 0.0
    az = rnd.uniform(0.0, 2.0 * math.pi)
    return {
        "kind": kind, "seed": seed, "speed": rnd.uniform(*speeds),
        "k": rnd.uniform(0.35, 0.55), "heel": rnd.uniform(0.0, 1.2),
        "mount": (tilt * math.cos(az), tilt * math.sin(az), yaw),
    }


def draw_cases(seed, n_walk, n_chore, gait_variety=True):
    """The walkers and chore sessions; with gait_variety each has its own gait (its gait_seed),
    drawn by the simulator: the random sequence here is the same either way."""
    rnd = random.Random(seed)
    cases = []
    for i in range(n_walk):
        cases.append(draw_walker(rnd, i, "walk", 1000 + i, (0.3, 2.0)))
    for i in range(n_chore):
        cases.append({"kind": "chores", "seed": 5000 + i, "speed": rnd.uniform(0.5, 1.5),
                      "mount": (0.0, 0.0, rnd.uniform(-180.0, 180.0) if i % 2 else 0.0)})
    if gait_variety:
        for c in cases:
            c["gait_seed"] = c["seed"]  # a walker's uturn trials (dict(w, seed=...)) keep it
    return cases


def draw_walk_work(seed, n):
    """The walk-work sessions (chores right after walks): walkers as the main draw's (K, heel
    strikes, mounting), at 0.5-1.5 m/s; their own random sequence, so the other cases stay."""
    rnd = random.Random(seed * 7919 + 5)
    cases = []
    for i in range(n):
        cases.append(draw_walker(rnd, i, "walk-work", 7000 + i, (0.5, 1.5)))
    return cases


def draw_uturn_trials(seed, walkers, n_trials):
    """Per walker of the main draw: its trials (sim seed, speed within +-5 %) and turn style."""
    rnd = random.Random(seed * 7919 + 3)
    out = []
    for i, w in enumerate(walkers):
        style = "pivot" if rnd.random() < 0.5 else "arc"
        trials = []
        for j in range(n_trials):
            t = dict(w, seed=20000 + 10 * i + j, speed=min(2.0, w["speed"] * rnd.uniform(0.95, 1.05)))
            trials.append(t)
        out.append({"kind": "uturn", "seed": w["seed"], "walker": w, "turn": style, "trials": trials})
    return out


def sim_args(c):
    a = ["--seed", str(c["seed"]), "--speed", "%.3f" % c["speed"],
         "--mount-error", "%.2f,%.2f,%.2f" % c["mount"], "--stand-upright"]
    if "k" in c:
        a += ["--walker-k", "%.4f" % c["k"], "--heel-strike", "%.3f" % c["heel"]]
    if "gait_seed" in c:
        a += ["--gait-variety", "--gait-seed", str(c["gait_seed"])]
    return a


def heading_error(rows, cps):
    worst = 0.0
    prev = None
    for cp in cps:
        if prev is not None:
            tx, ty = cp[1] - prev[1], cp[2] - prev[2]
            if math.hypot(tx, ty) > 5.0:
                a, b = position_at(rows, prev[0]), position_at(rows, cp[0])
                ex, ey = b[1] - a[1], b[2] - a[2]
                d = math.degrees(math.atan2(ex * ty - ey * tx, ex * tx + ey * ty))
                worst = max(worst, abs(d))
        prev = cp
    return worst


def true_mount_deg(truth_row):
    """Walking direction from the sensor x axis's horizontal direction (deg, CCW), standing."""
    w, x, y, z = (float(truth_row[k]) for k in ("qw", "qx", "qy", "qz"))
    x_heading = math.degrees(math.atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z)))
    return wrap_deg(float(truth_row["heading_deg"]) - x_heading)


def wrap_deg(a):
    return (a + 180.0) % 360.0 - 180.0


def found_mount_deg(summary):
    """The mounting the replay's summary reports as estimated from the gait, or None."""
    m = re.search(r"walking direction (-?[0-9.]+) deg from the body x axis", summary)
    return float(m.group(1)) if m else None


def walking_bouts(truth):
    """(t0, t1, metres) of each stretch the walker moves between stops (truth rows, 10 Hz)."""
    bouts, start, dist = [], None, 0.0
    for a, b in zip(truth, truth[1:]):
        d = math.hypot(float(b["x"]) - float(a["x"]), float(b["y"]) - float(a["y"]))
        if d > 1e-4:
            if start is None:
                start, dist = int(a["t_us"]), 0.0
            dist += d
        elif start is not None:
            bouts.append((start, int(b["t_us"]), dist))
            start = None
    if start is not None:
        bouts.append((start, int(truth[-1]["t_us"]), dist))
    return bouts


def errors_at(rows, cps, path):
    errs = [math.hypot(position_at(rows, t)[1] - x, position_at(rows, t)[2] - y) for t, x, y in cps]
    return 100.0 * sum(errs) / len(errs) / path, 100.0 * max(errs) / path


def lengths_exact_per_bout(rows, truth):
    """The track with each bout's steps scaled to the distance the walker really covered in it:
    what is left of the error is the steps' directions' (heading, mounting, turns)."""
    bouts = walking_bouts(truth)
    steps = [(r[0], r[1], r[2]) for r in rows if r[4] == "step"]
    # The bout of each step: the last to start before it is counted (steps are counted late).
    starts = [b[0] for b in bouts]
    owner = [bisect.bisect_right(starts, t) - 1 for t, _, _ in steps]
    owner = [i if i >= 0 else None for i in owner]
    counted = {}
    last = (rows[0][1], rows[0][2])
    vecs = []
    for (t, x, y), i in zip(steps, owner):
        v = (x - last[0], y - last[1])
        last = (x, y)
        vecs.append(v)
        if i is not None:
            counted[i] = counted.get(i, 0.0) + math.hypot(*v)
    x, y = rows[0][1], rows[0][2]
    out = [(rows[0][0], x, y, 0, "start")]
    for (t, _, _), v, i in zip(steps, vecs, owner):
        f = bouts[i][2] / counted[i] if i is not None and counted.get(i, 0.0) > 0.0 else 1.0
        x, y = x + f * v[0], y + f * v[1]
        out.append((t, x, y, 0, "step"))
    return out


def replay(args, d, k):
    meta = {l[2:].split(":")[0]: l.split(":", 1)[1].strip()
            for l in open(d + "/recording.csv") if l.startswith("# ") and ":" in l}
    return run([args.hips, "replay", d + "/recording.csv", "-o", d + "/track.csv",
                "--start=" + meta["start"], "--step-k", "%.5f" % k] + args.hips_arg)


def leg_direction(rows, t0, t1):
    a, b = position_at(rows, t0), position_at(rows, t1)
    return math.degrees(math.atan2(b[2] - a[2], b[1] - a[1]))


def leg2_start_us(rows, d, t_us):
    """When the track has placed the steps truly taken before t_us (their count), or t_us: a
    pivot's steps held until the walk goes on are placed late, and are no part of leg 2."""
    taken = sum(1 for r in read_csv(d + "/steps.csv") if int(r["t_us"]) < t_us)
    placed = [r[0] for r in rows if r[4] == "step" and r[3] >= taken]
    return max(t_us, placed[0]) if placed and taken > 0 else t_us


def uturn_trial(t, style, args, d, k):
    """One walk test: steps %, distance % (with K) and the U-turn angle error (deg)."""
    run([args.sim, "uturn", "--turn", style] + sim_args(t) + ["--out", d])
    truth = read_csv(d + "/uturn.csv")[0]
    replay(args, d, k)
    rows = track_rows(d + "/track.csv")
    true_steps = int(truth["steps"])
    path = float(truth["path_m"])
    walked = sum(float(r["step_len_m"]) for r in read_csv(d + "/track.csv") if r["event"] == "step")
    w0, w1 = int(truth["walk0_us"]), int(truth["walk1_us"])
    h1 = leg_direction(rows, w0, int(truth["turn0_us"]))
    h2 = leg_direction(rows, leg2_start_us(rows, d, int(truth["turn1_us"]) + 1500000), w1 + 3000000)
    return {"steps_pct": 100.0 * (rows[-1][3] - true_steps) / true_steps,
            "dist_pct": 100.0 * (walked - path) / path, "path": path,
            "uturn_err": wrap_deg(wrap_deg(h2 - h1) - float(truth["turn_deg"]))}


def run_uturn(c, args, work):
    """A walker's walk tests: K from the first (calibrate-step on its path length)."""
    res = {"case": c, "trials": []}
    k = 0.45
    for j, t in enumerate(c["trials"]):
        d = os.path.join(work, "uturn_%d_%d" % (c["seed"], j))
        if j == 0:
            run([args.sim, "uturn", "--turn", c["turn"]] + sim_args(t) + ["--out", d])
            path = float(read_csv(d + "/uturn.csv")[0]["path_m"])
            try:
                out = run([args.hips, "calibrate-step", d + "/recording.csv", "--distance", "%.4f" % path])
                k = [float(l.split("=")[1]) for l in out.splitlines() if l.startswith("k=")][0]
            except (RuntimeError, IndexError):  # too few steps: the default K
                res["cal_failed"] = 1
        r = uturn_trial(t, c["turn"], args, d, k)
        if j == 0:
            del r["dist_pct"]  # the calibration trial's distance is exact by construction
        res["trials"].append(r)
        if not args.keep:
            shutil.rmtree(d, ignore_errors=True)
    return res


def run_case(c, args, work):
    if c["kind"] == "uturn":
        return run_uturn(c, args, work)
    d = os.path.join(work, "%s_%d" % (c["kind"], c["seed"]))
    res = {"case": c}
    if c["kind"] == "walk":
        run([args.sim, "straight"] + sim_args(c) + ["--out", d + "/cal"])
        try:
            out = run([args.hips, "calibrate-step", d + "/cal/recording.csv", "--distance", "30"])
            k = [float(l.split("=")[1]) for l in out.splitlines() if l.startswith("k=")]
            k = min(max(k[0], 0.05), 2.0) if k else 0.45
        except RuntimeError:  # too few steps on the calibration walk: the default K
            res["cal_failed"] = 1
            k = 0.45
        run([args.sim, "office", "--duration-scale", "0.3"] + sim_args(c) + ["--out", d])
    else:
        scenario = ["walk-work", "--duration-scale", "0.5"] if c["kind"] == "walk-work" else ["work"]
        run([args.sim] + scenario + sim_args(c) + ["--out", d])
        k = 0.45
    summary = replay(args, d, k)
    rows = track_rows(d + "/track.csv")
    steps = [int(r["t_us"]) for r in read_csv(d + "/steps.csv")]
    cps = [(int(r["t_us"]), float(r["x"]), float(r["y"])) for r in read_csv(d + "/checkpoints.csv")]
    if c["kind"] == "walk":
        path = 0.0
        truth = read_csv(d + "/truth.csv")
        for a, b in zip(truth, truth[1:]):
            path += math.hypot(float(b["x"]) - float(a["x"]), float(b["y"]) - float(a["y"]))
        res["steps_pct"] = 100.0 * (rows[-1][3] - len(steps)) / len(steps)
        res["pdr_mean"], res["pdr_max"] = errors_at(rows, cps, path)
        walked = sum(float(r["step_len_m"]) for r in read_csv(d + "/track.csv") if r["event"] == "step")
        res["dist_pct"] = 100.0 * (walked - path) / path
        res["pdr_dir_mean"], res["pdr_dir_max"] = errors_at(lengths_exact_per_bout(rows, truth), cps, path)
        res["heading"] = heading_error(rows, cps)
        found = found_mount_deg(summary)
        if found is None:
            res["mount_unknown"] = 1
        else:
            res["mount_err"] = wrap_deg(found - true_mount_deg(truth[0]))
    elif c["kind"] == "walk-work":
        chores = [(r["chore"], int(r["t0_us"]), int(r["t1_us"])) for r in read_csv(d + "/chores.csv")]
        units = false_steps_after_walks([r[0] for r in rows if r[4] == "step"], steps, chores)
        res["after_walk_per_min"] = sum(u[2] for u in units) / sum(u[1] for u in units)
        res["units"] = units
    else:
        t_end = steps[0] - 500000  # the chores end before the first true step
        t0 = rows[0][0]
        counted = [r for r in rows if r[4] == "step" and r[0] < t_end]
        res["false_per_min"] = len(counted) / ((t_end - t0) * 1e-6 / 60.0)
    if not args.keep:
        shutil.rmtree(d, ignore_errors=True)
    return res


def false_steps_after_walks(counted, steps, chores, latency_us=1000000):
    """Per chore: (kind, minutes, false steps, true steps lost, true steps, false steps at the
    next walk's start). Each chore with the walk before it is one unit, from the end of the last
    unit to the chore's end + latency_us (a step is reported up to a step period late, a held
    one later), but before the next walk's first true contact. Its false steps are the counted
    steps beyond its true ones (a held last step of the walk released in the chore is no false
    step), its lost ones those short of them (a walk that lost a step hides a false one: reported
    apart). Those already beyond the truth when the chore begins came before it, with the walk
    setting off from the chore before (held, released with its bout): that chore's, as are those
    of the last walk, after the last chore."""
    def excess(a, b):
        return (sum(1 for t in counted if a < t <= b) - sum(1 for s in steps if a < s <= b))
    units, start = [], -1
    for kind, t0, t1 in chores:
        nxt = [s for s in steps if s > t1]
        end = min(t1 + latency_us, nxt[0]) if nxt else t1 + latency_us
        e = excess(start, end)
        before = min(max(0, excess(start, t0)), max(0, e))
        if units:
            units[-1][2] += before
            units[-1][5] = before
        units.append([kind, (t1 - t0) * 1e-6 / 60.0, max(0, e) - before, max(0, -e),
                      sum(1 for s in steps if start < s <= end), 0])
        start = end
    last = max(0, excess(start, float("inf")))
    units[-1][2] += last
    units[-1][5] = last
    return units


def pct(vals, q):
    v = sorted(vals)
    if not v:
        return float("nan")
    i = q * (len(v) - 1)
    lo = int(math.floor(i))
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (i - lo)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hips", default=os.environ.get("HIPS_BIN", "build/release/firmware/cli/hips"))
    ap.add_argument("--sim", default="build/release/tools/sim/hips-sim")
    ap.add_argument("--walkers", type=int, default=180)
    ap.add_argument("--chores", type=int, default=60)
    ap.add_argument("--seed", type=int, default=12)
    ap.add_argument("--uturn-trials", type=int, default=3,
                    help="walk tests (10 m, U-turn, 10 m) per walker; 0: none")
    ap.add_argument("--walk-work", type=int, default=None,
                    help="sessions of chores right after walks (hips-sim walk-work); default --chores")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--work", default=None, help="keep the walks in this folder")
    ap.add_argument("--keep", action="store_true", help="keep every walk's files (with --work)")
    ap.add_argument("--hips-arg", action="append", default=[], help="passed to hips replay")
    ap.add_argument("--details", action="store_true", help="one line per case")
    ap.add_argument("--no-gait-variety", action="store_true",
                    help="every walker with the simulator's default gait (the draw before the variety)")
    args = ap.parse_args()
    for b in (args.hips, args.sim):
        if not os.access(b, os.X_OK):
            print("robustness: %s: not an executable" % b, file=sys.stderr)
            return 2
    work = args.work or tempfile.mkdtemp(prefix="hips_robust_")
    os.makedirs(work, exist_ok=True)
    cases = draw_cases(args.seed, args.walkers, args.chores, not args.no_gait_variety)
    walk_work = draw_walk_work(args.seed, args.chores if args.walk_work is None else args.walk_work)
    if not args.no_gait_variety:
        for c in walk_work:
            c["gait_seed"] = c["seed"]
    cases += walk_work
    if args.uturn_trials > 0:
        cases += draw_uturn_trials(args.seed, [c for c in cases if c["kind"] == "walk"],
                                   args.uturn_trials)
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as ex:
        results = list(ex.map(lambda c: run_case(c, args, work), cases))
    if not args.work:
        shutil.rmtree(work, ignore_errors=True)
    if args.details:
        for r in results:
            c = r["case"]
            if c["kind"] == "uturn":
                for j, t in enumerate(r["trials"]):
                    print("uturn walker %d trial %d speed %.2f k %.3f heel %.2f mount %s %s: %s" % (
                        c["seed"], j, c["trials"][j]["speed"], c["walker"]["k"], c["walker"]["heel"],
                        ",".join("%.0f" % m for m in c["walker"]["mount"]), c["turn"],
                        " ".join("%s=%.2f" % kv for kv in t.items())))
                continue
            figs = " ".join("%s=%.2f" % (k, v) for k, v in r.items() if k not in ("case", "units"))
            figs += "".join(" %s:%d" % (u[0], u[2]) for u in r.get("units", []) if u[2])
            print("%s seed %d speed %.2f k %s heel %s mount %s: %s" % (
                c["kind"], c["seed"], c["speed"], "%.3f" % c["k"] if "k" in c else "-",
                "%.2f" % c["heel"] if "heel" in c else "-",
                ",".join("%.0f" % m for m in c["mount"]), figs))
    walks = [r for r in results if "steps_pct" in r]
    chores = [r for r in results if "false_per_min" in r]
    groups = [("all walkers", walks),
              ("  mount as declared", [r for r in walks if r["case"]["mount"] == (0.0, 0.0, 0.0)]),
              ("  mount not as declared", [r for r in walks if r["case"]["mount"] != (0.0, 0.0, 0.0)]),
              ("  slow (< 0.6 m/s)", [r for r in walks if r["case"]["speed"] < 0.6]),
              ("  brisk (>= 1.6 m/s)", [r for r in walks if r["case"]["speed"] >= 1.6])]
    print("%d walkers, %d chore sessions (seed %d, %s); calibration walk refused (too few steps, "
          "default K used) for %d walkers" % (
              len(walks), len(chores), args.seed,
              "one default gait" if args.no_gait_variety else "each walker's own gait",
              sum(1 for r in walks if "cal_failed" in r)))
    print("| figure | group | median | worst decile |")
    print("|---|---|---|---|")
    for name, g in groups:
        for key, label, absval in (("steps_pct", "steps error %", True), ("pdr_mean", "PDR mean % of distance", False),
                                   ("pdr_max", "PDR worst % of distance", False),
                                   ("dist_pct", "distance walked error %", True),
                                   ("pdr_dir_mean", "PDR mean %, lengths exact per bout", False),
                                   ("pdr_dir_max", "PDR worst %, lengths exact per bout", False),
                                   ("heading", "heading error deg", False)):
            vals = [abs(r[key]) if absval else r[key] for r in g]
            med = pct([r[key] for r in g], 0.5)
            print("| %s | %s (%d) | %.2f | %.2f |" % (label, name.strip(), len(g), med, pct(vals, 0.9)))
        found = [r for r in g if "mount_err" in r]
        print("| mounting error deg (%d without an estimate) | %s (%d) | %.2f | %.2f |" % (
            len(g) - len(found), name.strip(), len(found), pct([r["mount_err"] for r in found], 0.5),
            pct([abs(r["mount_err"]) for r in found], 0.9)))
    fp = [r["false_per_min"] for r in chores]
    print("| false steps per minute | chores (%d) | %.2f | %.2f |" % (len(chores), pct(fp, 0.5), pct(fp, 0.9)))
    after = [r for r in results if "after_walk_per_min" in r]
    if after:
        fa = [r["after_walk_per_min"] for r in after]
        print("| false steps per minute of work right after a walk | walk-work (%d) | %.2f | %.2f |" % (
            len(after), pct(fa, 0.5), pct(fa, 0.9)))
    print_after_walk_kinds(after)
    print_uturn_table([r for r in results if r["case"]["kind"] == "uturn"])
    return 0


def print_after_walk_kinds(sessions):
    """Work right after a walk per chore kind: false steps / chores, per minute of that kind, and
    how many of them were already there when the next walk had set off."""
    if not sessions:
        return
    units = [u for r in sessions for u in r["units"]]
    parts = []
    for kind in sorted({u[0] for u in units}):
        g = [u for u in units if u[0] == kind]
        parts.append("%s %d/%d (%.2f/min, %d as the next walk set off)" % (
            kind, sum(u[2] for u in g), len(g), sum(u[2] for u in g) / sum(u[1] for u in g),
            sum(u[5] for u in g)))
    print("work right after a walk, false steps / chores per kind: %s; total %d in %d chores (%d "
          "as the next walk set off); true steps of the walks before them not counted: %d of %d" % (
              ", ".join(parts), sum(u[2] for u in units), len(units), sum(u[5] for u in units),
              sum(u[3] for u in units), sum(u[4] for u in units)))


def print_uturn_table(walkers):
    """The walk tests' figures: median and worst decile of |.|, and the mean (the bias)."""
    if not walkers:
        return
    declared = (0.0, 0.0, 0.0)
    groups = [("all walk tests", walkers),
              ("pivot-like turn", [w for w in walkers if w["case"]["turn"] == "pivot"]),
              ("walking arc", [w for w in walkers if w["case"]["turn"] == "arc"]),
              ("mount as declared", [w for w in walkers if w["case"]["walker"]["mount"] == declared]),
              ("mount not as declared", [w for w in walkers if w["case"]["walker"]["mount"] != declared]),
              ("slow (< 0.6 m/s)", [w for w in walkers if w["case"]["walker"]["speed"] < 0.6]),
              ("brisk (>= 1.6 m/s)", [w for w in walkers if w["case"]["walker"]["speed"] >= 1.6])]
    print()
    print("%d walkers x %d walk tests (10 m, U-turn, 10 m); K from each walker's first test "
          "(default K for %d)" % (len(walkers), len(walkers[0]["trials"]),
                                   sum(1 for w in walkers if "cal_failed" in w)))
    print("| figure | group (trials) | median abs | worst decile abs | mean |")
    print("|---|---|---|---|---|")
    for name, g in groups:
        trials = [t for w in g for t in w["trials"]]
        for key, label in (("steps_pct", "steps error %"),
                           ("dist_pct", "distance error %, K from the first test"),
                           ("uturn_err", "U-turn angle error deg")):
            vals = [t[key] for t in trials if key in t]
            if not vals:
                continue
            print("| %s | %s (%d) | %.2f | %.2f | %+.2f |" % (
                label, name, len(vals), pct([abs(v) for v in vals], 0.5),
                pct([abs(v) for v in vals], 0.9), sum(vals) / len(vals)))


if __name__ == "__main__":
    sys.exit(main())
