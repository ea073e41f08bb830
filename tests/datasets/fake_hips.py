#!/usr/bin/python3
"""A deliberately simple stand-in for `hips replay`, used only to test the evaluation tools'
plumbing (argument passing, alignment, tables, exit codes) without the real estimator.

It does real, trivial work on the recording, so that the tests can predict its output from the
input they made: the attitude is the identity quaternion after every IMU sample, and a step is
each rising crossing of |acc| above 11 m/s^2 (hysteresis down to 10.5). With FAKE_HIPS_FAIL set
it exits 3 with a one-line reason, as the contract says a failing run does.
"""

import math
import os
import sys


def main(argv):
    if len(argv) < 2 or argv[0] != "replay":
        sys.stderr.write("fake_hips: usage: replay RECORDING [-o TRACK] [--attitude-out FILE]\n")
        return 2
    if os.environ.get("FAKE_HIPS_FAIL"):
        sys.stderr.write("fake_hips: asked to fail\n")
        return 3
    rec = argv[1]
    track = None
    att = None
    skip_before = int(os.environ.get("FAKE_HIPS_ATT_FROM_US", "-1"))
    i = 2
    while i < len(argv):
        if argv[i] == "-o":
            track = argv[i + 1]
            i += 2
        elif argv[i] == "--attitude-out":
            att = argv[i + 1]
            i += 2
        else:
            i += 1
    times = []
    steps = []
    high = False
    last_t = None
    with open(rec) as f:
        for line in f:
            if line.startswith("#") or line.startswith("t_us"):
                continue
            p = line.strip().split(",")
            t = int(p[0])
            last_t = t
            if p[1] in ("acc", "gyr"):
                if not times or times[-1] != t:
                    times.append(t)
            if p[1] == "acc":
                n = math.sqrt(sum(float(x) ** 2 for x in p[2:5]))
                if not high and n > 11.0:
                    high = True
                    steps.append(t)
                elif high and n < 10.5:
                    high = False
    if att:
        with open(att, "w") as out:
            out.write("t_us,qw,qx,qy,qz\n")
            for t in times:
                if t >= skip_before:
                    out.write("%d,1,0,0,0\n" % t)
    rows = ["t_us,x,y,z,heading_deg,var_x,cov_xy,var_y,activity,steps,step_len_m,event"]
    rows.append("%d,0,0,0,0,,,,still,0,,start" % (times[0] if times else 0))
    for k, t in enumerate(steps, start=1):
        rows.append("%d,0,0,0,0,,,,walk,%d,0.7,step" % (t, k))
    rows.append("%d,0,0,0,0,,,,still,%d,,end" % (last_t or 0, len(steps)))
    text = "\n".join(rows) + "\n"
    if track and track != os.devnull:
        with open(track, "w") as out:
            out.write(text)
    elif not track:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
