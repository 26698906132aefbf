#!/usr/bin/env python3
"""bench_register_peers.py - the pairs of bench_register, registered by the
usual OpenCV alternatives, beside libbrk's figures on the same pairs.

    bench_register -n 20 -w DIR          # writes DIR/pairs.tsv and PNGs
    python3 bench/bench_register_peers.py DIR

Methods:
  orb-ransac  ORB features on the map images, brute-force Hamming matching
              with the ratio test, cv2.estimateAffinePartial2D (RANSAC) -
              what ROS m-explore map_merge does.
  ecc         cv2.findTransformECC with MOTION_EUCLIDEAN from the identity
              (a local method: shown for what it does over the full circle).
A registration succeeds as in bench_register: angle error <= 1 degree and
mean displacement of the map's occupied cells <= 2 cells. Times are CPU
seconds of this process (time.process_time), median per registration.
Needs: pip install opencv-python-headless numpy
"""
import csv
import math
import sys
import time

import cv2
cv2.setNumThreads(1)  # one core, as libbrk
import numpy as np

OCCUPIED = 0  # map_saver colours written by brk_grid_write_png


def occupied_cells(img):
    ys, xs = np.nonzero(img == OCCUPIED)
    return np.stack([xs, ys], axis=1).astype(np.float64)


def angle_err(a, b):
    d = math.fmod(a - b, 2 * math.pi)
    if d > math.pi:
        d -= 2 * math.pi
    if d < -math.pi:
        d += 2 * math.pi
    return abs(d) * 180 / math.pi


def mean_cell_err(cells, a, b):
    def apply(p, pts):
        c, s = math.cos(p[0]), math.sin(p[0])
        return np.stack([c * pts[:, 0] - s * pts[:, 1] + p[1],
                         s * pts[:, 0] + c * pts[:, 1] + p[2]], axis=1)
    if len(cells) == 0:
        return float("inf")
    return float(np.mean(np.linalg.norm(apply(a, cells) - apply(b, cells),
                                        axis=1)))


def features_image(img):
    # walls black on white, unknown as free: what feature matching sees best
    out = np.full(img.shape, 255, np.uint8)
    out[img == OCCUPIED] = 0
    return out


def orb_ransac(ref, m):
    orb = cv2.ORB_create(nfeatures=5000)
    k1, d1 = orb.detectAndCompute(features_image(m), None)
    k2, d2 = orb.detectAndCompute(features_image(ref), None)
    if d1 is None or d2 is None or len(k1) < 3 or len(k2) < 3:
        return None
    matcher = cv2.BFMatcher(cv2.NORM_HAMMING)
    good = []
    for pair in matcher.knnMatch(d1, d2, k=2):
        if len(pair) == 2 and pair[0].distance < 0.8 * pair[1].distance:
            good.append(pair[0])
    if len(good) < 3:
        return None
    src = np.float32([k1[g.queryIdx].pt for g in good])
    dst = np.float32([k2[g.trainIdx].pt for g in good])
    a, _ = cv2.estimateAffinePartial2D(src, dst, method=cv2.RANSAC,
                                       ransacReprojThreshold=3.0)
    if a is None:
        return None
    return (math.atan2(a[1, 0], a[0, 0]), float(a[0, 2]), float(a[1, 2]))


def ecc(ref, m):
    # template = map, input = reference: the warp maps map coordinates onto
    # reference coordinates, as libbrk's transform does
    tpl = (m == OCCUPIED).astype(np.float32)
    inp = (ref == OCCUPIED).astype(np.float32)
    tpl = cv2.GaussianBlur(tpl, (0, 0), 2.0)
    inp = cv2.GaussianBlur(inp, (0, 0), 2.0)
    warp = np.eye(2, 3, dtype=np.float32)
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 200, 1e-6)
    try:
        _, warp = cv2.findTransformECC(tpl, inp, warp, cv2.MOTION_EUCLIDEAN,
                                       crit, None, 5)
    except cv2.error:
        return None
    return (math.atan2(warp[1, 0], warp[0, 0]), float(warp[0, 2]),
            float(warp[1, 2]))


def main():
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    d = sys.argv[1]
    rows = list(csv.DictReader(open(d + "/pairs.tsv"), delimiter="\t"))
    methods = [("orb-ransac", orb_ransac), ("ecc", ecc)]
    stats = {name: {} for name in ["libbrk"] + [m[0] for m in methods]}
    refs = {}
    for row in rows:
        ref = refs.get(row["ref_png"])
        if ref is None:
            ref = cv2.imread(row["ref_png"], cv2.IMREAD_GRAYSCALE)
            refs = {row["ref_png"]: ref}
        m = cv2.imread(row["map_png"], cv2.IMREAD_GRAYSCALE)
        truth = (float(row["theta"]), float(row["tx"]), float(row["ty"]))
        cells = occupied_cells(m)
        key = row["map"]
        st = stats["libbrk"].setdefault(key, [0, 0, []])
        st[0] += 1
        st[1] += int(row["brk_ok"])
        st[2].append(float(row["brk_ms"]))
        for name, fn in methods:
            t0 = time.process_time()
            p = fn(ref, m)
            dt = (time.process_time() - t0) * 1e3
            ok = p is not None and angle_err(p[0], truth[0]) <= 1.0 and \
                mean_cell_err(cells, p, truth) <= 2.0
            st = stats[name].setdefault(key, [0, 0, []])
            st[0] += 1
            st[1] += int(ok)
            st[2].append(dt)
        sys.stdout.flush()
    names = list(stats)
    print("%-34s" % "map" + "".join("%22s" % n for n in names))
    print("%-34s" % "" + "".join("%22s" % "success  median" for _ in names))
    keys = list(dict.fromkeys(r["map"] for r in rows))
    total = {n: [0, 0, []] for n in names}
    for k in keys:
        line = "%-34s" % k[:34]
        for n in names:
            c, ok, ts = stats[n][k]
            total[n][0] += c
            total[n][1] += ok
            total[n][2] += ts
            line += "%13.1f%% %6.1fms" % (100.0 * ok / c, float(np.median(ts)))
        print(line)
    line = "%-34s" % ("all (%d pairs)" % len(rows))
    for n in names:
        c, ok, ts = total[n]
        line += "%13.1f%% %6.1fms" % (100.0 * ok / c, float(np.median(ts)))
    print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
