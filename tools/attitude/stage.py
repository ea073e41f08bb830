#!/usr/bin/python3
"""Stages fast rotations followed by rests (issue 12) and scores `hips replay` on them.

usage: stage.py synth  OUT_DIR [--seed N] [--cycles 4] [--peak-dps 300,800] [--translate]
                       [--gyro-fs-dps 1000] [--scale-pct 0.5] [--bias-dps 0.5]
       stage.py splice OUT_DIR [--trial FILE.hdf5] [--breaks 3] [--break-s 10] [--translate]
       common options: [--hips HIPS] [--hips-arg ARG ...] [--vqf]

synth: a simulated IMU turned by hand: a rest, then cycles of fast rotation (peak rate drawn in
--peak-dps, all axes, 6-10 s) each followed by a rest of 6-12 s; --translate adds hand
translations (0.1-0.3 m at 1-2.5 Hz) during the rotations. The sensor model: per-axis gyro
scale-factor error (1-sigma --scale-pct) and axis misalignment, a constant bias, white noise,
saturation at the configured full scale (--gyro-fs-dps; the LSM6DSOX driver's default is
1000 dps), accelerometer noise and +-16 g saturation, magnetometer noise.

splice: a real BROAD trial (default 07, the fastest undisturbed one) with --breaks rests
inserted into its motion, each at a sample where the rotation rate is at a local low. A rest
is the trial's own initial rest (real gyro bias and noise, real accelerometer and magnetometer
noise) rotated from the rest's orientation into the orientation at the splice point:
acc = R_k^T R_0 acc_rest, mag = R_k^T R_0 mag_rest. The truth holds q_k over the rest, so the
ground truth stays time-consistent; rests are not scored (movement false), as in BROAD's trials
with breaks. --translate adds hand translations to the accelerometer (rotated by the truth).

Both write OUT_DIR/recording.csv and OUT_DIR/truth_quat.csv (the formats of broad_import.py),
replay them with hips and print BROAD's scores (total / heading / inclination RMSE over the
movement samples) and the heading error at the end of each rest and 5 s after it; --vqf also
runs VQF 9D (PyPI `vqf`) on the same samples.
"""

import argparse
import math
import os
import sys
from fractions import Fraction

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "datasets"))

import dataset_common as common  # noqa: E402

try:
    import numpy as np
except ImportError as exc:  # pragma: no cover
    sys.stderr.write("stage: needs python3-numpy (Debian): %s\n" % exc)
    sys.exit(common.EXIT_INPUT)

import broad_eval  # noqa: E402

RATE = Fraction(2000, 7)  # BROAD's sampling rate
G = 9.81


# ------------------------------------------------------------------------------- quaternions
def quat_exp(v):
    """Unit quaternions (w x y z) of rotation vectors v (N,3)."""
    v = np.atleast_2d(v)
    a = np.linalg.norm(v, axis=1)
    half = 0.5 * a
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(a > 1e-12, np.sin(half) / np.where(a > 1e-12, a, 1.0), 0.5)
    return np.column_stack([np.cos(half), v * s[:, None]])


def rot_matrices(q):
    """R (N,3,3) rotating sensor vectors into the world, of unit quaternions q (N,4)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def to_sensor(R, v_w):
    """R^T v_w per sample."""
    return np.einsum("nji,nj->ni", R, v_w)


# -------------------------------------------------------------------------------- synthesis
def smooth_envelope(t, t0, t1, ramp):
    """1 inside [t0+ramp, t1-ramp], raised-cosine ramps, 0 outside."""
    e = np.clip(np.minimum(t - t0, t1 - t) / ramp, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(math.pi * e)


def random_rotation_rate(t, rng, peak_rad_s):
    """Hand rotation about all axes: per axis a sum of three sines at 0.5-2.5 Hz, scaled so that
    the norm of the rate peaks at peak_rad_s."""
    w = np.zeros((t.size, 3))
    for axis in range(3):
        for _ in range(3):
            f = rng.uniform(0.5, 2.5)
            w[:, axis] += rng.uniform(0.3, 1.0) * np.sin(2 * math.pi * f * t + rng.uniform(0, 2 * math.pi))
    return w * (peak_rad_s / np.linalg.norm(w, axis=1).max())


def hand_translation(t, rng):
    """Linear acceleration (world, m/s^2) of a hand moving 0.1-0.3 m at 1-2.5 Hz per axis."""
    a = np.zeros((t.size, 3))
    for axis in range(3):
        amp, f = rng.uniform(0.1, 0.3), rng.uniform(1.0, 2.5)
        a[:, axis] = -amp * (2 * math.pi * f) ** 2 * np.sin(2 * math.pi * f * t + rng.uniform(0, 2 * math.pi))
    return a


def integrate(q0, w_s, dt, sub=1):
    """Truth quaternions from a body rate held over each sample period (sub-stepped)."""
    q = np.empty((w_s.shape[0], 4))
    cur = np.asarray(q0, float)
    for i in range(w_s.shape[0]):
        q[i] = cur
        step = quat_exp(w_s[i] * dt / sub)[0]
        for _ in range(sub):
            cur = broad_eval.quat_mul(cur, step)
        cur /= np.linalg.norm(cur)
    return q


def synth(args):
    """Samples and truth of the simulated hand-turned IMU (see the header)."""
    rng = np.random.default_rng(args.seed)
    dt = 1.0 / float(RATE)
    lo, hi = [float(x) for x in args.peak_dps.split(",")]
    plan = [("rest", 20.0)]
    for _ in range(args.cycles):
        plan += [("fast", rng.uniform(6.0, 10.0)), ("rest", rng.uniform(6.0, 12.0))]
    n = int(sum(d for _, d in plan) / dt)
    t = np.arange(n) * dt
    w = np.zeros((n, 3))
    a_lin = np.zeros((n, 3))
    moving = np.zeros(n, bool)
    t0 = 0.0
    for kind, dur in plan:
        sel = (t >= t0) & (t < t0 + dur)
        if kind == "fast":
            env = smooth_envelope(t[sel], t0, t0 + dur, 0.4)[:, None]
            w[sel] = env * random_rotation_rate(t[sel], rng, math.radians(rng.uniform(lo, hi)))
            if args.translate:
                a_lin[sel] = env * hand_translation(t[sel], rng)
            moving[sel] = True
        t0 += dur
    q = integrate(quat_exp(rng.normal(0, 0.5, 3))[0], w, dt)
    R = rot_matrices(q)
    # Sensor errors.
    scale = np.diag(1.0 + rng.normal(0, args.scale_pct / 100.0, 3))
    mis = rng.normal(0, 0.002, (3, 3))
    np.fill_diagonal(mis, 0.0)
    bias = rng.normal(0, math.radians(args.bias_dps), 3)
    fs = math.radians(args.gyro_fs_dps)
    gyr = w @ (scale + mis).T + bias + rng.normal(0, 6.6e-5 * math.sqrt(float(RATE) / 2), (n, 3))
    f_s = to_sensor(R, a_lin + np.array([0.0, 0.0, G]))
    # Linear-acceleration (g-) sensitivity: MEMS gyros read ~0.1 deg/s per g of specific force.
    gsens = rng.normal(0, math.radians(args.g_sens_dps_g) / 9.80665, (3, 3))
    gyr = np.clip(gyr + f_s @ gsens.T, -fs, fs)
    acc = f_s + rng.normal(0, 0.015, (n, 3))
    acc = np.clip(acc, -16 * 9.80665, 16 * 9.80665)
    dip = math.radians(rng.uniform(55.0, 70.0))
    m_w = 49.0 * np.array([0.0, math.cos(dip), -math.sin(dip)])
    mag = to_sensor(R, np.tile(m_w, (n, 1))) + rng.normal(0, 0.3, (n, 3))
    sat = np.mean(np.any(np.abs(gyr) >= fs, axis=1)[moving]) * 100
    desc = ("synthetic seed %d: %d cycles fast rotation %s dps%s, gyro scale %s %%, bias %s dps, "
            "g-sensitivity %g dps/g, full scale %g dps (%.2f %% of motion samples saturated)"
            % (args.seed, args.cycles, args.peak_dps, " + translation" if args.translate else "",
               np.round((np.diag(scale) - 1) * 100, 2).tolist(),
               np.round(np.degrees(bias), 2).tolist(), args.g_sens_dps_g, args.gyro_fs_dps, sat))
    return {"imu_acc": acc, "imu_gyr": gyr, "imu_mag": mag, "opt_quat": q, "movement": moving,
            "rest_ends": rest_ends(moving), "description": desc}


def rest_ends(moving):
    """Indices of the last sample of each rest that a motion follows (after the first motion)."""
    first = int(np.argmax(moving))
    ends = np.flatnonzero(~moving[:-1] & moving[1:])
    return [int(e) for e in ends if e > first]


# ----------------------------------------------------------------------------------- splicing
def splice(args):
    """The trial with rests inserted (see the header)."""
    import broad_import
    d = broad_import.load_trial(args.trial)
    gyr, acc, mag, q, mv = d["imu_gyr"], d["imu_acc"], d["imu_mag"], d["opt_quat"], d["movement"]
    fs = float(d["rate"])
    first = int(np.argmax(mv))
    rest = slice(int(2 * fs), first - int(2 * fs))  # the initial rest, clear of its edges
    q_rest = q[rest][np.all(np.isfinite(q[rest]), axis=1)]
    if q_rest.shape[0] < fs:
        raise common.InputError("%s: initial rest too short or without truth" % args.trial)
    q0 = broad_eval.normalise(q_rest.mean(axis=0))
    R0 = rot_matrices(q0[None, :])[0]
    n_rest = int(args.break_s * fs)
    idx = np.arange(n_rest) % (rest.stop - rest.start) + rest.start
    acc_r_w, mag_r_w = acc[idx] @ R0.T, mag[idx] @ R0.T  # rest readings in the world frame
    # Splice points: evenly spread over the motion, each moved to the lowest rotation rate
    # (2 s around it) with finite truth.
    last = len(mv) - 1 - int(np.argmax(mv[::-1]))
    rate = np.linalg.norm(gyr, axis=1)
    points = []
    for k in range(1, args.breaks + 1):
        c = first + (last - first) * k // (args.breaks + 1)
        win = np.arange(c - int(fs), c + int(fs))
        win = win[np.all(np.isfinite(q[win]), axis=1)]
        points.append(int(win[np.argmin(rate[win])]))
    parts = {"imu_gyr": [], "imu_acc": [], "imu_mag": [], "opt_quat": [], "movement": []}
    ends = []
    start = 0
    offset = 0
    for p in points:
        for key, arr in (("imu_gyr", gyr), ("imu_acc", acc), ("imu_mag", mag), ("opt_quat", q),
                         ("movement", mv)):
            parts[key].append(arr[start:p + 1])
        Rk = rot_matrices(broad_eval.normalise(q[p])[None, :])[0]
        parts["imu_gyr"].append(gyr[idx] + math.radians(args.rest_bias_dps))
        parts["imu_acc"].append(acc_r_w @ Rk)
        parts["imu_mag"].append(mag_r_w @ Rk)
        parts["opt_quat"].append(np.tile(q[p], (n_rest, 1)))
        parts["movement"].append(np.zeros(n_rest, bool))
        offset += p + 1 - start + n_rest
        ends.append(offset - 1)
        start = p + 1
    for key, arr in (("imu_gyr", gyr), ("imu_acc", acc), ("imu_mag", mag), ("opt_quat", q),
                     ("movement", mv)):
        parts[key].append(arr[start:])
    out = {k: np.concatenate(v) for k, v in parts.items()}
    if args.translate:
        rng = np.random.default_rng(args.seed)
        t = np.arange(out["movement"].size) / fs
        a_lin = hand_translation(t, rng) * out["movement"][:, None]
        qs = np.where(np.all(np.isfinite(out["opt_quat"]), axis=1)[:, None], out["opt_quat"],
                      [1.0, 0, 0, 0])
        out["imu_acc"] = out["imu_acc"] + to_sensor(rot_matrices(broad_eval.normalise(qs)), a_lin)
    out["rest_ends"] = ends
    out["description"] = ("%s with %d rests of %g s spliced in at %s s%s"
                          % (d["trial"], len(points), args.break_s,
                             [round(p / fs, 1) for p in points],
                             " + translation" if args.translate else ""))
    return out


# --------------------------------------------------------------------------------- evaluation
def write(data, out_dir, name):
    import broad_import
    os.makedirs(out_dir, exist_ok=True)
    data = dict(data)
    data.update({"n": data["imu_acc"].shape[0], "rate_fraction": RATE, "trial": name})
    rec = os.path.join(out_dir, "recording.csv")
    truth = os.path.join(out_dir, "truth_quat.csv")
    broad_import.write_recording(data, rec)
    broad_import.write_truth(data, truth)
    return rec, truth


def heading_errors_deg(q_est, q_gt):
    _, heading, _ = broad_eval.error_angles(q_est, q_gt)
    return np.degrees(heading)


def report(name, q_est, data, fs, out=sys.stdout):
    q_gt = data["opt_quat"]
    s = broad_eval.score_trial(q_est, q_gt, data["movement"])
    head = heading_errors_deg(np.where(np.isfinite(q_est), q_est, 1.0),
                              np.where(np.isfinite(q_gt), q_gt, 1.0))
    after = []
    for e in data["rest_ends"]:
        a = min(e + int(5 * fs), head.size - 1)
        after.append("%.1f/%.1f" % (head[e], head[a]))
    out.write("  %-6s total %5.2f  heading %5.2f  incl %5.2f deg; heading at rest end / 5 s "
              "later: %s\n" % (name, s["total"], s["heading"], s["incl"], " ".join(after)))
    return s


def run_hips(hips, extra, rec, truth, out_dir):
    att = os.path.join(out_dir, "att.csv")
    ok, msg = common.run_replay(hips, rec, os.path.join(out_dir, "track.csv"), attitude=att,
                                extra=extra)
    if not ok:
        raise common.InputError(msg)
    t_att, q_att, _ = broad_eval.read_attitude(att, log=None)
    t_gt, _, _ = broad_eval.read_truth(truth)
    return broad_eval.align(t_gt, t_att, q_att)


def run_vqf(data, fs):
    import vqf
    f = vqf.VQF(1.0 / fs)
    r = f.updateBatch(np.ascontiguousarray(data["imu_gyr"]), np.ascontiguousarray(data["imu_acc"]),
                      np.ascontiguousarray(data["imu_mag"]))
    return r["quat9D"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("mode", choices=["synth", "splice"])
    ap.add_argument("out_dir")
    ap.add_argument("--hips", help="the hips executable (default: $HIPS_BIN)")
    ap.add_argument("--hips-arg", action="append", default=[])
    ap.add_argument("--vqf", action="store_true", help="also run VQF 9D (PyPI vqf)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--translate", action="store_true")
    ap.add_argument("--cycles", type=int, default=4)
    ap.add_argument("--peak-dps", default="300,800")
    ap.add_argument("--gyro-fs-dps", type=float, default=1000.0)
    ap.add_argument("--scale-pct", type=float, default=0.5)
    ap.add_argument("--bias-dps", type=float, default=0.5)
    ap.add_argument("--g-sens-dps-g", type=float, default=0.1,
                    help="synth: gyro linear-acceleration sensitivity, 1-sigma deg/s per g")
    ap.add_argument("--rest-bias-dps", type=float, default=0.0,
                    help="splice: the gyro reads this much more (all axes) in the rests than "
                         "in the motion (a bias that moved with the motion)")
    ap.add_argument("--trial", default=os.path.join(common.DEFAULT_SHARED, "data", "broad",
                                                    "07_undisturbed_fast_rotation_B.hdf5"))
    ap.add_argument("--breaks", type=int, default=3)
    ap.add_argument("--break-s", type=float, default=10.0)
    args = ap.parse_args(argv)
    try:
        data = synth(args) if args.mode == "synth" else splice(args)
        name = "stage_%s_%d" % (args.mode, args.seed)
        rec, truth = write(data, args.out_dir, name)
        print(data["description"])
        fs = float(RATE)
        hips = common.find_hips(args.hips)
        if hips:
            report("hips", run_hips(hips, args.hips_arg, rec, truth, args.out_dir), data, fs)
        else:
            print("  (hips not found: --hips or $HIPS_BIN)")
        if args.vqf:
            report("VQF", run_vqf(data, fs), data, fs)
    except common.InputError as exc:
        sys.stderr.write("stage: %s\n" % exc)
        return common.EXIT_INPUT
    return common.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
