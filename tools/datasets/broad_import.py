#!/usr/bin/python3
"""Imports one BROAD trial (HDF5) into the hips recording format.

usage: broad_import.py IN.hdf5 OUT_DIR

Writes OUT_DIR/recording.csv (docs/formats.md section 1: acc, gyr and mag rows of sample i at
t_us = round(i * 1e6 / rate), exact integer arithmetic) and OUT_DIR/truth_quat.csv
(t_us,qw,qx,qy,qz,movement; `nan` where the optical markers were occluded). Values are written
with the shortest text that reads back to the very same double.
"""

import argparse
import os
import sys
from fractions import Fraction

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import dataset_common as common  # noqa: E402

try:
    import h5py
    import numpy as np
except ImportError as exc:  # pragma: no cover - depends on the machine
    sys.stderr.write("broad_import: needs python3-numpy and python3-h5py (Debian): %s\n" % exc)
    sys.exit(common.EXIT_INPUT)

# BROAD's trials are recorded by a myon aktos-t; its sensor frame is the frame of the truth.
MOUNT = "BROAD IMU sensor frame (myon aktos-t, hand-held board); no mounting rotation"


def rate_fraction(rate):
    """The sampling rate as an exact fraction: BROAD's 285.714... Hz attribute is 2000/7 in float."""
    if not (rate > 0 and rate < 1e6):
        raise common.InputError("sampling_rate %r is not a positive rate in Hz" % (rate,))
    frac = Fraction(rate).limit_denominator(1000)
    if abs(float(frac) - rate) > 1e-9 * rate:
        # Not a simple fraction: keep the double's exact value (still integer arithmetic below).
        frac = Fraction(rate)
    return frac


def sample_times_us(n, frac):
    """t_us of sample i = round(i * 1e6 / rate), half up, computed in integers."""
    num, den = frac.numerator, frac.denominator
    # i * 1e6 / (num/den) = i * 1e6 * den / num; round half up = floor((2x + num) / (2 num))
    return [(2 * i * 1_000_000 * den + num) // (2 * num) for i in range(n)]


def trial_name(path):
    return os.path.splitext(os.path.basename(path))[0]


def load_trial(path):
    """Reads and checks one BROAD HDF5 file. Raises InputError naming the file and dataset."""
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise common.InputError("%s: cannot open as HDF5: %s" % (path, exc))
    with f:
        data = {}
        expect = {"imu_acc": 3, "imu_gyr": 3, "imu_mag": 3, "opt_quat": 4, "movement": 0}
        for key, width in expect.items():
            if key not in f:
                raise common.InputError("%s: dataset '%s' is missing" % (path, key))
            arr = f[key][()]
            shape_ok = (arr.ndim == 1) if width == 0 else (arr.ndim == 2 and arr.shape[1] == width)
            if not shape_ok:
                want = "(N,)" if width == 0 else "(N,%d)" % width
                raise common.InputError("%s: dataset '%s': expected shape %s, got %s"
                                        % (path, key, want, arr.shape))
            data[key] = arr
        n = data["imu_acc"].shape[0]
        for key, arr in data.items():
            if arr.shape[0] != n:
                raise common.InputError("%s: dataset '%s' has %d samples, imu_acc has %d"
                                        % (path, key, arr.shape[0], n))
        if "sampling_rate" not in f.attrs:
            raise common.InputError("%s: attribute 'sampling_rate' is missing" % path)
        try:
            rate = float(np.asarray(f.attrs["sampling_rate"]).reshape(-1)[0])
        except (TypeError, ValueError, IndexError):
            raise common.InputError("%s: attribute 'sampling_rate' is not a number" % path)
        try:
            frac = rate_fraction(rate)
        except common.InputError as exc:
            raise common.InputError("%s: %s" % (path, exc))
    for key in ("imu_acc", "imu_gyr", "imu_mag", "opt_quat"):
        data[key] = np.asarray(data[key], dtype=np.float64)
    data["movement"] = np.asarray(data["movement"]).astype(bool)
    data["rate"] = rate
    data["rate_fraction"] = frac
    data["n"] = n
    data["trial"] = trial_name(path)
    return data


def write_recording(data, path):
    """Writes recording.csv; returns the number of sensor rows left out because of NaN/inf."""
    n = data["n"]
    times = sample_times_us(n, data["rate_fraction"])
    frac = data["rate_fraction"]
    # A plain number, so that a reader may parse it; the exact fraction goes in a comment key.
    rate_text = common.fnum(float(frac))
    meta = [
        ("device", "BROAD %s" % data["trial"]),
        ("mount", MOUNT),
        ("source", "BROAD benchmark (Laidig et al., Data 6(7) 2021, doi:10.3390/data6070072), "
                   "CC BY 4.0; imported by tools/datasets/broad_import.py"),
        ("rate_hz", rate_text),
        ("rate_fraction_hz", "%d/%d" % (frac.numerator, frac.denominator)),
        # Keys the hips replay reads (firmware/cli/replay_session.cpp): the sensor frame is the
        # body frame, and BROAD's truth has its north at the magnetic north the IMU sees.
        ("mount-rpy-deg", "0,0,0"),
        ("declination-deg", "0"),
    ]
    dropped = 0
    kinds = (("acc", data["imu_acc"]), ("gyr", data["imu_gyr"]), ("mag", data["imu_mag"]))
    finite = {k: np.all(np.isfinite(a), axis=1).tolist() for k, a in kinds}
    values = {k: a.tolist() for k, a in kinds}
    fn = common.fnum
    with open(path, "w", encoding="ascii", newline="\n") as out:
        out.write(common.recording_header(meta))
        chunk = []
        for i in range(n):
            t = times[i]
            for kind, _ in kinds:
                if not finite[kind][i]:
                    dropped += 1
                    continue
                v = values[kind][i]
                chunk.append("%d,%s,%s,%s,%s\n" % (t, kind, fn(v[0]), fn(v[1]), fn(v[2])))
            if len(chunk) >= 30000:
                out.write("".join(chunk))
                chunk = []
        out.write("".join(chunk))
    return dropped


def write_truth(data, path):
    """Writes truth_quat.csv; returns the number of rows whose quaternion is NaN."""
    n = data["n"]
    times = sample_times_us(n, data["rate_fraction"])
    q = data["opt_quat"].tolist()
    ok = np.all(np.isfinite(data["opt_quat"]), axis=1).tolist()
    mv = data["movement"].tolist()
    fn = common.fnum
    nan_rows = 0
    lines = ["t_us,qw,qx,qy,qz,movement\n"]
    for i in range(n):
        if ok[i]:
            qq = q[i]
            lines.append("%d,%s,%s,%s,%s,%d\n" % (times[i], fn(qq[0]), fn(qq[1]), fn(qq[2]),
                                                 fn(qq[3]), 1 if mv[i] else 0))
        else:
            nan_rows += 1
            lines.append("%d,nan,nan,nan,nan,%d\n" % (times[i], 1 if mv[i] else 0))
    with open(path, "w", encoding="ascii", newline="\n") as out:
        out.write("".join(lines))
    return nan_rows


def import_trial(in_path, out_dir, log=sys.stderr):
    """Imports one trial; returns a summary dict. Raises InputError on unusable input."""
    data = load_trial(in_path)
    os.makedirs(out_dir, exist_ok=True)
    rec = os.path.join(out_dir, "recording.csv")
    truth = os.path.join(out_dir, "truth_quat.csv")
    dropped = write_recording(data, rec)
    nan_rows = write_truth(data, truth)
    if dropped and log:
        log.write("%s: %d sensor rows with NaN/inf values left out of %s\n"
                  % (in_path, dropped, rec))
    return {"trial": data["trial"], "samples": data["n"], "rate": data["rate"],
            "recording": rec, "truth": truth, "dropped_rows": dropped,
            "truth_nan_rows": nan_rows, "movement_samples": int(data["movement"].sum())}


def main(argv=None):
    ap = argparse.ArgumentParser(description="Import one BROAD trial (HDF5) as a hips recording.")
    ap.add_argument("input", metavar="IN.hdf5")
    ap.add_argument("out_dir", metavar="OUT_DIR")
    args = ap.parse_args(argv)
    try:
        s = import_trial(args.input, args.out_dir)
    except common.InputError as exc:
        sys.stderr.write("broad_import: %s\n" % exc)
        return common.EXIT_INPUT
    except OSError as exc:
        sys.stderr.write("broad_import: %s\n" % exc)
        return common.EXIT_INPUT
    print("%s: %d samples at %.6g Hz, %d movement samples, %d truth rows NaN -> %s"
          % (s["trial"], s["samples"], s["rate"], s["movement_samples"], s["truth_nan_rows"],
             args.out_dir))
    return common.EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
