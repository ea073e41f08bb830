#!/usr/bin/python3
"""Where in time a BROAD trial's attitude error arises: HIPS against VQF and the compass itself.

usage: timeline.py TRIAL.hdf5 [--hips HIPS] [--hips-arg ARG ...] [--window-s 5]

Imports the trial (broad_import), replays it with `hips replay --attitude-out`, runs VQF 9D
(PyPI `vqf`, as vqf_groups.py does) and prints one row per window: the share of scored
(movement) samples, the gyro rate's 90th percentile (deg/s), the accelerometer norm's standard
deviation (m/s^2: translation, tapping, vibration), the field's norm (uT) and dip (deg) and the
compass's own heading error (deg: the field rotated into the world by the TRUE attitude, its
east component against north; what any filter trusting the compass follows), then HIPS's and
VQF's signed heading error (median, deg) and inclination error (RMS, deg). The trial's scores
come first. Rests, fast motion and disturbances show as rows; a filter that leaves the compass
at a rest, or drifts away from it in motion, shows as a heading column that does not follow
the compass column.

Needs numpy, h5py (Debian) and vqf (a venv, see vqf_groups.py).
"""

import argparse
import os
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True
# vqf_groups sets up the import path of tools/datasets and checks for numpy.
import vqf_groups  # noqa: E402

broad_eval, common, np = vqf_groups.broad_eval, vqf_groups.common, vqf_groups.np


def rotate(q, v):
    """Rotates the rows of v (N,3) by the unit quaternions q (N,4, w x y z)."""
    w, u = q[:, :1], q[:, 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def signed_heading_deg(q_est, q_gt):
    e = broad_eval.quat_mul(broad_eval.normalise(q_est), broad_eval.quat_conj(
        broad_eval.normalise(q_gt)))
    return np.degrees(2.0 * np.arctan2(e[:, 3] * np.sign(e[:, 0]), np.abs(e[:, 0])))


def hips_quat(hips, extra, d, work):
    import broad_import
    summary = broad_import.import_trial(d["path"], work, log=None)
    att = os.path.join(work, "att.csv")
    cmd = [hips, "replay", summary["recording"], "-o", os.path.join(work, "track.csv"),
           "--attitude-out", att, "-q"] + list(extra)
    subprocess.run(cmd, check=True)
    t_att, q_att, _ = broad_eval.read_attitude(att, log=None)
    t_gt, _, _ = broad_eval.read_truth(summary["truth"])
    return broad_eval.align(t_gt, t_att, q_att)


def print_timeline(d, q_hips, q_vqf, window_s, out=sys.stdout):
    q_gt, mv, fs = d["opt_quat"], np.asarray(d["movement"], bool), float(d["rate"])
    truth_ok = np.all(np.isfinite(q_gt), axis=1)
    q_gt1 = np.where(truth_ok[:, None], q_gt, [1.0, 0.0, 0.0, 0.0])
    m_w = rotate(broad_eval.normalise(q_gt1), d["imu_mag"])
    m_w[~truth_ok] = np.nan
    compass = np.degrees(np.arctan2(m_w[:, 0], m_w[:, 1]))
    dip = np.degrees(np.arcsin(-m_w[:, 2] / np.linalg.norm(m_w, axis=1)))
    rate = np.degrees(np.linalg.norm(d["imu_gyr"], axis=1))
    acc_n = np.linalg.norm(d["imu_acc"], axis=1)
    mag_n = np.linalg.norm(d["imu_mag"], axis=1)
    cols = []
    for q in (q_hips, q_vqf):
        s = broad_eval.score_trial(q, q_gt, mv)
        out.write("  %s total %.2f heading %.2f incl %.2f\n"
                  % ("HIPS" if q is q_hips else "VQF ", s["total"], s["heading"], s["incl"]))
        ok = truth_ok & np.all(np.isfinite(q), axis=1)
        q1 = np.where(ok[:, None], q, 1.0)
        head = np.where(ok, signed_heading_deg(q1, q_gt1), np.nan)
        incl = np.where(ok, np.degrees(broad_eval.error_angles(q1, q_gt1)[2]), np.nan)
        cols.append((head, incl))
    out.write("   t_s  moving rate_p90 acc_sd  |m|   dip  compass | heading HIPS  VQF | "
              "incl HIPS  VQF\n")
    w = max(1, int(round(window_s * fs)))
    with np.errstate(all="ignore"):
        for k in range(0, mv.size, w):
            s = slice(k, min(mv.size, k + w))
            sc = mv[s] & truth_ok[s]

            def med(x):
                x = x[s][np.isfinite(x[s])]
                return float(np.median(x)) if x.size else float("nan")

            def rms(x):
                x = x[s][sc & np.isfinite(x[s])]
                return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")

            out.write("%6.0f  %5.2f %7.0f %6.2f %5.1f %5.1f %7.2f | %12.2f %5.2f | %9.2f %4.2f\n"
                      % (k / fs, mv[s].mean(), np.percentile(rate[s], 90), np.nanstd(acc_n[s]),
                         med(mag_n), med(dip), med(compass), med(cols[0][0]), med(cols[1][0]),
                         rms(cols[0][1]), rms(cols[1][1])))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    ap.add_argument("trial", help="a BROAD trial (.hdf5)")
    ap.add_argument("--hips", help="the hips executable (default: $HIPS_BIN)")
    ap.add_argument("--hips-arg", action="append", default=[], metavar="ARG")
    ap.add_argument("--window-s", type=float, default=5.0)
    args = ap.parse_args(argv)
    if not args.window_s > 0.0:
        sys.stderr.write("timeline: --window-s must be positive\n")
        return common.EXIT_INPUT
    hips = common.find_hips(args.hips)
    if not hips:
        sys.stderr.write("timeline: no hips executable (--hips or $HIPS_BIN)\n")
        return common.EXIT_INPUT
    import broad_import
    try:
        d = broad_import.load_trial(args.trial)
        d["path"] = args.trial
        with tempfile.TemporaryDirectory(prefix="hips_timeline_") as work:
            q_hips = hips_quat(hips, args.hips_arg, d, work)
        print(os.path.basename(args.trial))
        print_timeline(d, q_hips, vqf_groups.vqf_quat(d), args.window_s)
    except (common.InputError, OSError, subprocess.CalledProcessError) as exc:
        sys.stderr.write("timeline: %s\n" % exc)
        return common.EXIT_INPUT
    return common.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
