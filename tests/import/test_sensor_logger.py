"""Sensor Logger importer: synthetic exports (a phone lying still, screen up, then walking),
checked for format, order, units and acc/gyr pairing, then replayed with the built `hips`."""

import csv
import math
import os
import subprocess
import sys
import tempfile
import unittest
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
TOOL = os.path.normpath(os.path.join(HERE, "..", "..", "tools", "import", "sensor_logger_import.py"))
T0_NS = 1_702_468_800_123_456_789  # a UTC epoch in ns, as the app writes it
G0 = 9.80665
STILL_S, WALK_S = 5.0, 20.0
STEP_HZ = 1.8  # foot contacts per second


def user_acc(t):
    """Linear acceleration (gravity removed) of the phone, phone frame: x, y, z."""
    if t < STILL_S:
        return (0.0, 0.0, 0.0)
    w = 2 * math.pi * STEP_HZ * (t - STILL_S)
    return (0.8 * math.sin(w + 0.5), 0.3 * math.sin(0.5 * w), 3.0 * math.sin(w))


def gyro(t):
    if t < STILL_S:
        return (0.0, 0.0, 0.0)
    w = 2 * math.pi * STEP_HZ * (t - STILL_S)
    return (0.2 * math.sin(w), 0.1 * math.cos(w), 0.05 * math.sin(0.5 * w))


def write_sensor(path, times_ns, fn, extra_lines=()):
    with open(path, "w", newline="") as f:
        f.write("time,seconds_elapsed,z,y,x\n")  # the app's column order
        for t in times_ns:
            x, y, z = fn((t - T0_NS) * 1e-9)
            f.write("%d,%.6f,%.9g,%.9g,%.9g\n" % (t, (t - T0_NS) * 1e-9, z, y, x))
        for line in extra_lines:
            f.write(line + "\n")


def make_export(folder, total=False, ios=False, bad=True):
    """100 Hz accelerometer, a 100 Hz gyro offset by 3.3 ms, 50 Hz magnetometer."""
    os.makedirs(folder, exist_ok=True)
    n = int((STILL_S + WALK_S) * 100)
    acc_t = [T0_NS + i * 10_000_000 + (i % 3) * 17 for i in range(n)]  # a little jitter
    gyr_t = [T0_NS + 3_300_000 + i * 10_000_000 for i in range(n - 1)]
    mag_t = [T0_NS + 1_000_000 + i * 20_000_000 for i in range(n // 2)]
    s = -1.0 if ios else 1.0
    bad_rows = ["%d,0.5,1.0,2.0" % (acc_t[-1] + 1), "%d,0.5,nan,0,0" % (acc_t[-1] + 2),
                "%d,0.1,0,0,0" % (acc_t[0])] if bad else []
    if total:
        write_sensor(os.path.join(folder, "TotalAcceleration.csv"), acc_t,
                     lambda t: tuple(a + g for a, g in zip(user_acc(t), (0.0, 0.0, G0))), bad_rows)
        write_sensor(os.path.join(folder, "Accelerometer.csv"), acc_t, user_acc)  # to be ignored
    else:
        write_sensor(os.path.join(folder, "Accelerometer.csv"), acc_t,
                     lambda t: tuple(s * a for a in user_acc(t)), bad_rows)
        write_sensor(os.path.join(folder, "Gravity.csv"), acc_t, lambda t: (0.0, 0.0, s * G0))
    write_sensor(os.path.join(folder, "Gyroscope.csv"), gyr_t, gyro)
    write_sensor(os.path.join(folder, "Magnetometer.csv"), mag_t, lambda t: (20.0, 1.5, -40.0))
    if ios:
        with open(os.path.join(folder, "Metadata.csv"), "w") as f:
            f.write("version,device name,recording time,platform\n1.0,test,2023-12-13,ios\n")
    return acc_t, gyr_t, mag_t


def run_import(inp, out, *extra):
    return subprocess.run([sys.executable, TOOL, inp, out, *extra], capture_output=True, text=True)


def read_recording(path):
    with open(path) as f:
        lines = f.read().splitlines()
    meta = [l for l in lines if l.startswith("#")]
    i = len(meta)
    return lines[0], meta, lines[i], [r.split(",") for r in lines[i + 1:]]


class ImportTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.d = self.tmp.name

    def tearDown(self):
        self.tmp.cleanup()

    def check_recording(self, out, acc_t, gyr_t, mag_t, expect_mount=False):
        first, meta, columns, rows = read_recording(out)
        self.assertEqual(first, "# hips-recording 1")
        self.assertTrue(any(m.startswith("# device: Sensor Logger <") for m in meta), meta)
        self.assertTrue(any(m.startswith("# mount:") and "x right, y up the screen, z out of the screen" in m
                            for m in meta), meta)
        self.assertEqual(any(m.startswith("# mount-rpy-deg:") for m in meta), expect_mount)
        self.assertEqual(columns, "t_us,kind,v1,v2,v3")
        t = [int(r[0]) for r in rows]
        self.assertEqual(t, sorted(t), "rows out of time order")
        self.assertEqual(t[0], 0, "t_us relative to the first sample")
        for r in rows:
            self.assertEqual(len(r), 5, r)
        acc = {int(r[0]): tuple(map(float, r[2:])) for r in rows if r[1] == "acc"}
        gyr = {int(r[0]): tuple(map(float, r[2:])) for r in rows if r[1] == "gyr"}
        mag = [(int(r[0]), tuple(map(float, r[2:]))) for r in rows if r[1] == "mag"]
        t0 = min(acc_t[0], mag_t[0])
        self.assertEqual(len(acc), len(acc_t), "bad rows must not add acc samples")
        self.assertEqual(sorted(acc), [(x - t0 + 500) // 1000 for x in acc_t])
        self.assertEqual(len(mag), len(mag_t))
        self.assertEqual([m[0] for m in mag], [(x - t0 + 500) // 1000 for x in mag_t])
        # Units and axes: specific force, +g on z (screen up) while still; x,y,z not the file's z,y,x.
        still = [v for k, v in acc.items() if k < 4_000_000]
        for v in still:
            self.assertAlmostEqual(v[2], G0, places=4)
            self.assertAlmostEqual(v[0], 0.0, places=6)
        k = sorted(acc)[900]  # walking
        tt = (acc_t[900] - T0_NS) * 1e-9
        ua = user_acc(tt)
        for got, want in zip(acc[k], (ua[0], ua[1], ua[2] + G0)):
            self.assertAlmostEqual(got, want, places=5)
        for v in mag:
            self.assertEqual(v[1], (20.0, 1.5, -40.0))
        # Pairing: every gyr row shares a t_us with an acc row written just before it; gyro is
        # interpolated onto the accelerometer's times and absent outside the gyro's span.
        kinds = [(int(r[0]), r[1]) for r in rows if r[1] in ("acc", "gyr")]
        for i, (tu, kind) in enumerate(kinds):
            if kind == "gyr":
                self.assertEqual(kinds[i - 1], (tu, "acc"))
        self.assertNotIn((acc_t[0] - t0 + 500) // 1000, gyr, "no gyro before the first gyro sample")
        self.assertEqual(len(gyr), len(acc_t) - 2)  # first acc is before, last after the gyro span
        for i in (600, 901, 1777):
            ta = acc_t[i]
            j = max(j for j in range(len(gyr_t)) if gyr_t[j] <= ta)
            w = (ta - gyr_t[j]) / (gyr_t[j + 1] - gyr_t[j])
            ga, gb = gyro((gyr_t[j] - T0_NS) * 1e-9), gyro((gyr_t[j + 1] - T0_NS) * 1e-9)
            want = [p + w * (q - p) for p, q in zip(ga, gb)]
            got = gyr[(ta - t0 + 500) // 1000]
            for a, b in zip(got, want):
                self.assertAlmostEqual(a, b, places=6)
        return rows

    def test_accelerometer_plus_gravity_with_bad_rows(self):
        src = os.path.join(self.d, "walk")
        acc_t, gyr_t, mag_t = make_export(src)
        out = os.path.join(self.d, "rec.csv")
        p = run_import(src, out)
        self.assertEqual(p.returncode, 0, p.stderr)
        # Each bad row named by file:line (header is line 1, 2500 samples, then the three bad rows).
        for line, why in ((2502, "fields"), (2503, "non-finite"), (2504, "time goes back")):
            self.assertRegex(p.stderr, r"Accelerometer\.csv:%d: .*%s" % (line, why))
        self.check_recording(out, acc_t, gyr_t, mag_t)

    def test_total_acceleration_preferred_and_zip_and_mount(self):
        src = os.path.join(self.d, "export")
        acc_t, gyr_t, mag_t = make_export(os.path.join(src, "Walk_2023-12-13"), total=True, bad=False)
        zpath = os.path.join(self.d, "export.zip")
        with zipfile.ZipFile(zpath, "w") as z:
            for root, _, names in os.walk(src):
                for n in names:
                    z.write(os.path.join(root, n), os.path.relpath(os.path.join(root, n), src))
        out = os.path.join(self.d, "rec.csv")
        p = run_import(zpath, out, "--mount", "belt-upright-screen-out")
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("TotalAcceleration.csv", p.stderr)
        self.check_recording(out, acc_t, gyr_t, mag_t, expect_mount=True)
        with open(out) as f:
            self.assertIn("# mount-rpy-deg: 90,0,90\n", f.read())

    def test_mount_default_maps_phone_axes_to_body(self):
        # R = Rz(90) Ry(0) Rx(90): phone x (right) -> body left, y (up the screen) -> up,
        # z (out of the screen) -> forward.
        sys.dont_write_bytecode = True
        sys.path.insert(0, os.path.dirname(TOOL))
        import sensor_logger_import as sli
        r, p, y = (math.radians(a) for a in sli.MOUNTS["belt-upright-screen-out"])

        def rot(v):
            x1, y1, z1 = v[0], math.cos(r) * v[1] - math.sin(r) * v[2], math.sin(r) * v[1] + math.cos(r) * v[2]
            x2, z2 = math.cos(p) * x1 + math.sin(p) * z1, -math.sin(p) * x1 + math.cos(p) * z1
            return (math.cos(y) * x2 - math.sin(y) * y1, math.sin(y) * x2 + math.cos(y) * y1, z2)

        for phone, body in (((1, 0, 0), (0, 1, 0)), ((0, 1, 0), (0, 0, 1)), ((0, 0, 1), (1, 0, 0))):
            for a, b in zip(rot(phone), body):
                self.assertAlmostEqual(a, b, places=12)

    def test_ios_signs_flipped(self):
        src = os.path.join(self.d, "ios")
        acc_t, gyr_t, mag_t = make_export(src, ios=True, bad=False)
        out = os.path.join(self.d, "rec.csv")
        p = run_import(src, out)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.check_recording(out, acc_t, gyr_t, mag_t)

    def test_unusable_inputs_fail_with_reason(self):
        empty = os.path.join(self.d, "empty")
        os.makedirs(empty)
        p = run_import(empty, os.path.join(self.d, "x.csv"))
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("gravity must be included", p.stderr)
        p = run_import(os.path.join(self.d, "missing"), os.path.join(self.d, "x.csv"))
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("neither a folder nor a zip", p.stderr)


class ReplayTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        hips = os.environ.get("HIPS_BIN", "")
        if not hips or not os.access(hips, os.X_OK):
            print("SKIP: HIPS_BIN not set or not executable (%r)" % hips, flush=True)
            sys.stderr.flush()
            # unittest turns SystemExit into an error; ctest's SKIP_RETURN_CODE needs the process's.
            os._exit(77)

    def test_hips_replay_counts_steps(self):
        hips = os.environ["HIPS_BIN"]
        with tempfile.TemporaryDirectory() as d:
            src = os.path.join(d, "walk")
            make_export(src)
            rec = os.path.join(d, "rec.csv")
            self.assertEqual(run_import(src, rec).returncode, 0)
            track = os.path.join(d, "track.csv")
            p = subprocess.run([hips, "replay", rec, "-o", track], capture_output=True, text=True, timeout=120)
            self.assertEqual(p.returncode, 0, p.stderr)
            with open(track) as f:
                rows = list(csv.DictReader(f))
            steps = int(rows[-1]["steps"])
            print("hips replay: %d steps (synthetic %d)" % (steps, int(WALK_S * STEP_HZ)), file=sys.stderr)
            self.assertGreater(steps, 0)
            # The still phase must not count steps.
            still = [int(r["steps"]) for r in rows if int(r["t_us"]) < STILL_S * 1e6 - 500_000]
            self.assertTrue(all(s == 0 for s in still), still)


if __name__ == "__main__":
    unittest.main()
