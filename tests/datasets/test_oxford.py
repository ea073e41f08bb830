"""Tests of tools/datasets/oxford_import.py and oxford_eval.py (python3 -m unittest)."""

import io
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
TOOLS = os.path.join(REPO, "tools", "datasets")
sys.path.insert(0, TOOLS)

import dataset_common as common  # noqa: E402
import oxford_eval  # noqa: E402
import oxford_import  # noqa: E402

SHARED = os.environ.get("HIPS_SHARED_DIR", os.path.join(REPO, "..", "shared"))
OXFORD = os.path.join(SHARED, "data", "oxford-step-counter", "optimisation")
FAKE_HIPS = os.path.join(HERE, "fake_hips.py")
T0 = 583718602288785  # a real boot-time origin: ~5.8e14 ns, beyond a double's ns resolution


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)


def pulse_walk(pulses, period_ns=5_000_000, step_ns=500_000_000):
    """accelerometer.csv text: gravity on y with `pulses` pulses of 13 m/s^2 (one per step)."""
    rows = []
    quiet_ns = 1_000_000_000  # a still second first, then the pulses
    n = int((quiet_ns + pulses * step_ns) / period_ns) + 100
    for i in range(n):
        t = T0 + i * period_ns + (i % 3) * 7  # a little jitter, odd nanoseconds
        s = i * period_ns - quiet_ns
        phase = s % step_ns
        k = s // step_ns
        ay = 13.0 if (s >= 0 and phase < 50_000_000 and k < pulses) else 9.81
        rows.append("%d,3,0.1,%r,0.2" % (t, ay))
    return "\n".join(rows) + "\n"


def steps_csv(n_steps):
    rows = ["%d,1,1" % T0]
    t = T0
    for k in range(n_steps):
        t += 250_000_000
        foot = k % 2
        up = [1, 1]
        up[foot] = 0
        rows.append("%d,%d,%d" % (t, up[0], up[1]))
        t += 100_000_000
        rows.append("%d,1,1" % t)
    return "\n".join(rows) + "\n"


class StepTruthTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="oxford_test_")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def test_count_of_rising_edges_of_either_foot(self):
        p = os.path.join(self.dir, "stepcounter.csv")
        write(p, "\n".join([
            "%d,1,0" % T0,          # first state: a foot already down is no step
            "%d,1,0" % (T0 + 1),
            "%d,0,0" % (T0 + 2),
            "%d,0,1" % (T0 + 3),    # foot2 down: 1
            "%d,1,1" % (T0 + 4),    # foot1 down: 2
            "%d,1,1" % (T0 + 5),
            "%d,0,0" % (T0 + 6),
            "%d,1,1" % (T0 + 7),    # both at once: 3, 4
            "%d,0,1" % (T0 + 8),
            "%d,x,1" % (T0 + 9),    # damaged: reported, skipped
            "%d,2,1" % (T0 + 10),   # not a switch state: reported, skipped
            "",
            "%d,1,1" % (T0 + 11),   # foot1 down: 5
        ]) + "\n")
        log = io.StringIO()
        n, events, bad = oxford_import.count_steps(p, log)
        self.assertEqual(n, 5)
        self.assertEqual(bad, 2)
        self.assertEqual(events, [(T0 + 3, 2), (T0 + 4, 1), (T0 + 7, 1), (T0 + 7, 2), (T0 + 11, 1)])
        self.assertIn("stepcounter.csv:10:", log.getvalue())
        self.assertIn("stepcounter.csv:11:", log.getvalue())

    def test_stats_csv(self):
        p = os.path.join(self.dir, "stats.csv")
        write(p, "#dir, user, phone, position, surface, duration(s), steps \n"
                 "Pixel_A_Hard_InHand_1, A, Pixel, InHand, Hard, 152, 305\n")
        self.assertEqual(oxford_import.load_stats(p), {"Pixel_A_Hard_InHand_1": 305})
        write(p, "Pixel_A_Hard_InHand_1, A, Pixel, InHand, Hard, 152, many\n")
        with self.assertRaises(common.InputError) as cm:
            oxford_import.load_stats(p)
        self.assertIn("stats.csv:1: field steps", str(cm.exception))

    def test_real_step_truth_agrees_with_stats_csv(self):
        stats = os.path.join(OXFORD, "stats.csv")
        if not os.path.isfile(stats):
            self.skipTest("Oxford data absent (%s)" % OXFORD)
        table = oxford_import.load_stats(stats)
        walks = sorted(os.listdir(os.path.join(OXFORD, "data")))
        self.assertEqual(len(walks), 48)
        self.assertEqual(set(walks), set(table))
        for w in walks:
            n, _, bad = oxford_import.count_steps(os.path.join(OXFORD, "data", w, "stepcounter.csv"),
                                                  None)
            self.assertEqual(bad, 0, w)
            self.assertEqual(n, table[w], w)


class ImportTest(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="oxford_test_")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def test_accelerometer_rows_times_and_bad_rows(self):
        walk = os.path.join(self.dir, "optimisation", "data", "Nexus_A_Hard_Purse_1")
        write(os.path.join(walk, "accelerometer.csv"), "\n".join([
            "%d,3,-1.829795,2.5267458,9.544153" % T0,
            "%d,3,0.5,0.25,9.75" % (T0 + 1_234_499),   # 1234.499 us -> 1234
            "%d,3,0.5,0.25,nan" % (T0 + 2_000_000),    # NaN: skipped
            "%d,3,0.5,0.25" % (T0 + 2_100_000),        # 4 fields: skipped
            "%d,3,1,2,3" % (T0 + 1_000_000),           # time goes back: skipped
            "%d,3,0.5,0.25,9.5" % (T0 + 1_234_500),    # 1234.5 us -> 1235
            "%d,3,0.5,0.25,9.5" % (T0 + 1_234_900),    # rounds to 1235 again: dropped
            "%d,3,1e-3,-2E+1,7" % (T0 + 150_000_000_001),
        ]) + "\n")
        write(os.path.join(walk, "stepcounter.csv"),
              "%d,0,0\n%d,1,0\n%d,1,1\n" % (T0 - 1_000_400, T0 + 5_000_000, T0 + 6_000_000))
        write(os.path.join(self.dir, "optimisation", "stats.csv"),
              "#dir, user, phone, position, surface, duration(s), steps \n"
              "Nexus_A_Hard_Purse_1, A, Nexus, Purse, Hard, 1, 3\n")
        out = os.path.join(self.dir, "out")
        p = subprocess.run([sys.executable, os.path.join(TOOLS, "oxford_import.py"), walk, out],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        for line in (3, 4, 5):
            self.assertIn("accelerometer.csv:%d:" % line, p.stderr)
        self.assertIn("2 steps counted", p.stderr)
        self.assertIn("stats.csv says 3", p.stderr)
        self.assertIn("DISAGREES", p.stdout)
        with open(os.path.join(out, "recording.csv")) as f:
            lines = f.read().splitlines()
        self.assertEqual(lines[0], "# hips-recording 1")
        self.assertIn("# t0_ns: %d" % T0, lines)
        self.assertTrue(any(l.startswith("# device: Oxford step counter Nexus_A_Hard_Purse_1")
                            for l in lines))
        data = lines[lines.index("t_us,kind,v1,v2,v3") + 1:]
        self.assertEqual(data, ["0,acc,-1.829795,2.5267458,9.544153",
                                "1234,acc,0.5,0.25,9.75",
                                "1235,acc,0.5,0.25,9.5",
                                "150000000,acc,0.001,-20.0,7.0"])
        with open(os.path.join(out, "truth_steps.txt")) as f:
            self.assertEqual(f.read(), "2\n")
        with open(os.path.join(out, "truth_steps.csv")) as f:
            self.assertEqual(f.read(), "t_us,foot\n5000,1\n6000,2\n")

    def test_missing_or_empty_input(self):
        walk = os.path.join(self.dir, "W_x")
        os.makedirs(walk)
        out = os.path.join(self.dir, "out")
        cmd = [sys.executable, os.path.join(TOOLS, "oxford_import.py"), walk, out]
        p = subprocess.run(cmd, capture_output=True, text=True)
        self.assertEqual(p.returncode, common.EXIT_INPUT)
        self.assertIn("accelerometer.csv: file missing", p.stderr)
        write(os.path.join(walk, "accelerometer.csv"), "garbage\n1,2\n")
        write(os.path.join(walk, "stepcounter.csv"), "")
        p = subprocess.run(cmd, capture_output=True, text=True)
        self.assertEqual(p.returncode, common.EXIT_INPUT)
        self.assertIn("no usable accelerometer row", p.stderr)

    def test_excerpt_of_a_real_walk(self):
        data = os.path.join(OXFORD, "data")
        if not os.path.isdir(data):
            self.skipTest("Oxford data absent (%s)" % OXFORD)
        walk = sorted(os.listdir(data))[0]
        src = os.path.join(data, walk)
        with open(os.path.join(src, "accelerometer.csv")) as f:
            rows = [l for l in f.read().splitlines() if l.strip()]
        t0 = int(rows[0].split(",")[0])
        first = [r for r in rows if int(r.split(",")[0]) - t0 < 2_000_000_000]
        ex = os.path.join(self.dir, "optimisation", "data", walk)
        write(os.path.join(ex, "accelerometer.csv"), "\n".join(first) + "\n")
        shutil.copy(os.path.join(src, "stepcounter.csv"), ex)
        shutil.copy(os.path.join(OXFORD, "stats.csv"), os.path.join(self.dir, "optimisation"))
        out = os.path.join(self.dir, "out")
        log = io.StringIO()
        s = oxford_import.import_walk(ex, out, log)
        self.assertEqual(log.getvalue(), "")  # no bad row, truth agrees with stats.csv
        self.assertEqual(s["truth_steps"], s["stats_steps"])
        with open(os.path.join(out, "recording.csv")) as f:
            lines = f.read().splitlines()
        data_rows = [l.split(",") for l in lines[lines.index("t_us,kind,v1,v2,v3") + 1:]]
        self.assertEqual(len(data_rows), len(first))
        self.assertEqual({r[1] for r in data_rows}, {"acc"})
        for src_row, row in zip(first, data_rows):
            f = src_row.split(",")
            dt_ns = int(f[0]) - t0
            self.assertLessEqual(abs(int(row[0]) * 1000 - dt_ns), 500)
            self.assertEqual([float(x) for x in row[2:]], [float(x) for x in f[2:]])
        ts = [int(r[0]) for r in data_rows]
        self.assertEqual(ts[0], 0)
        self.assertTrue(all(b > a for a, b in zip(ts, ts[1:])))


class SummaryTest(unittest.TestCase):
    def test_placements_merge_spellings_and_check(self):
        def r(walk, counted, true):
            return {"walk": walk, "position": oxford_import.walk_fields(walk)[3], "counted": counted,
                    "true": true, "error_pct": oxford_eval.error_pct(counted, true)}
        res = [r("S_D_Hard_ArmBand_1", 98, 100), r("S_C_Hard_Armband_1", 104, 100),
               r("P_J_Hard_Armband_2", 100, 100), r("S_D_Hard_Backpocket_2", 110, 100),
               r("P_J_Hard_BackPocket_1", 100, 100)]
        self.assertAlmostEqual(res[0]["error_pct"], 2.0)
        pl, overall = oxford_eval.summarise(res)
        self.assertEqual(sorted(pl), ["armband", "backpocket"])
        self.assertEqual(pl["armband"]["name"], "Armband")
        self.assertEqual(pl["armband"]["n"], 3)
        self.assertAlmostEqual(pl["armband"]["mean"], 2.0)
        self.assertAlmostEqual(pl["armband"]["median"], 2.0)
        self.assertAlmostEqual(pl["backpocket"]["mean"], 5.0)
        self.assertAlmostEqual(pl["backpocket"]["worst"], 10.0)
        self.assertEqual(overall["n"], 5)
        self.assertAlmostEqual(overall["median"], 2.0)
        self.assertAlmostEqual(overall["mean"], 3.2)
        self.assertEqual(oxford_eval.check_targets(res, pl, overall), [])
        res.append(r("P_J_Hard_SwingingArm_1", 80, 100))
        pl, overall = oxford_eval.summarise(res)
        fails = oxford_eval.check_targets(res, pl, overall)
        self.assertEqual(len(fails), 2, fails)  # mean 6 % > 5 %, SwingingArm 20 % > 15 %
        self.assertTrue(any("mean error 6.00" in f for f in fails))
        self.assertTrue(any("SwingingArm" in f for f in fails))
        res.append({"walk": "X_Y_Hard_Purse_1", "position": "Purse", "error_pct": None,
                    "error": "boom"})
        pl, overall = oxford_eval.summarise(res)
        self.assertTrue(any("X_Y_Hard_Purse_1" in f
                            for f in oxford_eval.check_targets(res, pl, overall)))

    def test_final_steps_of_a_track(self):
        d = tempfile.mkdtemp()
        try:
            p = os.path.join(d, "track.csv")
            write(p, "t_us,x,y,z,heading_deg,var_x,cov_xy,var_y,activity,steps,step_len_m,event\n"
                     "0,0,0,0,0,,,,still,0,,start\n5,1,0,0,0,,,,walk,1,0.7,step\n"
                     "9,1,0,0,0,,,,still,1,,end\n")
            self.assertEqual(common.final_steps(p), 1)
            write(p, "t_us,x,y,heading_deg,event,steps\n0,0,0,0,start,0\n7,0,0,0,end,12\n")
            self.assertEqual(common.final_steps(p), 12)  # found by name, any column order
            write(p, "t_us,x,y,heading_deg,event\n0,0,0,0,start\n")
            with self.assertRaises(common.InputError):
                common.final_steps(p)
            write(p, "t_us,steps\n0,0\n7,abc\n")
            with self.assertRaises(common.InputError) as cm:
                common.final_steps(p)
            self.assertIn("track.csv:3: field steps", str(cm.exception))
        finally:
            shutil.rmtree(d)


class OutsideWalkTest(unittest.TestCase):
    def test_steps_counted_before_and_after_the_true_steps(self):
        d = tempfile.mkdtemp()
        try:
            track = os.path.join(d, "track.csv")
            truth = os.path.join(d, "truth_steps.csv")
            write(truth, "t_us,foot\n5000000,1\n6000000,2\n9000000,1\n")
            write(track, "t_us,x,y,heading_deg,steps,event\n0,0,0,0,0,start\n"
                         "2000000,0,0,0,1,step\n3900000,0,0,0,2,step\n4500000,0,0,0,3,step\n"
                         "10500000,0,0,0,4,step\n10000000,0,0,0,4,activity\n"
                         "12000000,0,0,0,5,step\n13000000,0,0,0,5,end\n")
            self.assertEqual(oxford_eval.steps_outside_walking(track, truth), (2, 2))
        finally:
            shutil.rmtree(d)


class EvalPlumbingTest(unittest.TestCase):
    """oxford_eval.py end to end with fake_hips.py, whose step count is one per pulse of
    |acc| above 11 m/s^2 in the synthetic walks made here."""

    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="oxford_eval_test_")
        self.data = os.path.join(self.dir, "oxford")
        walks = os.path.join(self.data, "optimisation", "data")
        for name, pulses, true in (("Pixel_A_Hard_InHand_1", 20, 20),
                                   ("Pixel_A_Hard_BackPocket_1", 20, 25)):
            write(os.path.join(walks, name, "accelerometer.csv"), pulse_walk(pulses))
            write(os.path.join(walks, name, "stepcounter.csv"), steps_csv(true))

    def tearDown(self):
        shutil.rmtree(self.dir)

    def run_eval(self, *args, env=None):
        e = dict(os.environ)
        e.pop("HIPS_BIN", None)
        e.update(env or {})
        return subprocess.run([sys.executable, os.path.join(TOOLS, "oxford_eval.py")] + list(args),
                              capture_output=True, text=True, env=e)

    def test_tables_and_check(self):
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, "--check")
        self.assertEqual(p.returncode, common.EXIT_FAIL, p.stdout + p.stderr)
        rows = {l.split()[0]: l.split() for l in p.stdout.splitlines() if l.startswith("Pixel_")}
        self.assertEqual(rows["Pixel_A_Hard_InHand_1"][1:4], ["20", "20", "0.00"])
        self.assertEqual(rows["Pixel_A_Hard_BackPocket_1"][1:4], ["20", "25", "20.00"])
        summary = {l.split()[0]: l.split() for l in p.stdout.splitlines()
                   if l.startswith(("InHand ", "BackPocket ", "all "))}
        self.assertEqual(summary["all"][1:4], ["2", "10.00", "10.00"])
        self.assertEqual(summary["BackPocket"][1:3], ["1", "20.00"])
        self.assertIn("placement BackPocket: mean error 20.00", p.stdout)
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, "--check", "--walks", "InHand")
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertIn("CHECK PASSED", p.stdout)

    def test_halves_split_by_walk_number(self):
        walks = os.path.join(self.data, "optimisation", "data")
        for n in (2, 3):
            name = "Pixel_A_Hard_InHand_%d" % n
            write(os.path.join(walks, name, "accelerometer.csv"), pulse_walk(10))
            write(os.path.join(walks, name, "stepcounter.csv"), steps_csv(10))

        def walks_of(half):
            p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, "--half", half)
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            return sorted(l.split()[0] for l in p.stdout.splitlines() if l.startswith("Pixel_"))
        self.assertEqual(walks_of("even"), ["Pixel_A_Hard_InHand_2"])
        self.assertEqual(walks_of("odd"), ["Pixel_A_Hard_BackPocket_1", "Pixel_A_Hard_InHand_1",
                                           "Pixel_A_Hard_InHand_3"])
        self.assertEqual(len(walks_of("all")), 4)
        os.makedirs(os.path.join(walks, "Pixel_A_Hard_InHand_x"))
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, "--half", "even")
        self.assertEqual(p.returncode, common.EXIT_INPUT)
        self.assertIn("InHand_x: folder name does not end with a walk number", p.stderr)

    def test_failing_replay_and_skips(self):
        p = self.run_eval("--hips", FAKE_HIPS, "--data", self.data, env={"FAKE_HIPS_FAIL": "1"})
        self.assertEqual(p.returncode, common.EXIT_FAIL)
        self.assertIn("ERROR: hips replay exited with 3", p.stdout)
        absent = os.path.join(self.dir, "none")
        p = self.run_eval("--hips", FAKE_HIPS, "--data", absent)
        self.assertEqual((p.returncode, "SKIP" in p.stdout), (0, True))
        p = self.run_eval("--hips", FAKE_HIPS, "--data", absent, "--check")
        self.assertEqual(p.returncode, common.EXIT_SKIP)
        p = self.run_eval("--data", self.data, "--check")
        self.assertEqual(p.returncode, common.EXIT_SKIP)
        self.assertIn("hips executable not found", p.stdout)


if __name__ == "__main__":
    unittest.main()
