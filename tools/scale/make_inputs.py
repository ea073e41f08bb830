#!/usr/bin/env python3
"""Large inputs for the scale figures of docs/faults.md section 7 (issue 14).

  make_inputs.py track ROWS OUT.csv   a track (docs/formats.md section 3) of ROWS rows, 100 Hz, a walk
                                      whose 2x2 covariance changes every row (axis ratio 0..1,
                                      any orientation), so that every row costs a circular sigma
  make_inputs.py tags COUNT OUT.csv   a tag map (docs/formats.md section 2) of COUNT tags with 24-digit
                                      EPCs in random order, positions inside the site frame

Deterministic (fixed seed): the same arguments give the same file.
"""
import math
import random
import sys


def write_track(rows, path):
    rnd = random.Random(14)
    x = y = 0.0
    heading = 0.0
    steps = 0
    with open(path, "w", buffering=1 << 20) as f:
        f.write("t_us,x,y,z,heading_deg,var_x,cov_xy,var_y,activity,steps,step_len_m,event\n")
        for i in range(rows):
            heading = (heading + rnd.uniform(-5.0, 5.0) + 180.0) % 360.0 - 180.0
            step = rnd.uniform(0.5, 0.8)
            x = max(-9e4, min(9e4, x + step * math.cos(math.radians(heading))))
            y = max(-9e4, min(9e4, y + step * math.sin(math.radians(heading))))
            steps += 1
            major = rnd.uniform(0.05, 30.0)
            minor = major * rnd.random()
            a = rnd.uniform(0.0, math.pi)
            c, s = math.cos(a), math.sin(a)
            vx = major * major * c * c + minor * minor * s * s
            vy = major * major * s * s + minor * minor * c * c
            vxy = (major * major - minor * minor) * c * s
            f.write(f"{1000000 + 10000 * i},{x:.3f},{y:.3f},0.000,{heading:.2f},{vx:.5f},{vxy:.5f},"
                    f"{vy:.5f},walk,{steps},{step:.3f},step\n")


def write_tags(count, path):
    rnd = random.Random(16)
    order = list(range(count))
    rnd.shuffle(order)
    with open(path, "w", buffering=1 << 20) as f:
        f.write("epc,x,y,z,facing_deg,range_m,accuracy_m\n")
        for k in order:
            f.write(f"E2{k:022X},{rnd.uniform(-9e4, 9e4):.3f},{rnd.uniform(-9e4, 9e4):.3f},"
                    f"{rnd.uniform(0, 30):.3f},{rnd.choice(['', '90', '-45'])},2.5,\n")


def main():
    if len(sys.argv) != 4 or sys.argv[1] not in ("track", "tags"):
        sys.exit(__doc__)
    n = int(sys.argv[2])
    (write_track if sys.argv[1] == "track" else write_tags)(n, sys.argv[3])


if __name__ == "__main__":
    main()
