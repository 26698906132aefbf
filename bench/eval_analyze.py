#!/usr/bin/env python3
"""eval_analyze.py - accuracy of `brk analyze` on broken maps with ground truth.

For every permissively licensed map of ../shared/maps (see maps/SOURCES.md:
MIT, MIT-0, BSD, Apache-2.0, CC-BY; never the GPL ones), every number of
bumps and every seed, it makes a broken map with `brk perturb`, runs
`brk analyze --json` on it and compares the result with truth.json and
labels.png:

  exact    the n_BN found equals the true n_BN
  cells    per-cell label accuracy: the found partitions are matched to the
           true ones (greedily by overlap, largest first); the share of the
           truly labelled occupied cells (not the unassigned ones) whose found
           partition is matched to their true partition. Needs the analysis
           to write its labels image (brk analyze --labels FILE).
  rot      largest rotation error, degrees, over the matched partitions,
           from the absolute transforms (map -> reference) of both sides
  time     wall-clock seconds of brk analyze

--sizes adds a table of the true partitions by size: how many of them were
found, a true partition counting as found when the matching above pairs it
with a found partition whose rotation is within 5 degrees of its own. A
partition whose rotation is within 3 degrees of another true partition's
is counted apart ("near"): under the mask's distance tolerance two such
pieces can be one rigid piece to the analysis.

The summary counts n_BN exact also for the cases whose true partitions
are all at least 3 % of the occupied cells (the paper's smallest) and all
more than 5 cells apart (for each true partition and each other, the
largest distance between where the two transforms put a cell of the
first: `apart` in the JSON rows is the smallest such), and apart for
the cases with a smaller partition and for those with a closer pair, which
are at the edge of what can be counted (bench/README.md).

Standard library only. Usage:

  bench/eval_analyze.py [--brk build/brk] [--maps ../shared/maps]
                        [--bumps 0,1,2,3,4,5] [--seeds 1,2,3] [--all]
                        [--work DIR] [-P name=value ...] [--truth-as-result]
                        [--sizes] [--json FILE]

Seeds and bumps are lists of numbers and ranges: --seeds 1-30,41.

--all adds the large maps; -P passes parameters to both commands;
--truth-as-result scores the truth against itself (checks this script).
"""
import argparse
import json
import math
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

# Permissive maps (SOURCES.md), small ones first; the large ones with --all.
MAPS = [
    ("tb3-world", "map.yaml", "Apache-2.0"),
    ("aws-bookstore", "map.yaml", "MIT-0"),
    ("aws-small-house", "map.yaml", "MIT-0"),
    ("nav2-depot", "depot.yaml", "Apache-2.0"),
    ("willow-2010-turtlebot", "willow-2010-02-18-0.10.yaml", "BSD"),
    ("intel-gondsm", "intel.pgm", "CC-BY-1.0"),
]
LARGE_MAPS = [
    ("willow-full-stage", "willow-full.pgm", "BSD"),
    ("upenn-levine-lobby", "levinelobby.yaml", "MIT"),
    ("aces-gondsm", "aces.pgm", "CC-BY-1.0"),
    ("mit-stata-basement", "basement_fixed.map.yaml", "MIT"),
    ("csail-gondsm", "csail.pgm", "CC-BY-1.0"),
    ("nav2-warehouse", "warehouse.yaml", "Apache-2.0"),
    ("aws-small-warehouse", "map.yaml", "MIT-0"),
]


def read_png(path):
    """(width, height, rows of ints) of a non-interlaced grey PNG, 8/16 bit."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        raise ValueError(path + ": not a PNG")
    pos, idat, hdr = 8, [], None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            hdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        elif kind == b"IEND":
            break
    w, h, depth, ctype, _, _, interlace = hdr
    if ctype != 0 or interlace or depth not in (8, 16):
        raise ValueError(path + ": only non-interlaced 8/16-bit grey PNG")
    bpp = depth // 8
    raw = zlib.decompress(b"".join(idat))
    stride = w * bpp
    prev = bytearray(stride)
    rows, off = [], 0
    for _ in range(h):
        ft = raw[off]
        line = bytearray(raw[off + 1:off + 1 + stride])
        off += 1 + stride
        for i in (range(stride) if ft else ()):
            a = line[i - bpp] if i >= bpp else 0
            b = prev[i]
            c = prev[i - bpp] if i >= bpp else 0
            if ft == 1:
                line[i] = (line[i] + a) & 255
            elif ft == 2:
                line[i] = (line[i] + b) & 255
            elif ft == 3:
                line[i] = (line[i] + ((a + b) >> 1)) & 255
            elif ft == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pr = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pr) & 255
        prev = line
        if bpp == 2:
            rows.append(list(struct.unpack(">%dH" % w, bytes(line))))
        else:
            rows.append(list(line))
    return w, h, rows


def wrap_deg(a):
    a = math.fmod(a, 360.0)
    if a > 180.0:
        a -= 360.0
    elif a <= -180.0:
        a += 360.0
    return a


def score_labels(truth_rows, found_rows, n_truth, n_found):
    """Greedy matching by overlap; returns (accuracy, {truth k: found k})."""
    overlap = {}
    total = 0
    for tr, fr in zip(truth_rows, found_rows):
        for t, f in zip(tr, fr):
            if t == 0 or t == 65535:
                continue
            total += 1
            if f == 0 or f == 65535:
                continue
            overlap[(t, f)] = overlap.get((t, f), 0) + 1
    match, used_t, used_f, good = {}, set(), set(), 0
    for (t, f), n in sorted(overlap.items(), key=lambda kv: (-kv[1], kv[0])):
        if t in used_t or f in used_f:
            continue
        match[t] = f
        used_t.add(t)
        used_f.add(f)
        good += n
    return (good / total if total else float("nan")), match


def numbers(text):
    """[1, 2, 3, 7] from "1-3,7"."""
    out = []
    for part in text.split(","):
        if not part:
            continue
        lo, _, hi = part.partition("-")
        out += list(range(int(lo), int(hi or lo) + 1))
    return out


FOUND_DEG = 5.0  # a matched partition this close in rotation is found
NEAR_DEG = 3.0   # true partitions this close in rotation are "near"
PAPER_SMALLEST = 0.03  # the paper's smallest partition (its Table 1)
APART_CELLS = 5.0  # a closer pair of true partitions is at the edge of
                   # what the analysis tells apart (bench_near_turns)
SIZE_BINS = [(0, 100), (100, 200), (200, 400), (400, 800), (800, None)]
SHARE_BINS = [(0.0, 0.03), (0.03, 0.05), (0.05, 0.10), (0.10, None)]


def closest_pair(rows, parts):
    """How close the closest pair of true partitions lies: for each true
    partition and each other, the largest distance (cells) between where
    the two absolute transforms put an occupied cell of the first; the
    smallest of those. None for fewer than two partitions."""
    tf = []
    for q in parts:
        th = math.radians(q["absolute"]["theta_deg"])
        tf.append((math.cos(th), math.sin(th), q["absolute"]["tx"],
                   q["absolute"]["ty"]))
    n = len(tf)
    if n < 2:
        return None
    far = [[0.0] * n for _ in range(n)]
    for y, r in enumerate(rows):
        for x, v in enumerate(r):
            if v == 0 or v > n:
                continue
            k = v - 1
            ck, sk, xk, yk = tf[k]
            for j, (cj, sj, xj, yj) in enumerate(tf):
                if j == k:
                    continue
                dx = (ck - cj) * x - (sk - sj) * y + xk - xj
                dy = (sk - sj) * x + (ck - cj) * y + yk - yj
                d = math.hypot(dx, dy)
                if d > far[k][j]:
                    far[k][j] = d
    return min(far[i][j] for i in range(n) for j in range(n) if i != j)


def size_table(parts):
    """Prints found/total of the true partitions by cells and by share."""
    def line(label, sel):
        far = [p for p in sel if not p["near"]]
        near = [p for p in sel if p["near"]]
        print("%-14s %5d/%-5d %6s   %5d/%-5d" % (
            label, sum(p["found"] for p in far), len(far),
            "%.0f%%" % (100.0 * sum(p["found"] for p in far) / len(far))
            if far else "-",
            sum(p["found"] for p in near), len(near)))
    print("true partitions found (rotation within %g deg of the truth); "
          "near: within %g deg of another true partition" %
          (FOUND_DEG, NEAR_DEG))
    print("%-14s %11s %6s   %11s" % ("cells", "found", "", "near"))
    for lo, hi in SIZE_BINS:
        line("%d-%s" % (lo, hi - 1 if hi else ""),
             [p for p in parts if p["cells"] >= lo and
              (hi is None or p["cells"] < hi)])
    print("%-14s %11s %6s   %11s" % ("share", "found", "", "near"))
    for lo, hi in SHARE_BINS:
        line("%g-%s%%" % (100 * lo, "%g" % (100 * hi) if hi else ""),
             [p for p in parts if p["share"] >= lo and
              (hi is None or p["share"] < hi)])


def run(cmd, **kw):
    t0 = time.monotonic()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True, **kw)
    return p, time.monotonic() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--brk", default=os.environ.get("BRK", "build/brk"))
    ap.add_argument("--maps", default=os.environ.get("BRK_SHARED_MAPS",
                                                     "../shared/maps"))
    ap.add_argument("--bumps", default="0,1,2,3,4,5")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--all", action="store_true")
    ap.add_argument("--only", default="", help="comma-separated map names")
    ap.add_argument("--work", default="")
    ap.add_argument("-P", action="append", default=[], dest="params")
    ap.add_argument("--truth-as-result", action="store_true")
    ap.add_argument("--json", default="", help="also write the rows here")
    ap.add_argument("--sizes", action="store_true",
                    help="table of the true partitions found, by size")
    a = ap.parse_args()

    maps = MAPS + (LARGE_MAPS if a.all else [])
    if a.only:
        names = set(a.only.split(","))
        maps = [m for m in MAPS + LARGE_MAPS if m[0] in names]
    bumps = numbers(a.bumps)
    seeds = numbers(a.seeds)
    if not os.path.exists(os.path.join(a.maps, "SOURCES.md")):
        print("eval_analyze: no maps at %s (set --maps)" % a.maps,
              file=sys.stderr)
        return 1
    work = a.work or tempfile.mkdtemp(prefix="brk-eval-")
    try:
        os.makedirs(work, exist_ok=True)
    except OSError as e:
        print("eval_analyze: --work %s: %s" % (work, e.strerror),
              file=sys.stderr)
        return 1
    pargs = []
    for p in a.params:
        pargs += ["-P", p]

    # Does brk analyze exist, and can it write labels?
    analyze_ok, labels_opt = False, None
    if not a.truth_as_result:
        p, _ = run([a.brk, "analyze", "-h"])
        analyze_ok = p.returncode == 0
        if analyze_ok and "--labels" in p.stdout:
            labels_opt = "--labels"
        if not analyze_ok:
            print("eval_analyze: `brk analyze` is not available (%s); "
                  "printing the truth only" % (p.stderr.strip() or
                                               p.returncode),
                  file=sys.stderr)

    rows, parts = [], []
    head = ("%-22s %5s %4s %8s %6s %6s %5s %7s %8s %7s" %
            ("map", "bumps", "seed", "true_nbn", "found", "exact", "cells",
             "rot_deg", "analyze_s", "gen_s"))
    print(head)
    print("-" * len(head))
    for name, fname, lic in maps:
        env = os.path.join(a.maps, name, fname)
        if not os.path.exists(env):
            print("%-22s missing %s" % (name, env), file=sys.stderr)
            continue
        for k in bumps:
            for s in seeds:
                out = os.path.join(work, "%s-b%d-s%d" % (name, k, s))
                p, tgen = run([a.brk, "perturb", "-q", "--bumps", str(k),
                               "-s", str(s)] + pargs + [env, out])
                if p.returncode != 0:
                    print("%-22s %5d %4d perturb failed: %s" %
                          (name, k, s, p.stderr.strip()))
                    continue
                truth = json.load(open(os.path.join(out, "truth.json")))
                row = {"map": name, "licence": lic, "bumps": k, "seed": s,
                       "true_n_bn": truth["n_bn"], "found_n_bn": None,
                       "exact": None, "cell_accuracy": None,
                       "rot_err_deg": None, "analyze_s": None,
                       "perturb_s": tgen,
                       "occupied": truth["occupied_cells"],
                       "smallest": min([q["fraction"]
                                        for q in truth["partitions"]] +
                                       [1.0]),
                       "apart": None}
                tl = os.path.join(out, "labels.png")
                trows = read_png(tl)[2] if os.path.exists(tl) else None
                if trows is not None:
                    row["apart"] = closest_pair(trows, truth["partitions"])
                found, flabels = None, None
                if a.truth_as_result:
                    found = truth
                    flabels = os.path.join(out, "labels.png")
                    row["analyze_s"] = 0.0
                elif analyze_ok:
                    cmd = [a.brk, "analyze", "--json", "-", "-s", str(s)] + pargs
                    if labels_opt:
                        flabels = os.path.join(out, "found.png")
                        cmd += [labels_opt, flabels]
                    cmd += [os.path.join(out, "ref.yaml"),
                            os.path.join(out, "map.yaml")]
                    p, tan = run(cmd)
                    row["analyze_s"] = tan
                    if p.returncode == 0:
                        try:
                            found = json.loads(p.stdout)
                        except ValueError:
                            found = None
                    if found is None:
                        row["error"] = p.stderr.strip()[:200]
                if found is not None:
                    row["found_n_bn"] = found["n_bn"]
                    row["exact"] = found["n_bn"] == truth["n_bn"]
                    match = None
                    if trows is not None and flabels and \
                            os.path.exists(flabels):
                        tr = trows
                        _, _, fr = read_png(flabels)
                        if len(tr) == len(fr) and len(tr[0]) == len(fr[0]):
                            acc, match = score_labels(
                                tr, fr, len(truth["partitions"]),
                                len(found["partitions"]))
                            row["cell_accuracy"] = acc
                    if match is None:  # by order: both are largest first
                        match = {i + 1: i + 1 for i in range(
                            min(len(truth["partitions"]),
                                len(found["partitions"])))}
                    errs = {}
                    for t, f in match.items():
                        tp = truth["partitions"][t - 1]["absolute"]
                        fp = found["partitions"][f - 1]["absolute"]
                        errs[t] = abs(wrap_deg(fp["theta_deg"] -
                                               tp["theta_deg"]))
                    row["rot_err_deg"] = (max(errs.values()) if errs
                                          else None)
                    tps = truth["partitions"]
                    for t, tp in enumerate(tps, 1):
                        th = tp["absolute"]["theta_deg"]
                        parts.append({
                            "cells": tp["cells"], "share": tp["fraction"],
                            "found": errs.get(t, 180.0) <= FOUND_DEG,
                            "near": any(
                                abs(wrap_deg(q["absolute"]["theta_deg"] -
                                             th)) <= NEAR_DEG
                                for q in tps if q is not tp)})
                rows.append(row)

                def fmt(v, f):
                    return "-" if v is None else f % v
                print("%-22s %5d %4d %8d %6s %6s %5s %7s %8s %7.2f" % (
                    name, k, s, row["true_n_bn"],
                    fmt(row["found_n_bn"], "%d"),
                    fmt(row["exact"], "%s"),
                    fmt(row["cell_accuracy"], "%.3f"),
                    fmt(row["rot_err_deg"], "%.2f"),
                    fmt(row["analyze_s"], "%.2f"), tgen))
                sys.stdout.flush()
    done = [r for r in rows if r["exact"] is not None]
    print("-" * len(head))
    print("cases %d, truth n_bn == bumps in %d" % (
        len(rows), sum(r["true_n_bn"] == r["bumps"] for r in rows)))
    if done:
        accs = [r["cell_accuracy"] for r in done
                if r["cell_accuracy"] is not None]
        rots = sorted(r["rot_err_deg"] for r in done
                      if r["rot_err_deg"] is not None)
        print("exact n_bn %d/%d (%.0f%%)" % (
            sum(r["exact"] for r in done), len(done),
            100.0 * sum(r["exact"] for r in done) / len(done)))
        def is_small(r):
            return r["smallest"] < PAPER_SMALLEST

        def is_close(r):
            return r["apart"] is not None and r["apart"] <= APART_CELLS
        small = [r for r in done if is_small(r)]
        close = [r for r in done if is_close(r)]
        kind = [r for r in done if not is_small(r) and not is_close(r)]
        print("  every partition at least %.0f %% and every pair more than "
              "%.0f cells apart: %d/%d" % (
                  100 * PAPER_SMALLEST, APART_CELLS,
                  sum(r["exact"] for r in kind), len(kind)))
        print("  a partition under %.0f %%: %d/%d; two partitions within "
              "%.0f cells of each other: %d/%d" % (
                  100 * PAPER_SMALLEST, sum(r["exact"] for r in small),
                  len(small), APART_CELLS, sum(r["exact"] for r in close),
                  len(close)))
        if accs:
            print("cell accuracy mean %.3f, min %.3f" %
                  (sum(accs) / len(accs), min(accs)))
        if rots:
            print("rotation error median %.2f deg, max %.2f deg" %
                  (rots[len(rots) // 2], rots[-1]))
        print("analyze time total %.1f s, mean %.2f s" % (
            sum(r["analyze_s"] for r in done),
            sum(r["analyze_s"] for r in done) / len(done)))
        if a.sizes and parts:
            size_table(parts)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)
    if not a.work:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
