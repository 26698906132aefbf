"""No leak over many calls: RSS and Python allocations stay flat."""

from __future__ import annotations

import gc
import os
import tracemalloc

import numpy as np
import pytest

import libbrk


def rss_kib() -> int:
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
    except OSError:
        pytest.skip("no /proc/self/statm")
    return pages * os.sysconf("SC_PAGE_SIZE") // 1024


def _cycle(plan, path):
    g = libbrk.Grid.from_array(plan)
    d = libbrk.dt_manhattan(g)
    assert d[0, 0] >= 0
    libbrk.Grid.from_array(np.asfortranarray(plan)).to_array()
    libbrk.read_map(path).copy()
    try:
        libbrk.read_map(path + ".missing")
    except libbrk.BrkIOError:
        pass
    try:
        libbrk.Context(no_such_parameter=1)
    except libbrk.UnknownParameter:
        pass


def test_no_leak_over_many_calls(tmp_path, plan):
    from conftest import write_pgm
    path = str(tmp_path / "m.pgm")
    write_pgm(path, plan)
    for _ in range(200):                      # warm up allocator and caches
        _cycle(plan, path)
    gc.collect()
    tracemalloc.start()
    before_rss = rss_kib()
    snap0 = tracemalloc.take_snapshot()
    for _ in range(1000):
        _cycle(plan, path)
    gc.collect()
    snap1 = tracemalloc.take_snapshot()
    after_rss = rss_kib()
    tracemalloc.stop()
    py_growth = sum(s.size_diff for s in snap1.compare_to(snap0, "filename"))
    # One cycle allocates ~100 KiB of C memory (grids, DT, copies); a leak
    # of any of it over 1000 cycles would show as tens of MiB.
    assert after_rss - before_rss < 4096, (before_rss, after_rss)
    assert py_growth < 256 * 1024, py_growth


def test_no_leak_in_results(plan, broken):
    small_ref = plan[::2, ::2].copy()
    small_map = broken[::2, ::2].copy()

    def cycle():
        r = libbrk.analyze(small_ref, small_map, seed=1)
        r.to_json()
        g = libbrk.register(small_ref, small_map, seed=1,
                            accept_rejected=True)
        g.to_json()
        s = libbrk.perturb(np.pad(plan, 5), seed=1, bumps=1)
        s.to_json()

    for _ in range(10):
        cycle()
    gc.collect()
    before = rss_kib()
    for _ in range(60):
        cycle()
    gc.collect()
    after = rss_kib()
    assert after - before < 4096, (before, after)
