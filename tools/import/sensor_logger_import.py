#!/usr/bin/python3
"""Convert a "Sensor Logger" (Kelvin Tsz Hei Choi, Android/iOS) CSV export into a HIPS recording.

    sensor_logger_import.py IN_DIR_OR_ZIP OUT.csv [--platform auto|android|ios|standardised]
                            [--mount belt-upright-screen-out]

Input: the export folder or its zip, with Accelerometer.csv / Gyroscope.csv / Magnetometer.csv
(and optionally TotalAcceleration.csv, Gravity.csv, Metadata.csv), each `time,seconds_elapsed,z,y,x`
with `time` in UTC nanoseconds. Columns are found by name, not position.
Output: docs/formats.md section 1 (`# hips-recording 1`). Python 3 standard library only.
See docs/phone_import.md for what was verified about the app and what is assumed.
"""

import argparse
import csv
import io
import math
import os
import sys
import zipfile

G0 = 9.80665

# Which file gives the specific force (gravity included, +9.81 up at rest), in order of preference.
# TotalAcceleration.csv is the raw (gravity-included) accelerometer on Android; Accelerometer.csv
# is user acceleration only (gravity removed), so it needs Gravity.csv added back.
MOUNTS = {
    # Phone upright on the belt, screen facing away from the body: phone y (up the screen) is the
    # body's up, phone z (out of the screen) its forward, so phone x (right) is the body's left.
    # As [mount] rpy_deg (sensor frame in the body frame, R = Rz(yaw) Ry(pitch) Rx(roll)): 90,0,90.
    "belt-upright-screen-out": (90.0, 0.0, 90.0),
}


class Source:
    """The export's files by lower-case base name, from a folder (searched two levels) or a zip."""

    def __init__(self, path):
        self.path = path
        self.files = {}
        self.zip = None
        if os.path.isdir(path):
            for root, dirs, names in os.walk(path):
                dirs.sort()
                if root != path:
                    dirs[:] = []  # the folder itself and one level below (an unzipped export)
                for n in names:
                    self.files.setdefault(n.lower(), os.path.join(root, n))
        elif zipfile.is_zipfile(path):
            self.zip = zipfile.ZipFile(path)
            for info in self.zip.infolist():
                if not info.is_dir():
                    self.files.setdefault(os.path.basename(info.filename).lower(), info.filename)
        else:
            raise OSError("%s: neither a folder nor a zip file" % path)

    def has(self, name):
        return name.lower() in self.files

    def label(self, name):
        return self.files[name.lower()] if self.zip is None else self.path + ":" + self.files[name.lower()]

    def open_text(self, name):
        member = self.files[name.lower()]
        if self.zip is None:
            return open(member, newline="", encoding="utf-8", errors="replace")
        return io.TextIOWrapper(self.zip.open(member), newline="", encoding="utf-8", errors="replace")


class Log:
    def __init__(self, max_lines=50):
        self.count = 0
        self.max_lines = max_lines

    def bad(self, where, why):
        self.count += 1
        if self.count <= self.max_lines:
            print("%s: %s, skipped" % (where, why), file=sys.stderr)
        elif self.count == self.max_lines + 1:
            print("(further bad rows not listed)", file=sys.stderr)


def read_xyz(src, name, log):
    """[(t_ns, (x, y, z))] in time order; bad rows reported as file:line and skipped."""
    label = src.label(name)
    out = []
    with src.open_text(name) as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            log.bad(label + ":1", "empty file")
            return out
        cols = [h.strip().lower() for h in header]
        try:
            it, ix, iy, iz = (cols.index(c) for c in ("time", "x", "y", "z"))
        except ValueError:
            log.bad(label + ":1", "header lacks time,x,y,z (%s)" % ",".join(header))
            return out
        need = max(it, ix, iy, iz) + 1
        last = None
        for row in reader:
            where = "%s:%d" % (label, reader.line_num)
            if not row or (len(row) == 1 and not row[0].strip()):
                continue
            if len(row) < need:
                log.bad(where, "%d fields, %d expected" % (len(row), len(cols)))
                continue
            try:
                t = int(row[it].strip())  # integer ns: ~1.7e18 does not fit a double exactly
            except ValueError:
                log.bad(where, "field time: not an integer (%r)" % row[it])
                continue
            try:
                v = tuple(float(row[i]) for i in (ix, iy, iz))
            except ValueError:
                log.bad(where, "a value field is not a number")
                continue
            if not all(math.isfinite(a) for a in v):
                log.bad(where, "non-finite value")
                continue
            if last is not None and t < last:
                log.bad(where, "time goes back (%d < %d)" % (t, last))
                continue
            if last is not None and t == last:
                log.bad(where, "duplicate time %d" % t)
                continue
            last = t
            out.append((t, v))
    return out


def median_period(samples):
    d = sorted(b[0] - a[0] for a, b in zip(samples, samples[1:]))
    return d[len(d) // 2] if d else 0


def resample(src, times):
    """Linear interpolation of src [(t_ns, v)] at integer times; None where src has no bracket
    or the bracketing samples are further apart than a gap (never bridge a dropout)."""
    if len(src) < 2:
        return [None] * len(times)
    max_gap = max(5 * median_period(src), 20_000_000)
    out = []
    j = 0
    for t in times:
        while j + 1 < len(src) and src[j + 1][0] < t:
            j += 1
        a = src[j]
        if a[0] == t:
            out.append(a[1])
            continue
        if j + 1 >= len(src) or a[0] > t:
            out.append(None)
            continue
        b = src[j + 1]
        if b[0] - a[0] > max_gap:
            out.append(None)
            continue
        w = (t - a[0]) / (b[0] - a[0])  # integer ns differences: exact before the division
        out.append(tuple(p + w * (q - p) for p, q in zip(a[1], b[1])))
    return out


def detect_platform(src, log):
    """'android' or 'ios' from Metadata.csv (a `platform` column, assumed), else android."""
    if not src.has("Metadata.csv"):
        return "android", "no Metadata.csv: assumed android"
    with src.open_text("Metadata.csv") as f:
        rows = list(csv.reader(f))
    if len(rows) >= 2:
        cols = [h.strip().lower() for h in rows[0]]
        if "platform" in cols and len(rows[1]) > cols.index("platform"):
            p = rows[1][cols.index("platform")].strip().lower()
            if p in ("ios", "android"):
                return p, "Metadata.csv platform=" + p
    return "android", "Metadata.csv has no platform column: assumed android"


def fmt(v):
    return "%.9g" % v


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("input", help="Sensor Logger export folder or zip")
    ap.add_argument("output", help="HIPS recording to write")
    ap.add_argument("--platform", choices=("auto", "android", "ios", "standardised"), default="auto",
                    help="sign convention of the acceleration files (auto: Metadata.csv)")
    ap.add_argument("--mount", choices=sorted(MOUNTS),
                    help="write # mount-rpy-deg for this phone placement (default: none)")
    a = ap.parse_args(argv)

    try:
        src = Source(a.input)
    except (OSError, zipfile.BadZipFile) as e:
        print("sensor_logger_import: %s" % e, file=sys.stderr)
        return 2
    log = Log()
    if a.platform == "auto":
        platform, why = detect_platform(src, log)
    else:
        platform, why = a.platform, "--platform " + a.platform
    # iOS (without "Standardise Units & Frames") reports acceleration and gravity with the opposite
    # sign on all three axes; the Android convention is the specific force HIPS wants.
    acc_sign = -1.0 if platform == "ios" else 1.0

    try:
        if src.has("TotalAcceleration.csv"):
            acc = read_xyz(src, "TotalAcceleration.csv", log)
            acc_from = "TotalAcceleration.csv"
        elif src.has("Accelerometer.csv") and src.has("Gravity.csv"):
            user = read_xyz(src, "Accelerometer.csv", log)
            grav = resample(read_xyz(src, "Gravity.csv", log), [t for t, _ in user])
            acc = [(t, tuple(p + q for p, q in zip(u, g))) for (t, u), g in zip(user, grav) if g is not None]
            if len(acc) < len(user):
                print("%d Accelerometer.csv samples without Gravity.csv around them, dropped"
                      % (len(user) - len(acc)), file=sys.stderr)
            acc_from = "Accelerometer.csv + Gravity.csv"
        else:
            print("sensor_logger_import: %s: needs TotalAcceleration.csv, or Accelerometer.csv and "
                  "Gravity.csv (gravity must be included)" % a.input, file=sys.stderr)
            return 2
        acc = [(t, tuple(acc_sign * c for c in v)) for t, v in acc]
        gyr = read_xyz(src, "Gyroscope.csv", log) if src.has("Gyroscope.csv") else []
        mag = read_xyz(src, "Magnetometer.csv", log) if src.has("Magnetometer.csv") else []
    except OSError as e:
        print("sensor_logger_import: %s" % e, file=sys.stderr)
        return 2
    if not acc:
        print("sensor_logger_import: %s: no usable accelerometer samples" % a.input, file=sys.stderr)
        return 2

    mags = [math.sqrt(sum(c * c for c in v)) for _, v in acc]
    med = sorted(mags)[len(mags) // 2]
    if not 0.7 * G0 < med < 1.3 * G0:
        print("warning: median |acc| %.2f m/s^2 is far from g: is gravity really included?" % med,
              file=sys.stderr)

    # Gyro resampled onto the accelerometer's times (linear, integer time), so acc and gyr share
    # t_us as docs/formats.md section 1.2 wants; outside the gyro's span or across a gyro dropout
    # the acc row is written alone (docs/formats.md section 1.2 allows acc without gyr).
    gyr_at = resample(gyr, [t for t, _ in acc])

    t0 = min(acc[0][0], mag[0][0]) if mag else acc[0][0]

    def us(t):
        return (t - t0 + 500) // 1000  # integers only: round half up to the microsecond

    events = []  # (t_us, order, row): acc before gyr before mag at one t_us
    last_us = None
    dup = 0
    for (t, v), g in zip(acc, gyr_at):
        tu = us(t)
        if tu == last_us:
            dup += 1  # two samples rounding to one microsecond: keep the first
            continue
        last_us = tu
        events.append((tu, 0, "%d,acc,%s" % (tu, ",".join(fmt(c) for c in v))))
        if g is not None:
            events.append((tu, 1, "%d,gyr,%s" % (tu, ",".join(fmt(c) for c in g))))
    for t, v in mag:
        tu = us(t)
        events.append((tu, 2, "%d,mag,%s" % (tu, ",".join(fmt(c) for c in v))))
    events.sort(key=lambda e: (e[0], e[1]))  # stable: mag rows keep their file order

    n_acc = sum(1 for e in events if e[1] == 0)
    n_gyr = sum(1 for e in events if e[1] == 1)
    n_mag = len(events) - n_acc - n_gyr
    try:
        with open(a.output, "w", newline="\n", encoding="utf-8") as out:
            out.write("# hips-recording 1\n")
            out.write("# device: Sensor Logger <%s, %s>\n" % (platform, os.path.basename(os.path.normpath(a.input))))
            if a.mount:
                r, p, y = MOUNTS[a.mount]
                out.write("# mount: phone, %s (phone axes: x right, y up the screen, z out of the screen)\n" % a.mount)
                out.write("# mount-rpy-deg: %g,%g,%g\n" % (r, p, y))
            else:
                out.write("# mount: phone, unknown placement; phone axes: x right, y up the screen, "
                          "z out of the screen (set [mount] rpy_deg with --config)\n")
            out.write("# source: %s (%s)\n" % (acc_from, why))
            out.write("# t0_ns: %d\n" % t0)
            out.write("t_us,kind,v1,v2,v3\n")
            for e in events:
                out.write(e[2] + "\n")
    except OSError as e:
        print("sensor_logger_import: %s" % e, file=sys.stderr)
        return 2
    print("%s: %d acc, %d gyr, %d mag rows (acc from %s, %s); %d bad rows skipped, "
          "%d acc samples on a taken microsecond dropped"
          % (a.output, n_acc, n_gyr, n_mag, acc_from, platform, log.count, dup), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
