#!/usr/bin/env python3
"""Instructions per tick of the unit's loop, counted by callgrind (issue 16: a tick <= 15,000).

Runs `hips run --simulate REC --sim-speed 0` (the unit's loop on the register-level simulated
LSM6DSOX/LIS3MDL, its recording, track and tag map) under valgrind's callgrind and prints
DeviceLoop::tick's inclusive instructions per tick: all of it, without the simulated input
(SimFeed::before_tick, which reads the recording and fills the simulated chips' FIFOs) and
without the simulated chips' register reads as well (what the real chips do in silicon).

Usage: tools/bench/unit_tick.py [--build build/release] [--recording R]
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TICK = "hips::device::DeviceLoop::tick()"
SIM_INPUT = "hips::device::sim::SimFeed::before_tick()"
SIM_CHIPS = "hips::drivers::imu::sim::SimRegisterChip::wire_read("


def config(folder, tags):
    return ("[walker]\nstep_k = 0.43944\n[site]\ntags = \"%s\"\ndeclination_deg = 0.0\n"
            "[device]\nunit_id = \"bench\"\nlog_dir = \"%s/log\"\nrealtime = false\n"
            "resume = false\n[imu]\nodr_hz = 104\n[output]\npose_rate_hz = 1.0\nserial = \"\"\n"
            % (tags, folder))


def inclusive(annotated, name):
    """Inclusive count of the function whose name starts with `name` (0 if never called)."""
    for line in annotated.splitlines():
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+\*\s+\S*?:(.*)", line)
        if m and m.group(2).startswith(name):
            return int(m.group(1).replace(",", ""))
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=os.path.join(ROOT, "build/release"))
    ap.add_argument("--recording", default=os.path.join(ROOT, "data/bundled/recording.csv"))
    args = ap.parse_args()
    tags = os.path.join(os.path.dirname(os.path.abspath(args.recording)), "tags.csv")
    with tempfile.TemporaryDirectory() as d:
        cfg = os.path.join(d, "unit.toml")
        with open(cfg, "w") as f:
            f.write(config(d, tags))
        out = os.path.join(d, "cg.out")
        subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=" + out,
                        os.path.join(args.build, "firmware/cli/hips"), "run", "--config", cfg,
                        "--simulate", args.recording, "--sim-speed", "0"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        annotated = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--tree=caller",
                                    out], check=True, capture_output=True, text=True).stdout
    m = re.search(r"DeviceLoop::run\(int const volatile\*\) \(([\d,]+)x\)", annotated)
    if not m:
        sys.exit("unit_tick.py: no DeviceLoop::tick calls in the profile")
    ticks = int(m.group(1).replace(",", ""))
    tick = inclusive(annotated, TICK)
    sim_input = inclusive(annotated, SIM_INPUT)
    sim_chips = inclusive(annotated, SIM_CHIPS)
    print("%s: %d ticks; instructions per tick (callgrind)" % (args.recording, ticks))
    print("| tick | without the simulated input | without it and the simulated chips |")
    print("|---|---|---|")
    print("| %.0f | %.0f | %.0f |" % (tick / ticks, (tick - sim_input) / ticks,
                                      (tick - sim_input - sim_chips) / ticks))
    return 0


if __name__ == "__main__":
    sys.exit(main())
