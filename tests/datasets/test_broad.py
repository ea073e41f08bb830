"""Tests of tools/datasets/broad_import.py and broad_eval.py (python3 -m unittest)."""

import io
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest
from fractions import Fraction

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
TOOLS = os.path.join(REPO, "tools", "datasets")
sys.path.insert(0, TOOLS)

import h5py  # noqa: E402
import numpy as np  # noqa: E402

import broad_eval  # noqa: E402
import broad_import  # noqa: E402
import dataset_common as common  # noqa: E402

SHARED = os.environ.get("HIPS_SHARED_DIR", os.path.join(REPO, "..", "shared"))
BROAD = os.path.join(SHARED, "data", "broad")
FAKE_HIPS = os.path.join(HERE, "fake_hips.py")
RATE = 2000.0 / 7.0


def q_axis(axis, deg):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    h = math.radians(deg) / 2
    return np.r_[math.cos(h), math.sin(h) * a]


def qm(a, b):
    return broad_eval.quat_mul(np.asarray(a, float)[None], np.asarray(b, float)[None])[0]


def rotate(q, v):
    qv = np.r_[0.0, v]
    return qm(qm(q, qv), q * np.array([1, -1, -1, -1]))[1:]


def deg(x):
    return np.degrees(x)


def write_trial(path, n, q_gt, movement, rate=RATE, seed=1, nan_mag_row=None, drop=None):
    """A small BROAD-like HDF5 file. q_gt: (4,) for all samples or (n,4)."""
    rng = np.random.default_rng(seed)
    acc = rng.normal([0, 0, 9.81], 0.05, (n, 3))
    gyr = rng.normal(0, 0.01, (n, 3))
    mag = rng.normal([0, 16, -41], 0.3, (n, 3))
    if nan_mag_row is not None:
        mag[nan_mag_row] = np.nan
    q = np.tile(q_gt, (n, 1)) if np.ndim(q_gt) == 1 else np.asarray(q_gt, float)
    with h5py.File(path, "w") as f:
        sets = {"imu_acc": acc, "imu_gyr": gyr, "imu_mag": mag, "opt_quat": q,
                "opt_pos": np.zeros((n, 3)), "movement": np.asarray(movement, bool)}
        for k, v in sets.items():
            if k != drop:
                f.create_dataset(k, data=v)
        if drop != "sampling_rate":
            f.attrs["sampling_rate"] = rate
    return acc, gyr, mag, q


def read_recording(path):
    with open(path) as f:
        lines = f.read().splitlines()
    header = []
    i = 0
    while lines[i].startswith("#"):
        header.append(lines[i])
        i += 1
    cols = lines[i]
    rows = [l.split(",") for l in lines[i + 1:]]
    return header, cols, rows


class ScoringTest(unittest.TestCase):
    def angles(self, q_est, q_gt):
        t, h, i = broad_eval.error_angles(np.asarray(q_est)[None], np.asarray(q_gt)[None])
        return deg(t[0]), deg(h[0]), deg(i[0])

    def test_pure_yaw_error_of_10_deg(self):
        t, h, i = self.angles(q_axis([0, 0, 1], 10), [1, 0, 0, 0])
        self.assertAlmostEqual(t, 10.0, places=9)
        self.assertAlmostEqual(h, 10.0, places=9)
        self.assertAlmostEqual(i, 0.0, places=6)

    def test_yaw_error_is_taken_in_the_earth_frame(self):
        gt = qm(q_axis([0, 0, 1], 70), qm(q_axis([0, 1, 0], -20), q_axis([1, 0, 0], 30)))
        est = qm(q_axis([0, 0, 1], -10), gt)  # earth-frame yaw error of -10 deg
        t, h, i = self.angles(est, gt)
        self.assertAlmostEqual(h, 10.0, places=9)
        self.assertAlmostEqual(t, 10.0, places=9)
        self.assertAlmostEqual(i, 0.0, places=6)
        # the same 10 deg about the sensor's own z of a tilted body is not a pure heading error
        t2, h2, i2 = self.angles(qm(gt, q_axis([0, 0, 1], 10)), gt)
        self.assertAlmostEqual(t2, 10.0, places=9)
        self.assertGreater(i2, 1.0)

    def test_pure_inclination_error(self):
        gt = q_axis([0.3, -0.2, 0.9], 123)
        t, h, i = self.angles(qm(q_axis([1, 0, 0], 5), gt), gt)
        self.assertAlmostEqual(t, 5.0, places=9)
        self.assertAlmostEqual(h, 0.0, places=6)
        self.assertAlmostEqual(i, 5.0, places=9)

    def test_heading_and_inclination_split_of_a_combined_error(self):
        a, b = 30.0, 12.0
        t, h, i = self.angles(qm(q_axis([0, 0, 1], a), q_axis([1, 0, 0], b)), [1, 0, 0, 0])
        self.assertAlmostEqual(h, a, places=9)
        self.assertAlmostEqual(i, b, places=9)
        want = 2 * math.degrees(math.acos(math.cos(math.radians(a / 2)) * math.cos(math.radians(b / 2))))
        self.assertAlmostEqual(t, want, places=9)

    def test_sign_of_the_quaternion_does_not_matter(self):
        gt = q_axis([1, 2, 3], 77)
        t, h, i = self.angles(-gt, gt)
        self.assertAlmostEqual(t, 0.0, places=5)
        self.assertAlmostEqual(h, 0.0, places=5)
        self.assertAlmostEqual(i, 0.0, places=5)

    def test_180_deg_yaw_error(self):
        t, h, i = self.angles(q_axis([0, 0, 1], 180), [1, 0, 0, 0])
        self.assertAlmostEqual(h, 180.0, places=9)
        self.assertAlmostEqual(t, 180.0, places=9)

    def test_rmse_over_movement_samples_with_truth(self):
        gt = np.tile([1.0, 0, 0, 0], (5, 1))
        gt[3] = np.nan  # occluded: not scored even though movement is true
        est = np.array([q_axis([0, 0, 1], 3), q_axis([0, 0, 1], 4), q_axis([0, 0, 1], 50),
                        q_axis([0, 0, 1], 90), q_axis([0, 0, 1], 4)])
        movement = np.array([True, True, False, True, False])
        s = broad_eval.score_trial(est, gt, movement)
        self.assertEqual(s["scored"], 2)
        self.assertEqual(s["missing"], 0)
        self.assertAlmostEqual(s["heading"], math.sqrt((9 + 16) / 2), places=9)
        self.assertAlmostEqual(s["total"], math.sqrt((9 + 16) / 2), places=9)
        self.assertAlmostEqual(s["incl"], 0.0, places=5)

    def test_samples_without_an_estimate_are_counted_missing(self):
        gt = np.tile([1.0, 0, 0, 0], (4, 1))
        est = np.array([q_axis([0, 0, 1], 2)] * 4)
        est[1] = np.nan
        s = broad_eval.score_trial(est, gt, np.ones(4, bool))
        self.assertEqual(s["scored"], 3)
        self.assertEqual(s["missing"], 1)
        self.assertAlmostEqual(s["total"], 2.0, places=9)

    def test_align_matches_equal_times_only_and_takes_the_last_duplicate(self):
        t_gt = np.array([0, 3500, 7000, 10500], dtype=np.int64)
        t_att = np.array([3500, 0, 7000, 7000, 7001], dtype=np.int64)
        q_att = np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [9, 9, 9, 9]], float)
        q = broad_eval.align(t_gt, t_att, q_att)
        np.testing.assert_array_equal(q[0], [1, 0, 0, 0])
        np.testing.assert_array_equal(q[1], [0, 1, 0, 0])
        np.testing.assert_array_equal(q[2], [0, 0, 0, 1])
        self.assertTrue(np.all(np.isnan(q[3])))

    def test_read_attitude_reports_and_skips_bad_rows(self):
        d = tempfile.mkdtemp()
        try:
            p = os.path.join(d, "att.csv")
            with open(p, "w") as f:
                f.write("t_us,qw,qx,qy,qz\n0,1,0,0,0\n3500,1,0,0\n7000,nan,0,0,0\n"
                        "x,1,0,0,0\n10500,0.5,0.5,0.5,0.5\n")
            log = io.StringIO()
            t, q, st = broad_eval.read_attitude(p, log=log)
            self.assertEqual(t.tolist(), [0, 10500])
            self.assertEqual(st["bad_rows"], 3)
            self.assertIn("att.csv:3:", log.getvalue())
            self.assertIn("att.csv:4:", log.getvalue())
            self.assertIn("att.csv:5:", log.getvalue())
            with open(p, "w") as f:
                f.write("t_us,qw,qx\n")
            with self.assertRaises(common.InputError) as cm:
                broad_eval.read_attitude(p, log=None)
            self.assertIn("qy", str(cm.exception))
        finally:
            shutil.rmtree(d)

    def test_groups_from_trials_json_or_the_file_name(self):
        table = {"24_disturbed_tapping_A": ["all_trials", "disturbed", "tapping"]}
        self.assertEqual(broad_eval.groups_of("24_disturbed_tapping_A", table),
                         ["disturbed", "tapping"])
        self.assertEqual(broad_eval.groups_of("99_undisturbed_new", table), ["undisturbed"])
        self.assertEqual(broad_eval.groups_of("weird", None), [])
        res = [{"trial": "01_undisturbed_a", "score": {"total": 1.0, "heading": 0.5, "incl": 0.2}},
               {"trial": "02_undisturbed_b", "score": {"total": 3.0, "heading": 1.5, "incl": 0.4}},
               {"trial": "03_disturbed_c", "score": {"total": 5.0, "heading": 4.0, "incl": 1.0}},
               {"trial": "04_disturbed_d", "score": None, "error": "boom"}]
        m = broad_eval.group_means(res, None)
        self.assertEqual(m["undisturbed"], (2, 2.0, 1.0, 0.30000000000000004))
        self.assertEqual(m["disturbed"][0:2], (1, 5.0))
        self.assertEqual(m["all"][0:2], (3, 3.0))

    def test_check_targets(self):
        def r(name, total, missing=0):
            return {"trial": name, "score": {"total": total, "heading": total, "incl": 0.1,
                                             "missing": missing}}
        good = [r("01_undisturbed_a", 1.5), r("02_undisturbed_b", 2.0), r("03_disturbed_c", 4.0)]
        m = broad_eval.group_means(good, None)
        self.assertEqual(broad_eval.check_targets(good, m, 3), [])
        self.assertTrue(broad_eval.check_targets(good, m, 4))  # a trial not evaluated
        bad = [r("01_undisturbed_a", 2.7), r("03_disturbed_c", 3.0)]
        fails = broad_eval.check_targets(bad, broad_eval.group_means(bad, None), 2)
        self.assertEqual(len(fails), 1)
        self.assertIn("undisturbed", fails[0])
        # A group a subset holds less than half of is not held to the references (means over all
        # its trials); one it holds half of or more is; the mean total always is.
        bad_m = broad_eval.group_means(bad, None)
        self.assertEqual(broad_eval.check_targets(bad, bad_m, 2, {"undisturbed": 3}), [])
        self.assertEqual(len(broad_eval.check_targets(bad, bad_m, 2, {"undisturbed": 2})), 1)
        high = [r("01_undisturbed_a", 2.0), r("03_disturbed_c", 5.0)]
        fails = broad_eval.check_targets(high, broad_eval.group_means(high, None), 2)
        self.assertEqual(len(fails), 1)
        self.assertIn("mean total", fails[0])
        self.assertEqual(len(broad_eval.check_targets(high, broad_eval.group_means(high, None), 2,
                                                      {"undisturbed": 3})), 1)
        miss = [r("01_undisturbed_a", 1.0, missing=5), r("03_disturbed_c", 1.0)]
        fails = broad_eval.check_targets(miss, broad_eval.group_means(miss, None), 2)
        self.assertTrue(any("without an attitude" in f for f in fails))
        # Steps counted in motion without walking: 2 per minute fails, 1 passes.
        for res in good:
            res["steps"], res["minutes"] = 6, 3.0
        fails = broad_eval.check_targets(good, m, 3)
        self.assertEqual(len(fails), 1)
        self.assertIn("without walking", fails[0])
        good[0]["steps"] = 3
        good[1]["steps"] = good[2]["steps"] = 3
        self.assertEqual(broad_eval.check_targets(good, m, 3), [])


class ImportTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="broad_test_")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def run_import(self, src, out):
        return subprocess.run([sys.executable, os.path.join(TOOLS, "broad_import.py"), src, out],
                              capture_output=True, text=True)

    def test_sample_times_are_exact_integers(self):
        self.assertEqual(broad_import.rate_fraction(RATE), Fraction(2000, 7))
        self.assertEqual(broad_import.sample_times_us(4, Fraction(2000, 7)), [0, 3500, 7000, 10500])
        self.assertEqual(broad_import.sample_times_us(4, Fraction(300)), [0, 3333, 6667, 10000])
        # far into a long trial no float drift: sample 10^7 at 2000/7 Hz is exactly 3.5e10 us
        self.assertEqual(broad_import.sample_times_us(10 ** 7 + 1, Fraction(2000, 7))[-1],
                         35_000_000_000)

    def test_synthetic_trial(self):
        n = 20
        gt = np.tile(q_axis([0, 0, 1], 30), (n, 1))
        gt[2:4] = np.nan
        movement = np.zeros(n, bool)
        movement[5:15] = True
        src = os.path.join(self.dir, "07_undisturbed_synthetic.hdf5")
        acc, gyr, mag, _ = write_trial(src, n, gt, movement, nan_mag_row=6)
        out = os.path.join(self.dir, "out")
        p = self.run_import(src, out)
        self.assertEqual(p.returncode, 0, p.stderr)
        header, cols, rows = read_recording(os.path.join(out, "recording.csv"))
        self.assertEqual(header[0], "# hips-recording 1")
        self.assertIn("# device: BROAD 07_undisturbed_synthetic", header)
        self.assertTrue(any(h.startswith("# mount: ") for h in header))
        self.assertEqual(cols, "t_us,kind,v1,v2,v3")
        self.assertEqual(len(rows), 3 * n - 1)  # the NaN mag row is left out
        self.assertIn("left out", p.stderr)
        by = {}
        for r in rows:
            self.assertEqual(len(r), 5)
            by[(int(r[0]), r[1])] = [float(x) for x in r[2:]]
        ts = [int(r[0]) for r in rows]
        self.assertEqual(ts, sorted(ts))
        for i in range(n):
            t = 3500 * i
            self.assertEqual(by[(t, "acc")], acc[i].tolist())  # bit-exact round trip
            self.assertEqual(by[(t, "gyr")], gyr[i].tolist())
            if i != 6:
                self.assertEqual(by[(t, "mag")], mag[i].tolist())
        self.assertNotIn((3500 * 6, "mag"), by)
        # acc, gyr, mag order within one sample: acc and gyr adjacent so the reader merges them
        self.assertEqual([r[1] for r in rows[:3]], ["acc", "gyr", "mag"])

        with open(os.path.join(out, "truth_quat.csv")) as f:
            lines = f.read().splitlines()
        self.assertEqual(lines[0], "t_us,qw,qx,qy,qz,movement")
        self.assertEqual(len(lines), n + 1)
        self.assertEqual(lines[3], "7000,nan,nan,nan,nan,0")
        t, q, mv = broad_eval.read_truth(os.path.join(out, "truth_quat.csv"))
        self.assertEqual(t.tolist(), [3500 * i for i in range(n)])
        self.assertEqual(mv.tolist(), movement.tolist())
        np.testing.assert_array_equal(q[0], gt[0])
        self.assertTrue(np.all(np.isnan(q[2])))

    def test_bad_inputs_give_clear_errors(self):
        out = os.path.join(self.dir, "out")
        cases = [("imu_gyr", "dataset 'imu_gyr' is missing"),
                 ("sampling_rate", "attribute 'sampling_rate' is missing")]
        for drop, msg in cases:
            src = os.path.join(self.dir, "bad_%s.hdf5" % drop)
            write_trial(src, 5, [1, 0, 0, 0], np.ones(5, bool), drop=drop)
            p = self.run_import(src, out)
            self.assertEqual(p.returncode, common.EXIT_INPUT)
            self.assertIn(msg, p.stderr)
            self.assertIn(src, p.stderr)
        src = os.path.join(self.dir, "short.hdf5")
        write_trial(src, 5, np.tile([1.0, 0, 0, 0], (4, 1)), np.ones(5, bool))
        p = self.run_import(src, out)
        self.assertEqual(p.returncode, common.EXIT_INPUT)
        self.assertIn("'opt_quat' has 4 samples", p.stderr)
        src = os.path.join(self.dir, "not_hdf5.hdf5")
        with open(src, "w") as f:
            f.write("hello\n")
        p = self.run_import(src, out)
        self.assertEqual(p.returncode, common.EXIT_INPUT)
        self.assertIn("cannot open as HDF5", p.stderr)
        p = self.run_import(os.path.join(self.dir, "absent.hdf5"), out)
        self.assertEqual(p.returncode, common.EXIT_INPUT)

    def test_excerpt_of_a_real_trial(self):
        names = ["10_undisturbed_slow_translation_A.hdf5"]
        if os.path.isdir(BROAD):
            names += sorted(f for f in os.listdir(BROAD) if f.endswith(".hdf5"))
        srcs = [os.path.join(BROAD, n) for n in names if os.path.isfile(os.path.join(BROAD, n))]
        if not srcs:
            self.skipTest("BROAD data absent (%s)" % BROAD)
        src = srcs[0]
        n = 572  # 2 s at 2000/7 Hz
        ex = os.path.join(self.dir, "excerpt.hdf5")
        with h5py.File(src, "r") as f, h5py.File(ex, "w") as g:
            for k in f:
                g.create_dataset(k, data=f[k][:n])
            for k, v in f.attrs.items():
                g.attrs[k] = v
            acc = f["imu_acc"][:n]
            mag = f["imu_mag"][:n]
            qgt = f["opt_quat"][:n]
        out = os.path.join(self.dir, "out")
        p = self.run_import(ex, out)
        self.assertEqual(p.returncode, 0, p.stderr)
        header, _, rows = read_recording(os.path.join(out, "recording.csv"))
        self.assertEqual(len(rows), 3 * n)
        self.assertEqual(int(rows[-1][0]), 3500 * (n - 1))
        accs = np.array([[float(x) for x in r[2:]] for r in rows if r[1] == "acc"])
        np.testing.assert_array_equal(accs, acc)
        # Sign conventions of the data (what the estimator must assume): at rest the specific
        # force points up (+9.81 in the world frame after the truth rotation, sensor -> ENU) and
        # the field's horizontal part points to +y (the truth's north is magnetic north).
        ok = np.all(np.isfinite(qgt), axis=1)
        if ok.sum() < 10:
            self.skipTest("no truth in the first 2 s of %s" % src)
        aw = np.array([rotate(q, a) for q, a in zip(qgt[ok], acc[ok])])
        mw = np.array([rotate(q, m) for q, m in zip(qgt[ok], mag[ok])])
        a_med = np.median(aw, axis=0)
        self.assertGreater(a_med[2], 9.6)
        self.assertLess(a_med[2], 10.0)
        self.assertLess(np.hypot(a_med[0], a_med[1]), 0.5)
        m_med = np.median(mw, axis=0)
        self.assertGreater(m_med[1], 10.0)
        self.assertLess(abs(m_med[0]), 0.2 * m_med[1])
        self.assertLess(m_med[2], 0.0)  # northern hemisphere: the field dips down


class EvalPlumbingTest(unittest.TestCase):
    """broad_eval.py end to end with fake_hips.py (identity attitude) on synthetic trials whose
    truth is a known constant yaw, so the expected RMSEs are known in advance."""

    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="broad_eval_test_")
        self.data = os.path.join(self.dir, "data")
        os.makedirs(self.data)
        n = 40
        mv = np.ones(n, bool)
        mv[:5] = False
        write_trial(os.path.join(self.data, "01_undisturbed_a.hdf5"), n, q_axis([0, 0, 1], 10), mv)
        write_trial(os.path.join(self.data, "02_disturbed_b.hdf5"), n, q_axis([0, 0, 1], -20), mv)
        write_trial(os.path.join(self.data, "03_disturbed_c.hdf5"), n, q_axis([1, 0, 0], 4), mv)

    def tearDown(self):
        shutil.rmtree(self.dir)

    def run_eval(self, *args, env=None):
        e = dict(os.environ)
        e.pop("HIPS_BIN", None)
        e.update(env or {})
        return subprocess.run([sys.executable, os.path.join(TOOLS, "broad_eval.py")] + list(args),
                              capture_output=True, text=True, env=e)

    def test_tables_and_check(self):
        work = os.path.join(self.dir, "work")
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, "--work", work, "--jobs", "2",
                          "--check")
        self.assertEqual(p.returncode, common.EXIT_FAIL, p.stdout + p.stderr)
        lines = p.stdout.splitlines()
        row = {l.split()[0]: l.split() for l in lines if l.startswith(("01_", "02_", "03_"))
               and "deg" not in l}
        self.assertEqual(row["01_undisturbed_a"][1:6], ["10.00", "10.00", "0.00", "35", "0"])
        self.assertEqual(row["02_disturbed_b"][1:4], ["20.00", "20.00", "0.00"])
        self.assertEqual(row["03_disturbed_c"][1:4], ["4.00", "0.00", "4.00"])
        grp = {l.split()[0]: l for l in lines if l.startswith(("all ", "undisturbed ", "disturbed "))}
        self.assertIn("11.33/10.00/1.33", grp["all"].replace(" ", ""))
        self.assertIn("12.00/10.00/2.00", grp["disturbed"].replace(" ", ""))
        self.assertIn("2.67/2.55/0.60", grp["all"].replace(" ", ""))  # VQF beside
        self.assertIn("CHECK FAILED", p.stdout)
        self.assertIn("mean total RMSE 11.33", p.stdout)
        self.assertTrue(os.path.isfile(os.path.join(work, "01_undisturbed_a", "att.csv")))

    def test_missing_estimates_fail_the_check(self):
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, "--check", "--trials", "01_",
                          env={"FAKE_HIPS_ATT_FROM_US": str(3500 * 20)})
        self.assertEqual(p.returncode, common.EXIT_FAIL)
        self.assertIn("without an attitude estimate in: 01_undisturbed_a", p.stdout)

    def test_failing_replay_is_reported(self):
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, "--jobs", "1",
                          env={"FAKE_HIPS_FAIL": "1"})
        self.assertEqual(p.returncode, common.EXIT_FAIL)
        self.assertIn("ERROR: hips replay exited with 3: fake_hips: asked to fail", p.stdout)

    def test_skips(self):
        absent = os.path.join(self.dir, "nothing")
        p = self.run_eval("--hips", FAKE_HIPS, "--data", absent)
        self.assertEqual(p.returncode, 0)
        self.assertIn("SKIP", p.stdout)
        p = self.run_eval("--hips", FAKE_HIPS, "--data", absent, "--check")
        self.assertEqual(p.returncode, common.EXIT_SKIP)
        p = self.run_eval("--hips", os.path.join(self.dir, "no_hips"), "--data", self.data, "--check")
        self.assertEqual(p.returncode, common.EXIT_SKIP)
        self.assertIn("hips executable not found", p.stdout)
        p = self.run_eval("--data", self.data, "--check", env={"HIPS_BIN": FAKE_HIPS})
        self.assertEqual(p.returncode, common.EXIT_FAIL)  # found through $HIPS_BIN, and scored

    def test_halves_split_by_trial_number(self):
        def trials(*args):
            p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, *args)
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            return sorted(l.split()[0] for l in p.stdout.splitlines()
                          if l.startswith(("01_", "02_", "03_")) and "deg" not in l)
        self.assertEqual(trials("--half", "even"), ["02_disturbed_b"])
        self.assertEqual(trials("--half", "odd"), ["01_undisturbed_a", "03_disturbed_c"])
        self.assertEqual(len(trials()), 3)
        self.assertEqual(trials("--half", "odd", "--trials", "_c"), ["03_disturbed_c"])
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, "--half", "even", "--trials",
                          "_a")
        self.assertEqual(p.returncode, common.EXIT_INPUT)
        write_trial(os.path.join(self.data, "extra_trial.hdf5"), 10, q_axis([0, 0, 1], 0),
                    np.ones(10, bool))
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, "--half", "odd")
        self.assertEqual(p.returncode, common.EXIT_INPUT)
        self.assertIn("extra_trial.hdf5: file name does not start with a trial number", p.stderr)

    def test_groups_from_trials_json(self):
        with open(os.path.join(self.data, "trials.json"), "w") as f:
            json.dump({"groups": [], "trials": {
                "01_undisturbed_a": {"groups": ["all_trials", "undisturbed", "rotation"]},
                "02_disturbed_b": {"groups": ["all_trials", "disturbed", "tapping"]},
                "03_disturbed_c": {"groups": ["all_trials", "disturbed", "tapping"]}}}, f)
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        tap = [l for l in p.stdout.splitlines() if l.startswith("tapping ")]
        self.assertEqual(len(tap), 1)
        self.assertIn("12.00/10.00/2.00", tap[0].replace(" ", ""))


if __name__ == "__main__":
    unittest.main()
