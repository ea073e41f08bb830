#!/usr/bin/python3
"""Mission plots of a HIPS track, in the manner of the design's Figures 6-9.

Figure 1 (PREFIX_map.png/.svg): the estimated path(s) in the world frame (metres, x east,
y north), 1-sigma uncertainty ellipses at intervals (--sigma K draws K-sigma instead), the tags
with their radiation lobes (tags.csv), the true path (truth.csv: t_us,x,y,...), the
checkpoints (checkpoints.csv) with the error of each estimate, and optionally a floor plan.
Figure 2 (PREFIX_time.png/.svg): x and y against time with the tag events (like Figure 8);
with --recording, the activation pattern of each tag (the times it was being read).

The ellipse of covariance P at K sigma has semi-axes K*sqrt(eig(P)): it holds 39 % (K=1),
86 % (K=2) or 99 % (K=3) of a 2-D Gaussian.

Requires Python 3, numpy and matplotlib (Debian: python3-numpy python3-matplotlib).

usage: hips_plot.py TRACK [TRACK ...] [--label NAME ...] [--tags tags.csv] [--truth truth.csv]
         [--checkpoints checkpoints.csv] [--recording rec.csv] [--floorplan IMG
         --floorplan-scale M_PER_PX --floorplan-origin X,Y] [--sigma K] [--ellipse-every S]
         [--title TEXT] [-o PREFIX] [--formats png,svg]
"""
import argparse
import csv
import math
import os
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Ellipse  # noqa: E402

WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)


class InputError(Exception):
    pass


def read_csv(path, required):
    """Rows of a header-driven CSV as dicts; '#' lines are skipped (they carry metadata)."""
    meta = {}
    rows = []
    try:
        with open(path, newline="") as f:
            lines = []
            for line in f:
                if line.startswith("#"):
                    if ":" in line:
                        k, v = line[1:].split(":", 1)
                        meta[k.strip()] = v.strip()
                    continue
                if line.strip():
                    lines.append(line)
    except OSError as e:
        raise InputError("%s: %s" % (path, e.strerror))
    if not lines:
        raise InputError("%s: no header row" % path)
    reader = csv.DictReader(lines)
    missing = [c for c in required if c not in (reader.fieldnames or [])]
    if missing:
        raise InputError("%s:1: header: missing column(s) %s" % (path, ", ".join(missing)))
    for n, row in enumerate(reader, start=2):
        rows.append((n, row))
    return rows, meta


def num(path, line, row, key, default=None):
    v = (row.get(key) or "").strip()
    if v == "":
        if default is not None:
            return default
        raise InputError("%s:%d: field '%s': empty" % (path, line, key))
    try:
        x = float(v)
    except ValueError:
        raise InputError("%s:%d: field '%s': not a number ('%s')" % (path, line, key, v))
    if not math.isfinite(x):
        raise InputError("%s:%d: field '%s': not finite" % (path, line, key))
    return x


def load_track(path):
    rows, _ = read_csv(path, ["t_us", "x", "y"])
    t, x, y, cov, ev = [], [], [], [], []
    bad = 0
    for line, r in rows:
        try:
            ti = num(path, line, r, "t_us")
            xi = num(path, line, r, "x")
            yi = num(path, line, r, "y")
            vx = num(path, line, r, "var_x", float("nan"))
            vy = num(path, line, r, "var_y", float("nan"))
            cxy = num(path, line, r, "cov_xy", 0.0)
        except InputError as e:  # a bad row is reported and skipped, like the C++ reader
            print("warning: %s" % e, file=sys.stderr)
            bad += 1
            continue
        t.append(ti)
        x.append(xi)
        y.append(yi)
        cov.append((vx, cxy, vy))
        ev.append((r.get("event") or "").strip())
    if not t:
        raise InputError("%s: no usable row (%d bad)" % (path, bad))
    return {"t": np.array(t), "x": np.array(x), "y": np.array(y), "cov": np.array(cov),
            "event": ev, "path": path}


def geodetic_to_enu(lat, lon, alt, origin):
    def ecef(la, lo, h):
        la, lo = math.radians(la), math.radians(lo)
        n = WGS84_A / math.sqrt(1 - WGS84_E2 * math.sin(la) ** 2)
        return np.array([(n + h) * math.cos(la) * math.cos(lo), (n + h) * math.cos(la) * math.sin(lo),
                         (n * (1 - WGS84_E2) + h) * math.sin(la)])
    la0, lo0 = math.radians(origin[0]), math.radians(origin[1])
    d = ecef(lat, lon, alt) - ecef(*origin)
    r = np.array([[-math.sin(lo0), math.cos(lo0), 0],
                  [-math.sin(la0) * math.cos(lo0), -math.sin(la0) * math.sin(lo0), math.cos(la0)],
                  [math.cos(la0) * math.cos(lo0), math.cos(la0) * math.sin(lo0), math.sin(la0)]])
    return r @ d


def load_tags(path):
    """tags.csv (docs/formats.md section 2), local x,y or geographic lat_deg,lon_deg with # origin."""
    rows, meta = read_csv(path, ["epc", "range_m"])
    tags = []
    for line, r in rows:
        if (r.get("x") or "").strip() != "":
            x, y = num(path, line, r, "x"), num(path, line, r, "y")
        elif (r.get("lat_deg") or "").strip() != "":
            if "origin" not in meta:
                raise InputError("%s:%d: lat_deg/lon_deg need a '# origin:' line" % (path, line))
            origin = [float(v) for v in meta["origin"].split(",")]
            e = geodetic_to_enu(num(path, line, r, "lat_deg"), num(path, line, r, "lon_deg"),
                                num(path, line, r, "alt_m", 0.0), origin)
            x, y = e[0], e[1]
        else:
            raise InputError("%s:%d: neither x,y nor lat_deg,lon_deg" % (path, line))
        rng = num(path, line, r, "range_m")
        facing = (r.get("facing_deg") or "").strip()
        if facing == "":  # omnidirectional: a disc of radius r at the tag
            cx, cy, rad = x, y, rng
        else:  # a disc of radius r/2 whose centre is r/2 in front of the tag
            # facing_deg is read like heading: degrees CCW from world +x
            f = math.radians(num(path, line, r, "facing_deg"))
            cx, cy, rad = x + 0.5 * rng * math.cos(f), y + 0.5 * rng * math.sin(f), 0.5 * rng
        tags.append({"epc": r["epc"].strip().upper(), "x": x, "y": y, "lobe": (cx, cy, rad)})
    return tags


def load_xy(path, required_extra=()):
    rows, _ = read_csv(path, ["t_us", "x", "y"] + list(required_extra))
    out = []
    for line, r in rows:
        item = {"t": num(path, line, r, "t_us"), "x": num(path, line, r, "x"),
                "y": num(path, line, r, "y")}
        if "name" in r:
            item["name"] = (r.get("name") or "").strip()
        out.append(item)
    return out


def load_tag_reads(path):
    """t_us and EPC of each `tag` row of a recording (docs/formats.md section 1)."""
    reads = []
    try:
        with open(path) as f:
            for n, line in enumerate(f, start=1):
                p = line.strip().split(",")
                if len(p) >= 3 and p[1] == "tag":
                    try:
                        reads.append((float(p[0]), p[2].strip().upper()))
                    except ValueError:
                        print("warning: %s:%d: bad t_us" % (path, n), file=sys.stderr)
    except OSError as e:
        raise InputError("%s: %s" % (path, e.strerror))
    return reads


def position_at(track, t_us):
    """The track's last position at or before t_us (docs/formats.md section 4), or None."""
    i = np.searchsorted(track["t"], t_us, side="right") - 1
    if i < 0:
        return None
    return track["x"][i], track["y"][i]


def checkpoint_errors(track, cps):
    out = []
    for cp in cps:
        p = position_at(track, cp["t"])
        out.append(None if p is None else math.hypot(p[0] - cp["x"], p[1] - cp["y"]))
    return out


def ellipse_indices(track, every_s):
    idx, last = [], None
    for i, t in enumerate(track["t"]):
        vx, _, vy = track["cov"][i]
        if not (math.isfinite(vx) and math.isfinite(vy)):
            continue
        if last is None or (t - last) >= every_s * 1e6:
            idx.append(i)
            last = t
    return idx


def sigma_ellipse(cov, k):
    vx, cxy, vy = cov
    p = np.array([[vx, cxy], [cxy, vy]])
    w, v = np.linalg.eigh(p)
    w = np.clip(w, 0.0, None)
    ang = math.degrees(math.atan2(v[1, 1], v[0, 1]))
    return 2 * k * math.sqrt(w[1]), 2 * k * math.sqrt(w[0]), ang


COLORS = ["tab:blue", "tab:orange", "tab:purple", "tab:brown", "tab:cyan"]


def plot_map(tracks, labels, args, tags, truth, cps, out_prefix, formats):
    # Size the figure to the data (equal axes): a long corridor gets a wide, short figure
    # instead of a square one that is mostly empty.
    xs = np.concatenate([t["x"] for t in tracks] + [np.array([p["x"] for p in truth + cps] or [0.0])])
    ys = np.concatenate([t["y"] for t in tracks] + [np.array([p["y"] for p in truth + cps] or [0.0])])
    span_x = max(float(np.ptp(xs)), 1.0)
    span_y = max(float(np.ptp(ys)), 1.0)
    fig, ax = plt.subplots(figsize=(13, min(max(10 * span_y / span_x + 1.5, 5.0), 11.0)))
    if args.floorplan:
        img = plt.imread(args.floorplan)
        h, w = img.shape[0], img.shape[1]
        ox, oy = args.floorplan_origin
        s = args.floorplan_scale
        # origin = world position of the image's lower-left corner; row 0 is the top edge
        ax.imshow(img, extent=[ox, ox + w * s, oy, oy + h * s], origin="upper", alpha=0.5,
                  cmap="gray", zorder=0)
    if tags:
        for i, tg in enumerate(tags):
            cx, cy, rad = tg["lobe"]
            ax.add_patch(Circle((cx, cy), rad, fill=False, ls="--", lw=1.0, color="k",
                                label="tag lobe" if i == 0 else None, zorder=2))
            ax.plot(cx, cy, ".", color="tab:blue", ms=5, zorder=3)
        ax.plot([t["x"] for t in tags], [t["y"] for t in tags], "s", color="tab:red", ms=8,
                label="tag", zorder=4)
        for tg in tags:
            ax.annotate(tg["epc"][-4:], (tg["x"], tg["y"]), xytext=(4, 4), textcoords="offset points",
                        fontsize=8, color="tab:red")
    if truth:
        ax.plot([p["x"] for p in truth], [p["y"] for p in truth], "--", color="0.35", lw=1.5,
                label="true path", zorder=5)
    for ti, (tr, lab) in enumerate(zip(tracks, labels)):
        col = COLORS[ti % len(COLORS)]
        ax.plot(tr["x"], tr["y"], "-", color=col, lw=2.0, label=lab, zorder=6)
        tag_i = [i for i, e in enumerate(tr["event"]) if e == "tag"]
        if tag_i:
            ax.plot(tr["x"][tag_i], tr["y"][tag_i], "^", color=col, mec="k", ms=7,
                    label="RFID correction" if ti == 0 else None, zorder=7)
        for n, i in enumerate(ellipse_indices(tr, args.ellipse_every)):
            wd, ht, ang = sigma_ellipse(tr["cov"][i], args.sigma)
            ax.add_patch(Ellipse((tr["x"][i], tr["y"][i]), wd, ht, angle=ang, fill=False, color=col,
                                 lw=1.0, alpha=0.8, zorder=6,
                                 label=("%g-sigma ellipse" % args.sigma) if (n == 0 and ti == 0) else None))
        ax.plot(tr["x"][0], tr["y"][0], "o", color=col, mec="k", ms=8, zorder=8,
                label="start" if ti == 0 else None)
        ax.plot(tr["x"][-1], tr["y"][-1], "X", color=col, mec="k", ms=9, zorder=8,
                label="end" if ti == 0 else None)
    if cps:
        ax.plot([c["x"] for c in cps], [c["y"] for c in cps], "*", color="tab:green", mec="k",
                ms=14, label="checkpoint", zorder=9)
        tr = tracks[0]
        for c, err in zip(cps, checkpoint_errors(tr, cps)):
            txt = c.get("name", "")
            if err is not None:
                p = position_at(tr, c["t"])
                ax.plot([p[0], c["x"]], [p[1], c["y"]], ":", color="tab:green", lw=1.2, zorder=8)
                txt += " %.2f m" % err
            ax.annotate(txt, (c["x"], c["y"]), xytext=(6, -12), textcoords="offset points",
                        fontsize=9, color="darkgreen")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x east [m]")
    ax.set_ylabel("y north [m]")
    ax.grid(True, alpha=0.4)
    ax.set_title(args.title or "HIPS estimated path: %s" % os.path.basename(tracks[0]["path"]))
    # outside the axes: a legend must never hide a tag or a checkpoint
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9, framealpha=0.85)
    fig.tight_layout()
    return save(fig, out_prefix + "_map", formats)


def plot_time(tracks, labels, args, truth, reads, out_prefix, formats):
    t0 = tracks[0]["t"][0]
    epcs = sorted({e for _, e in reads}) if reads else []
    n_rows = 3 if epcs else 2
    fig, axes = plt.subplots(n_rows, 1, figsize=(11, 3.0 * n_rows), sharex=True,
                             gridspec_kw={"height_ratios": [3, 3, 1.2 + 0.3 * len(epcs)][:n_rows]})
    for k, (ax, key) in enumerate(zip(axes[:2], ["x", "y"])):
        if truth:
            ax.plot([(p["t"] - t0) * 1e-6 for p in truth], [p[key] for p in truth], "--", color="0.35",
                    lw=1.5, label="true")
        for ti, (tr, lab) in enumerate(zip(tracks, labels)):
            col = COLORS[ti % len(COLORS)]
            ts = (tr["t"] - t0) * 1e-6
            ax.plot(ts, tr[key], "-", color=col, lw=1.8, label=lab)
            for j, i in enumerate([i for i, e in enumerate(tr["event"]) if e == "tag"]):
                ax.axvline(ts[i], color="tab:red", lw=0.8, alpha=0.6,
                           label="RFID correction" if (j == 0 and ti == 0) else None)
        ax.set_ylabel("%s %s [m]" % (key, "east" if key == "x" else "north"))
        ax.grid(True, alpha=0.4)
        if k == 0:
            ax.legend(loc="best", fontsize=9)
    if epcs:
        ax = axes[2]
        for row, epc in enumerate(epcs):
            ts = sorted((t - t0) * 1e-6 for t, e in reads if e == epc)
            # a tag counts as active from a read until 0.5 s after it (reads come at ~5 Hz)
            spans, start, end = [], None, None
            for t in ts:
                if start is None or t > end:
                    if start is not None:
                        spans.append((start, end - start))
                    start = t
                end = t + 0.5
            if start is not None:
                spans.append((start, end - start))
            ax.broken_barh(spans, (row - 0.35, 0.7), color="tab:red")
        ax.set_yticks(range(len(epcs)))
        ax.set_yticklabels([e[-6:] for e in epcs], fontsize=8)
        ax.set_ylabel("tag read")
        ax.grid(True, axis="x", alpha=0.4)
    axes[-1].set_xlabel("time since start [s]")
    axes[0].set_title(args.title or "Position against time, with tag events")
    fig.tight_layout()
    return save(fig, out_prefix + "_time", formats)


def save(fig, base, formats):
    paths = []
    for f in formats:
        p = "%s.%s" % (base, f)
        fig.savefig(p, dpi=200 if f == "png" else None)
        paths.append(p)
    plt.close(fig)
    return paths


def parse_xy(text):
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError("expected X,Y in metres, got '%s'" % text)
    return x, y


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("tracks", nargs="+", metavar="TRACK", help="track.csv (docs/formats.md section 3)")
    ap.add_argument("--label", action="append", help="legend name of each TRACK, in order")
    ap.add_argument("--tags", help="tags.csv")
    ap.add_argument("--truth", help="truth.csv with t_us,x,y")
    ap.add_argument("--checkpoints", help="checkpoints.csv with name,t_us,x,y")
    ap.add_argument("--recording", help="recording whose tag reads give the activation pattern")
    ap.add_argument("--floorplan", help="floor-plan image (PNG)")
    ap.add_argument("--floorplan-scale", type=float, help="metres per image pixel")
    ap.add_argument("--floorplan-origin", type=parse_xy, default=(0.0, 0.0),
                    help="world X,Y (m) of the image's lower-left corner")
    ap.add_argument("--sigma", type=float, default=1.0, help="ellipse size in sigmas (default 1)")
    ap.add_argument("--ellipse-every", type=float, default=5.0, help="seconds between ellipses")
    ap.add_argument("--title")
    ap.add_argument("-o", "--output", default="mission", help="output prefix (default mission)")
    ap.add_argument("--formats", default="png,svg")
    args = ap.parse_args(argv)
    if args.floorplan and not args.floorplan_scale:
        ap.error("--floorplan needs --floorplan-scale")
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    plt.rcParams.update({"font.size": 11, "axes.titlesize": 13, "axes.labelsize": 12})
    try:
        tracks = [load_track(p) for p in args.tracks]
        labels = list(args.label or [])
        labels += ["HIPS estimate" if len(tracks) == 1 else os.path.basename(t["path"])
                   for t in tracks[len(labels):]]
        tags = load_tags(args.tags) if args.tags else []
        truth = load_xy(args.truth) if args.truth else []
        cps = load_xy(args.checkpoints, ["name"]) if args.checkpoints else []
        reads = load_tag_reads(args.recording) if args.recording else []
    except InputError as e:
        print("error: %s" % e, file=sys.stderr)
        return 1
    out = plot_map(tracks, labels, args, tags, truth, cps, args.output, formats)
    out += plot_time(tracks, labels, args, truth, reads, args.output, formats)
    for tr, lab in zip(tracks, labels):
        for c, err in zip(cps, checkpoint_errors(tr, cps)):
            print("%s\t%s\t%s" % (lab, c.get("name", ""), "-" if err is None else "%.2f" % err))
    for p in out:
        print("wrote %s" % p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
