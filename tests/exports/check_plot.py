"""Smoke test of tools/plot/hips_plot.py on a small synthetic mission: every input kind given,
non-empty PNG and SVG written, checkpoint errors as the track format defines them.
Run through run_with_python.sh, which skips when matplotlib is absent."""
import math
import os
import subprocess
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    script, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    track = os.path.join(out, "track.csv")
    truth = os.path.join(out, "truth.csv")
    rows, truth_rows = [], []
    t, x, y, var = 0, 0.0, 0.0, 0.01
    rows.append((t, x, y, 0.0, var, "start"))
    for side, (dx, dy, h) in enumerate([(1, 0, 0), (0, 1, 90), (-1, 0, 180), (0, -1, -90)]):
        for _ in range(20):
            t += 700_000
            x += 0.7 * dx + 0.01  # a small drift to the east
            y += 0.7 * dy
            var += 0.005
            rows.append((t, x, y, h, var, "step"))
            truth_rows.append((t, x - 0.01 * len(rows), y))
        if side == 1:
            t += 100_000
            x, y, var = 14.0, 14.0, 0.06
            rows.append((t, x, y, h, var, "tag"))
    rows.append((t + 500_000, x, y, -90, var, "end"))
    with open(track, "w") as f:
        f.write("t_us,x,y,heading_deg,var_x,cov_xy,var_y,activity,steps,event\n")
        for i, (ti, xi, yi, hi, vi, ev) in enumerate(rows):
            f.write("%d,%.3f,%.3f,%.1f,%.4f,%.4f,%.4f,walk,%d,%s\n"
                    % (ti, xi, yi, hi, vi, 0.3 * vi, 1.5 * vi, i, ev))
        f.write("oops,1,2,3,4,5,6,walk,7,step\n")  # a damaged row: warned about and skipped
    with open(truth, "w") as f:
        f.write("t_us,x,y\n")
        for ti, xi, yi in truth_rows:
            f.write("%d,%.3f,%.3f\n" % (ti, xi, yi))
    with open(os.path.join(out, "tags.csv"), "w") as f:
        f.write("epc,x,y,z,facing_deg,range_m,accuracy_m\n")
        f.write("E200000000C0000000000001,14.0,14.0,1.0,225,2.5,\n")
        f.write("E200000000C0000000000002,0.0,14.0,1.0,,2.5,0.5\n")
    cps = [("cp1", rows[10][0], 7.0, 0.0), ("cp2", rows[30][0], 14.0, 7.0)]
    with open(os.path.join(out, "checkpoints.csv"), "w") as f:
        f.write("name,t_us,x,y\n")
        for c in cps:
            f.write("%s,%d,%.2f,%.2f\n" % c)
    with open(os.path.join(out, "rec.csv"), "w") as f:
        f.write("# hips-recording 1\nt_us,kind,v1,v2,v3\n")
        for k in range(10):
            f.write("%d,tag,E200000000C0000000000001,-50,1\n" % (rows[40][0] - 1_000_000 + 200_000 * k))
    plan = os.path.join(out, "plan.png")
    img = np.ones((100, 120))
    img[10:12, :] = 0
    img[88:90, :] = 0
    plt.imsave(plan, img, cmap="gray")

    prefix = os.path.join(out, "mission")
    res = subprocess.run([sys.executable, script, track, "--tags", os.path.join(out, "tags.csv"),
                          "--truth", truth, "--checkpoints", os.path.join(out, "checkpoints.csv"),
                          "--recording", os.path.join(out, "rec.csv"), "--floorplan", plan,
                          "--floorplan-scale", "0.15", "--floorplan-origin=-1,-1", "-o", prefix],
                         capture_output=True, text=True)
    print(res.stdout)
    print(res.stderr, file=sys.stderr)
    assert res.returncode == 0, res.returncode
    assert "track.csv:" in res.stderr and "'t_us'" in res.stderr, "bad row not reported"
    for base in ("mission_map", "mission_time"):
        png = os.path.join(out, base + ".png")
        svg = os.path.join(out, base + ".svg")
        with open(png, "rb") as f:
            head = f.read(8)
        assert head == b"\x89PNG\r\n\x1a\n", head
        assert os.path.getsize(png) > 20_000, os.path.getsize(png)
        with open(svg) as f:
            assert "<svg" in f.read(2000)
    # checkpoint errors: last track position at or before t_us
    for name, tcp, cx, cy in cps:
        last = [r for r in rows if r[0] <= tcp][-1]
        want = "%.2f" % math.hypot(last[1] - cx, last[2] - cy)
        assert ("\t%s\t%s" % (name, want)) in res.stdout, (name, want, res.stdout)
    # a bad input is a clear error with exit status 1
    bad = subprocess.run([sys.executable, script, os.path.join(out, "nope.csv"), "-o", prefix],
                         capture_output=True, text=True)
    assert bad.returncode == 1 and "nope.csv" in bad.stderr, bad.stderr
    print("plot smoke: OK")


if __name__ == "__main__":
    main()
