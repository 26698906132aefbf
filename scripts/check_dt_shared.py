#!/usr/bin/env python3
"""check_dt_shared.py - `brk dt` against an independent exact taxicab DT.

For every map under the shared maps directory (default /work/shared/maps;
the ROS map_server YAML when there is one, with its thresholds, negate and
mode applied; plain images with the map_server default thresholds), runs
`brk dt MAP -o OUT.png` (and once more with --max) and compares the 16-bit
image cell for cell with a distance transform computed here from the image
file itself: the image is read independently (own PGM parser, Pillow for
PNG), classified with the map_server rules, and transformed twice, by
scipy.ndimage.distance_transform_cdt(metric='taxicab') and by a separable
numpy implementation, which must agree with each other.

Prints, per map: size, occupied cells, largest distance, mismatches.
Exit status 0 if every map matches, 1 otherwise, 2 on usage errors.

usage: scripts/check_dt_shared.py [--brk build/brk] [--maps DIR] [--max D]
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

try:
    from PIL import Image
except ImportError:  # pragma: no cover
    sys.exit("check_dt_shared.py: needs Pillow (pip install pillow)")

try:
    from scipy import ndimage
except ImportError:  # pragma: no cover
    ndimage = None

# map_server defaults (occupied: p > 0.65, free: p < 0.196)
DEFAULT_OCC = 0.65
DEFAULT_FREE = 0.196
NONE16 = 65535


# ---- reading ---------------------------------------------------------------

def read_pgm(path):
    """P2/P5 PGM (any maxval up to 65535) -> (float64 array, maxval)."""
    with open(path, "rb") as f:
        data = f.read()
    pos = 0
    tokens = []

    def skip_space_and_comments(pos):
        while pos < len(data):
            c = data[pos:pos + 1]
            if c == b"#":
                while pos < len(data) and data[pos:pos + 1] not in (b"\n", b"\r"):
                    pos += 1
            elif c.isspace():
                pos += 1
            else:
                break
        return pos

    while len(tokens) < 4:
        pos = skip_space_and_comments(pos)
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace() \
                and data[pos:pos + 1] != b"#":
            pos += 1
        tokens.append(data[start:pos].decode("ascii"))
    magic, w, h, maxval = tokens[0], int(tokens[1]), int(tokens[2]), int(tokens[3])
    if magic == "P5":
        pos += 1  # exactly one whitespace byte after maxval
        if maxval < 256:
            a = np.frombuffer(data, dtype=np.uint8, count=w * h, offset=pos)
        else:
            a = np.frombuffer(data, dtype=">u2", count=w * h, offset=pos)
    elif magic == "P2":
        body = re.sub(rb"#[^\n\r]*", b" ", data[pos:])
        a = np.array(body.split()[: w * h], dtype=np.int64)
        if a.size != w * h:
            raise ValueError("%s: truncated P2 data" % path)
    else:
        raise ValueError("%s: not a PGM (magic %r)" % (path, magic))
    return a.reshape(h, w).astype(np.float64), float(maxval)


def read_png(path):
    """PNG through Pillow -> (float64 grey value = mean of the colour
    channels, alpha ignored; maximum sample value)."""
    im = Image.open(path)
    mode = im.mode
    if mode == "P":
        im = im.convert("RGBA" if "transparency" in im.info else "RGB")
        mode = im.mode
    if mode in ("I;16", "I;16B", "I"):
        a = np.array(im, dtype=np.float64)
        return a, 65535.0
    a = np.array(im, dtype=np.float64)
    if a.ndim == 2:  # L, 1
        return a, 255.0 if mode != "1" else 1.0
    ncol = {"LA": 1, "RGB": 3, "RGBA": 3}.get(mode)
    if ncol is None:
        raise ValueError("%s: unsupported PNG mode %s" % (path, mode))
    return a[:, :, :ncol].mean(axis=2), 255.0


def read_image(path):
    with open(path, "rb") as f:
        head = f.read(8)
    if head.startswith(b"\x89PNG"):
        return read_png(path)
    return read_pgm(path)


def read_yaml(path):
    """The few map_server keys, from 'key: value' lines."""
    meta = {}
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if ":" not in line:
                continue
            k, v = line.split(":", 1)
            meta[k.strip()] = v.strip().strip("'\"")
    return meta


def occupancy(value, maxval, occ_t, negate=False, mode="trinary"):
    """The map_server rule for OCCUPIED (free and unknown are not targets)."""
    if mode == "raw":
        return value > occ_t * 100.0
    p = value / maxval if negate else (maxval - value) / maxval
    return p > occ_t


def load_map(path):
    """-> (boolean occupied array, description)."""
    if path.endswith((".yaml", ".yml")):
        meta = read_yaml(path)
        img = os.path.join(os.path.dirname(path), meta["image"])
        value, maxval = read_image(img)
        occ_t = float(meta.get("occupied_thresh", DEFAULT_OCC))
        negate = meta.get("negate", "0").lower() in ("1", "true")
        mode = meta.get("mode", "trinary").lower()
        return occupancy(value, maxval, occ_t, negate, mode), \
            "yaml occ>%g negate=%d %s" % (occ_t, negate, mode)
    value, maxval = read_image(path)
    return occupancy(value, maxval, DEFAULT_OCC), "image occ>%g" % DEFAULT_OCC


# ---- distance transforms ----------------------------------------------------

def dt_numpy(occ):
    """Exact L1 DT, separable: 1-D passes along rows, then along columns,
    each forward and backward (vectorised across the other axis)."""
    h, w = occ.shape
    big = np.int64(w + h + 1)
    d = np.where(occ, 0, big).astype(np.int64)
    for x in range(1, w):
        np.minimum(d[:, x], d[:, x - 1] + 1, out=d[:, x])
    for x in range(w - 2, -1, -1):
        np.minimum(d[:, x], d[:, x + 1] + 1, out=d[:, x])
    for y in range(1, h):
        np.minimum(d[y], d[y - 1] + 1, out=d[y])
    for y in range(h - 2, -1, -1):
        np.minimum(d[y], d[y + 1] + 1, out=d[y])
    return d, big


def dt_reference(occ):
    """int64 distances; None where there is no occupied cell at all."""
    if not occ.any():
        return None
    d, big = dt_numpy(occ)
    assert (d < big).all()
    if ndimage is not None:
        s = ndimage.distance_transform_cdt(~occ, metric="taxicab").astype(np.int64)
        if not np.array_equal(s, d):
            raise AssertionError("scipy and numpy DTs disagree")
    return d


# ---- brk --------------------------------------------------------------------

def run_brk(brk, mapfile, out, max_dist=None):
    cmd = [brk, "dt", "-o", out]
    if max_dist is not None:
        cmd += ["--max", str(max_dist)]
    cmd.append(mapfile)
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                       universal_newlines=True)
    if r.returncode != 0:
        raise RuntimeError("%s exited %d: %s" % (" ".join(cmd), r.returncode,
                                                  r.stderr.strip()))
    im = Image.open(out)
    a = np.array(im).astype(np.int64)
    return a, r.stderr.strip()


def maps_in(root):
    """One entry per map directory: its YAML(s) if any, else its images."""
    found = []
    for d in sorted(os.listdir(root)):
        p = os.path.join(root, d)
        if not os.path.isdir(p):
            continue
        files = sorted(os.listdir(p))
        yamls = [f for f in files if f.endswith((".yaml", ".yml"))]
        if yamls:
            found += [os.path.join(p, f) for f in yamls]
        else:
            found += [os.path.join(p, f) for f in files
                      if f.lower().endswith((".pgm", ".png"))]
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--brk", default="build/brk")
    ap.add_argument("--maps", default="/work/shared/maps")
    ap.add_argument("--max", type=int, default=10,
                    help="also check truncation at this distance (-1: no)")
    a = ap.parse_args()
    if not os.access(a.brk, os.X_OK):
        print("check_dt_shared.py: %s is not executable (make cli?)" % a.brk,
              file=sys.stderr)
        return 2
    if not os.path.isdir(a.maps):
        print("check_dt_shared.py: no maps directory %s" % a.maps,
              file=sys.stderr)
        return 2
    print("%-50s %11s %9s %7s %10s %s" % ("map", "size", "occupied", "max d",
                                          "mismatch", "read as"))
    bad = 0
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "d.png")
        for m in maps_in(a.maps):
            name = os.path.relpath(m, a.maps)
            try:
                occ, how = load_map(m)
                ref = dt_reference(occ)
                h, w = occ.shape
                want = np.full((h, w), NONE16, np.int64) if ref is None \
                    else np.minimum(ref, NONE16)
                got, _ = run_brk(a.brk, m, out)
                if got.shape != want.shape:
                    raise RuntimeError("size %s, want %s" % (got.shape[::-1],
                                                             want.shape[::-1]))
                mism = int((got != want).sum())
                if a.max >= 0:
                    gotm, _ = run_brk(a.brk, m, out, a.max)
                    mism += int((gotm != np.minimum(want, a.max)).sum())
                maxd = "none" if ref is None else str(int(ref.max()))
                print("%-50s %11s %9d %7s %10d %s" % (
                    name, "%dx%d" % (w, h), int(occ.sum()), maxd, mism, how))
                if mism:
                    bad += 1
                    ys, xs = np.nonzero(got != want)
                    if ys.size:
                        print("    first: (%d, %d) got %d want %d" % (
                            xs[0], ys[0], got[ys[0], xs[0]],
                            want[ys[0], xs[0]]))
            except Exception as e:  # report and go on with the next map
                bad += 1
                print("%-50s ERROR %s" % (name, e))
    print("%s: %d map(s) with mismatches or errors" %
          ("FAIL" if bad else "OK", bad))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
