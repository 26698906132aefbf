"""Threads: separate contexts in parallel equal serial runs; a shared
Context is safe to use from several threads."""

from __future__ import annotations

import threading

import numpy as np

import libbrk


def _run_threads(targets):
    errors = []

    def wrap(fn):
        def run():
            try:
                fn()
            except BaseException as e:  # pragma: no cover - reported below
                errors.append(e)
        return run

    threads = [threading.Thread(target=wrap(t)) for t in targets]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors


def test_two_contexts_in_two_threads_equal_serial(plan, broken):
    seeds = (1, 2)
    serial = {s: libbrk.analyze(plan, broken, seed=s).to_json()
              for s in seeds}
    dts = libbrk.dt_manhattan(broken)
    got = {}

    def job(s):
        ctx = libbrk.Context(seed=s)
        for _ in range(3):
            got.setdefault(s, []).append(
                libbrk.analyze(plan, broken, context=ctx).to_json())
            assert (libbrk.dt_manhattan(broken, context=ctx) == dts).all()

    _run_threads([lambda s=s: job(s) for s in seeds])
    for s in seeds:
        assert got[s] == [serial[s]] * 3


def test_shared_context_from_several_threads(plan, broken):
    ctx = libbrk.Context(seed=5, dist_max=8)
    serial = {s: libbrk.analyze(plan, broken, seed=s, dist_max=8).to_json()
              for s in (1, 2, 3, 4)}
    got = {}

    def job(s):
        # per-call seed on a shared context: applied and restored under
        # the context's lock, so threads never see each other's seed
        got[s] = [libbrk.analyze(plan, broken, seed=s, context=ctx).to_json()
                  for _ in range(2)]

    _run_threads([lambda s=s: job(s) for s in serial])
    for s, text in serial.items():
        assert got[s] == [text, text]
    assert ctx.seed == 5 and ctx.get("dist_max") == 8


def test_shared_grid_between_threads(plan, broken):
    ref = libbrk.Grid.from_array(plan)
    m = libbrk.Grid.from_array(broken)
    expected = libbrk.register(ref, m, seed=9, accept_rejected=True).to_json()
    out = []

    def job():
        out.append(libbrk.register(ref, m, seed=9,
                                   accept_rejected=True).to_json())

    _run_threads([job] * 4)
    assert out == [expected] * 4


def test_parameters_set_while_other_thread_reads():
    ctx = libbrk.Context()
    stop = threading.Event()
    seen = set()

    def writer():
        for i in range(2000):
            ctx.set("dist_max", 1 + i % 5)
        stop.set()

    def reader():
        while not stop.is_set():
            seen.add(ctx.get("dist_max"))

    _run_threads([writer, reader])
    assert seen <= {1, 2, 3, 4, 5, 10}
    assert np.all(np.fromiter(seen, int) >= 1)
