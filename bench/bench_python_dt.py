#!/usr/bin/env python3
"""Manhattan distance transform from Python: libbrk against OpenCV and SciPy.

    pip install ./bindings/python numpy scipy opencv-python-headless
    python bench/bench_python_dt.py [--sizes 1024,2048,4096] [--repeat 5]

All three run in one process on the same numpy arrays: a random floor plan
(walls of random rooms plus clutter, about 1% occupied), distances to the
nearest occupied cell in the L1 metric:

- libbrk.dt_manhattan(occ): uint32, written in place into np.empty through
  ffi.from_buffer (the array is wrapped without a copy);
- cv2.distanceTransform(free, cv2.DIST_L1, 3): the exact L1 transform of
  the zero cells (mask 3 is exact for L1), float32 output;
- scipy.ndimage.distance_transform_cdt(free, metric="taxicab"): int32.

Results are checked to be equal before timing.  Prints the best of
`--repeat` runs in milliseconds and the ratios to libbrk (> 1: libbrk is
faster).  Timing figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time

import numpy as np

import libbrk

try:
    import cv2
except ImportError:  # pragma: no cover - optional
    cv2 = None
try:
    from scipy import ndimage
except ImportError:  # pragma: no cover - optional
    ndimage = None


def floor_plan(n: int, seed: int) -> np.ndarray:
    """An n x n uint8 occupancy array (1 = occupied)."""
    rng = np.random.default_rng(seed)
    a = np.zeros((n, n), np.uint8)
    a[0, :] = a[-1, :] = a[:, 0] = a[:, -1] = 1
    for _ in range(max(4, n // 64)):
        y0, x0 = rng.integers(0, n - 8, size=2)
        h, w = rng.integers(8, max(9, n // 6), size=2)
        y1, x1 = min(n - 1, y0 + h), min(n - 1, x0 + w)
        a[y0, x0:x1] = a[y1, x0:x1] = 1
        a[y0:y1, x0] = a[y0:y1, x1] = 1
        door = rng.integers(y0, max(y0 + 1, y1 - 4))
        a[door:door + 4, x0] = 0
    a[rng.random((n, n)) < 0.002] = 1
    return a


def best_ms(fn, repeat: int) -> float:
    fn()  # warm up (page faults of the output, caches)
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best * 1e3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1024,2048,4096",
                    help="comma-separated side lengths (default %(default)s)")
    ap.add_argument("--repeat", type=int, default=5,
                    help="timed runs per case, best is shown (default 5)")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",") if s]

    print("bench_python_dt: libbrk %s (%s build), numpy %s, OpenCV %s, "
          "SciPy %s, Python %s, %s" % (
              libbrk.__version__, libbrk.build_mode, np.__version__,
              cv2.__version__ if cv2 else "absent",
              __import__("scipy").__version__ if ndimage else "absent",
              platform.python_version(), platform.machine()))
    if cv2 is not None:
        cv2.setNumThreads(1)  # one core each, as libbrk uses
    print("best of %d runs, milliseconds; ratio = other / libbrk; one "
          "thread each (cv2.setNumThreads(1))" % args.repeat)
    print("%-6s %10s %9s %11s %9s %11s %9s" % (
        "size", "occupied", "libbrk", "cv2 L1", "ratio", "scipy cdt",
        "ratio"))
    ctx = libbrk.Context()
    for n in sizes:
        occ = floor_plan(n, args.seed)
        free = (occ == 0).astype(np.uint8)
        out = np.empty(occ.shape, np.uint32)
        grid = libbrk.Grid.from_array(occ, context=ctx)
        ref = libbrk.dt_manhattan(grid, out=out, context=ctx).copy()
        t_brk = best_ms(lambda: libbrk.dt_manhattan(grid, out=out,
                                                    context=ctx),
                        args.repeat)
        t_new = best_ms(lambda: libbrk.dt_manhattan(occ, context=ctx),
                        args.repeat)
        row = ["%-6d" % n, "%9.2f%%" % (100.0 * occ.mean()),
               "%9.1f" % t_brk]
        if cv2 is not None:
            d = cv2.distanceTransform(free, cv2.DIST_L1, 3)
            if not np.array_equal(d.astype(np.uint32), ref):
                print("cv2 result differs at n=%d" % n, file=sys.stderr)
                return 1
            t = best_ms(lambda: cv2.distanceTransform(free, cv2.DIST_L1, 3),
                        args.repeat)
            row += ["%11.1f" % t, "%9.2f" % (t / t_brk)]
        else:
            row += ["%11s" % "-", "%9s" % "-"]
        if ndimage is not None:
            d = ndimage.distance_transform_cdt(free, metric="taxicab")
            if not np.array_equal(d.astype(np.uint32), ref):
                print("scipy result differs at n=%d" % n, file=sys.stderr)
                return 1
            t = best_ms(lambda: ndimage.distance_transform_cdt(
                free, metric="taxicab"), args.repeat)
            row += ["%11.1f" % t, "%9.2f" % (t / t_brk)]
        else:
            row += ["%11s" % "-", "%9s" % "-"]
        print(" ".join(row))
        print("%-6s %10s %9.1f   (array in, new output array each call)"
              % ("", "", t_new))
    return 0


if __name__ == "__main__":
    sys.exit(main())
