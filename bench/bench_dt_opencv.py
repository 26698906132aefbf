#!/usr/bin/env python3
"""bench_dt_opencv.py - OpenCV's L1 distance transform next to libbrk's,
on the same grids.

    make bench        # builds build/bench/bench_dt (and build/libbrk.so)
    pip install numpy opencv-python-headless
    python3 bench/bench_dt_opencv.py [--bench build/bench/bench_dt]
        [--lib build/libbrk.so] [--sizes 1024,2048,4096,8192] [--runs 5]

Runs bench_dt, which times brk_dt_manhattan() and writes every grid it
times (sparse: 1% random cells; map: a synthetic floor plan, about 3%;
dense: 4% random cells) as raw bytes; then times
cv2.distanceTransform(free, cv2.DIST_L1, 3) on exactly those cells (free =
the cells that are not occupied; mask 3 is exact for L1; float32 output),
best of --runs, with one OpenCV thread (wall-clock and CPU time) and with
OpenCV's default (wall-clock); the ratio is OpenCV's CPU time over
libbrk's, both single-threaded. When the
shared library is there, the distances of both are checked to be equal on
grids up to 2048^2 (through ctypes; this is the benchmark only, libbrk
itself depends on none of this). Prints ns/cell; nothing is asserted
about speed.
"""
import argparse
import ctypes
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

try:
    import cv2
except ImportError:
    sys.exit("bench_dt_opencv.py: needs OpenCV "
             "(pip install opencv-python-headless)")


def best_of(fn, runs):
    """Best wall-clock and best process CPU time of `runs` calls."""
    best = best_cpu = float("inf")
    for _ in range(runs):
        t, c = time.perf_counter(), time.process_time()
        fn()
        best_cpu = min(best_cpu, time.process_time() - c)
        best = min(best, time.perf_counter() - t)
    return best, best_cpu


def load_libbrk(path):
    """brk_dt_manhattan through ctypes, or None."""
    if not path or not os.path.exists(path):
        return None
    lib = ctypes.CDLL(path)
    lib.brk_ctx_new.argtypes = [ctypes.POINTER(ctypes.c_void_p),
                                ctypes.c_uint64]
    lib.brk_ctx_free.argtypes = [ctypes.c_void_p]
    lib.brk_grid_wrap.argtypes = [ctypes.c_void_p, ctypes.c_void_p,
                                  ctypes.c_size_t, ctypes.c_size_t,
                                  ctypes.c_ssize_t, ctypes.c_ssize_t,
                                  ctypes.c_uint,
                                  ctypes.POINTER(ctypes.c_void_p)]
    lib.brk_grid_free.argtypes = [ctypes.c_void_p]
    lib.brk_dt_manhattan.argtypes = [ctypes.c_void_p, ctypes.c_void_p,
                                     ctypes.c_uint32, ctypes.c_void_p,
                                     ctypes.c_size_t, ctypes.c_ssize_t,
                                     ctypes.c_ssize_t]
    lib.brk_ctx_last_error.restype = ctypes.c_char_p
    lib.brk_ctx_last_error.argtypes = [ctypes.c_void_p]
    return lib


def libbrk_dt(lib, mask):
    h, w = mask.shape
    ctx = ctypes.c_void_p()
    grid = ctypes.c_void_p()
    if lib.brk_ctx_new(ctypes.byref(ctx), 1) != 0:
        raise RuntimeError("brk_ctx_new failed")
    try:
        m = np.ascontiguousarray(mask, dtype=np.uint8)
        if lib.brk_grid_wrap(ctx, m.ctypes.data, w, h, w, 1, 0,
                             ctypes.byref(grid)) != 0:
            raise RuntimeError(lib.brk_ctx_last_error(ctx).decode())
        out = np.empty((h, w), dtype=np.uint32)
        st = lib.brk_dt_manhattan(ctx, grid, 0xFFFFFFFF, out.ctypes.data,
                                  out.size, 0, 0)
        lib.brk_grid_free(grid)
        if st != 0:
            raise RuntimeError(lib.brk_ctx_last_error(ctx).decode())
        return out
    finally:
        lib.brk_ctx_free(ctx)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bench", default="build/bench/bench_dt")
    ap.add_argument("--lib", default="build/libbrk.so")
    ap.add_argument("--sizes", default="1024,2048,4096,8192")
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    if not os.access(a.bench, os.X_OK):
        print("bench_dt_opencv.py: %s not found (make bench)" % a.bench,
              file=sys.stderr)
        return 2
    lib = load_libbrk(a.lib)
    default_threads = cv2.getNumThreads()
    print("%s, %s, OpenCV %s (%d threads by default), numpy %s" % (
        platform.machine(), platform.processor() or platform.system(),
        cv2.__version__, default_threads, np.__version__))
    print("ns/cell, best of %d runs; cpu = CPU time of the process (leaves "
          "out time other programs held the core)" % a.runs)
    print("%6s %-7s %8s %17s %17s %9s %7s %s" % (
        "", "", "", "------libbrk-----", "--OpenCV 1 thr---",
        "OpenCV", "ratio", ""))
    print("%6s %-7s %8s %8s %8s %8s %8s %9s %7s %s" % (
        "size", "grid", "occupied", "wall", "cpu", "wall", "cpu",
        "%d thr" % default_threads, "cpu", "equal"))
    with tempfile.TemporaryDirectory() as tmp:
        for n in [int(s) for s in a.sizes.split(",")]:
            r = subprocess.run([a.bench, "--sizes", str(n), "--runs",
                                str(a.runs), "--write", tmp, "--tsv"],
                               stdout=subprocess.PIPE, check=True,
                               universal_newlines=True)
            for line in r.stdout.splitlines():
                size, kind, dens, brk_wall, brk_cpu = line.split("\t")
                path = os.path.join(tmp, "%s_%s.u8" % (kind, size))
                mask = np.fromfile(path, dtype=np.uint8).reshape(n, n)
                os.remove(path)
                free = (mask == 0).astype(np.uint8)

                def run():
                    return cv2.distanceTransform(free, cv2.DIST_L1, 3)
                cv2.setNumThreads(1)
                run()
                t1, c1 = best_of(run, a.runs)
                cv2.setNumThreads(default_threads)
                run()
                tn, _ = best_of(run, a.runs)
                equal = "-"
                if lib is not None and n <= 2048:
                    ours = libbrk_dt(lib, mask)
                    theirs = run()
                    equal = "yes" if np.array_equal(
                        ours.astype(np.float64),
                        theirs.astype(np.float64)) else "NO"
                cells = float(n * n)
                print("%6d %-7s %7.2f%% %8.3f %8.3f %8.3f %8.3f %9.3f %7.2f %s"
                      % (n, kind, 100 * float(dens), float(brk_wall),
                         float(brk_cpu), t1 * 1e9 / cells, c1 * 1e9 / cells,
                         tn * 1e9 / cells,
                         (c1 * 1e9 / cells) / float(brk_cpu), equal))
                sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
