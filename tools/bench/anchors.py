#!/usr/bin/env python3
"""HIPS beside the orientation filters people would pick instead, on the same samples.

VQF and BasicVQF (PyPI `vqf`) and Fusion (PyPI `imufusion`) run their compiled code on the
recording's IMU samples (the magnetometer held at its last value, as a fixed-rate filter needs
it); HIPS's figures come from `hips-bench` over the same recording. Nothing of theirs is in
this repository: install them with `pip install vqf imufusion numpy`.

CPU time per IMU sample (time.process_time, min and median of --runs):
- VQF, BasicVQF: one updateBatch call over all samples (the loop is compiled code).
- Fusion has no batch call: the Python loop around FusionAhrsUpdate is timed with the filter
  call and with a no-op of the same arguments; the difference is what the filter costs (it
  still includes the argument conversion, so it is an upper bound).

--callgrind counts instructions with valgrind, inside the filters only: callgrind's
--toggle-collect on VQF::updateBatch, BasicVQF::updateBatch, FusionAhrsUpdate (the
interpreter around them is not counted), and on hips::app::Navigator::on_event (the
estimator) and hips::cli::run_replay (all of `hips replay`, parsing included) for HIPS.

Usage: tools/bench/anchors.py [--build build/release] [--recording R] [--runs 7] [--callgrind]
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def load_walk(path):
    """(gyr rad/s, acc m/s^2, mag uT held, sample period s) as N x 3 float64 arrays."""
    import numpy as np
    samples = {}
    order = []
    mags = []
    with open(path) as f:
        for line in f:
            if not line[:1].isdigit():
                continue
            p = line.rstrip("\n").split(",")
            if p[1] not in ("acc", "gyr", "mag"):
                continue
            t, v = int(p[0]), [float(x) for x in p[2:5]]
            if p[1] == "mag":
                mags.append((t, v))
                continue
            if t not in samples:
                samples[t] = {}
                order.append(t)
            samples[t][p[1]] = v
    order = [t for t in order if len(samples[t]) == 2]
    gyr = np.array([samples[t]["gyr"] for t in order], dtype=np.float64)
    acc = np.array([samples[t]["acc"] for t in order], dtype=np.float64)
    mag = np.zeros_like(acc)
    j, last = 0, mags[0][1] if mags else [0.0, 0.0, 0.0]
    for i, t in enumerate(order):
        while j < len(mags) and mags[j][0] <= t:
            last = mags[j][1]
            j += 1
        mag[i] = last
    ts = (order[-1] - order[0]) * 1e-6 / (len(order) - 1)
    return np.ascontiguousarray(gyr), np.ascontiguousarray(acc), np.ascontiguousarray(mag), ts


def run_vqf(kind, gyr, acc, mag, ts):
    import vqf
    f = (vqf.VQF if kind == "vqf" else vqf.BasicVQF)(ts)
    f.updateBatch(gyr, acc, mag)


def fusion_loop(gyr, acc, mag, ts, call_filter):
    import imufusion
    import numpy as np
    ahrs = imufusion.Ahrs()
    ahrs.set_sample_period(ts)
    g = np.degrees(gyr)
    a = acc / 9.80665

    def noop(_g, _a, _m):
        return None

    update = ahrs.update if call_filter else noop
    for i in range(len(g)):
        update(g[i], a[i], mag[i])


def timed(runs, fn):
    t = []
    for _ in range(runs):
        t0 = time.process_time()
        fn()
        t.append(time.process_time() - t0)
    t.sort()
    return t[0], t[len(t) // 2]


def anchor_times(args, walk):
    gyr, acc, mag, ts = walk
    n = len(gyr)
    rows = []
    for kind, name in (("vqf", "VQF (PyPI vqf)"), ("basic", "BasicVQF (PyPI vqf)")):
        lo, med = timed(args.runs, lambda k=kind: run_vqf(k, gyr, acc, mag, ts))
        rows.append((name, lo / n, med / n))
    with_f = timed(args.runs, lambda: fusion_loop(gyr, acc, mag, ts, True))
    without = timed(args.runs, lambda: fusion_loop(gyr, acc, mag, ts, False))
    rows.append(("Fusion (PyPI imufusion), loop minus no-op",
                 (with_f[0] - without[0]) / n, (with_f[1] - without[1]) / n))
    return rows


def hips_times(args):
    out = subprocess.run([os.path.join(args.build, "tools/bench/hips-bench"), args.recording,
                          "--runs", str(args.runs)], check=True, capture_output=True,
                         text=True).stdout
    rows = {}
    for line in out.splitlines():
        m = re.match(r"\|\s*([^|]+?)\s*\|\s*(-?\d+)\s*\|\s*(-?\d+)\s*\|", line)
        if m:
            rows[m.group(1)] = (float(m.group(2)) * 1e-9, float(m.group(3)) * 1e-9)
    return rows, out


def callgrind(cmd, toggle):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "cg.out")
        subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=" + out,
                        "--toggle-collect=" + toggle] + cmd, check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(out) as f:
            for line in f:
                if line.startswith("totals:") or line.startswith("summary:"):
                    return int(line.split()[1])
    return 0


def callgrind_counts(args, n):
    me = [sys.executable, os.path.abspath(__file__), "--recording", args.recording, "--child"]
    hips = [os.path.join(args.build, "firmware/cli/hips"), "replay", args.recording,
            "--config", os.path.join(ROOT, "data/demo-unit.toml"), "--start=0,0,0",
            "-o", os.devnull]
    tags = os.path.join(os.path.dirname(args.recording), "tags.csv")
    if os.path.exists(tags):
        hips[3:3] = ["--tags", tags]
    return [
        ("VQF (PyPI vqf)", callgrind(me + ["vqf"], "VQF::updateBatch*") / n),
        ("BasicVQF (PyPI vqf)", callgrind(me + ["basic"], "BasicVQF::updateBatch*") / n),
        ("Fusion (PyPI imufusion)", callgrind(me + ["fusion"], "FusionAhrsUpdate") / n),
        ("HIPS estimator (Navigator::on_event)",
         callgrind(hips, "hips::app::Navigator::on_event*") / n),
        ("HIPS attitude filter (on_imu + on_mag)",
         (callgrind(hips, "hips::estimation::AttitudeFilter::on_imu*") +
          callgrind(hips, "hips::estimation::AttitudeFilter::on_mag*")) / n),
        ("hips replay (run_replay, parsing included)", callgrind(hips, "hips::cli::run_replay*") / n),
    ]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build/release"))
    ap.add_argument("--recording", default=os.path.join(ROOT, "data/bundled/recording.csv"))
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--callgrind", action="store_true", help="instruction counts (slow: minutes)")
    ap.add_argument("--child", choices=("vqf", "basic", "fusion"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    walk = load_walk(args.recording)
    if args.child:
        if args.child == "fusion":
            fusion_loop(*walk, True)
        else:
            run_vqf(args.child, *walk)
        return 0
    try:
        import imufusion  # noqa: F401
        import vqf  # noqa: F401
    except ImportError as e:
        sys.exit("anchors.py: %s (pip install vqf imufusion numpy)" % e)
    n = len(walk[0])
    hips, _ = hips_times(args)
    print("%s: %d IMU samples at %.1f Hz; CPU time per IMU sample, min / median of %d runs\n"
          % (args.recording, n, 1.0 / walk[3], args.runs))
    print("| per IMU sample | CPU ns min | median |")
    print("|---|---|---|")
    for name, lo, med in anchor_times(args, walk):
        print("| %s | %.0f | %.0f |" % (name, lo * 1e9, med * 1e9))
    for key, name in (("attitude (EKF filter)", "HIPS attitude filter"),
                      ("estimator (navigator)", "HIPS estimator (attitude, gait, steps, position)"),
                      ("hips replay (all of it)", "hips replay (parse, estimate, RFID, track)")):
        if key in hips:
            print("| %s | %.0f | %.0f |" % (name, hips[key][0] * 1e9, hips[key][1] * 1e9))
    if args.callgrind:
        print("\n| per IMU sample (callgrind) | instructions |")
        print("|---|---|")
        for name, instr in callgrind_counts(args, n):
            print("| %s | %.0f |" % (name, instr))
    return 0


if __name__ == "__main__":
    sys.exit(main())
