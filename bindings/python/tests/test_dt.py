"""dt_manhattan against a brute-force reference; layouts; out=; bad input."""

from __future__ import annotations

import numpy as np
import pytest

import libbrk


def brute_l1(occ: np.ndarray, max_dist: int | None = None) -> np.ndarray:
    """min over occupied cells of |dx| + |dy|, by brute force."""
    h, w = occ.shape
    ys, xs = np.nonzero(occ)
    if len(ys) == 0:
        val = libbrk.DT_INFINITY if max_dist is None else max_dist
        return np.full((h, w), val, np.uint32)
    yy, xx = np.mgrid[0:h, 0:w]
    d = (np.abs(yy[..., None] - ys) + np.abs(xx[..., None] - xs)).min(-1)
    if max_dist is not None:
        d = np.minimum(d, max_dist)
    return d.astype(np.uint32)


@pytest.mark.parametrize("seed", range(6))
def test_dt_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(1, 40, size=2)
    occ = rng.random((h, w)) < rng.choice([0.005, 0.05, 0.3])
    if not occ.any():
        occ[rng.integers(h), rng.integers(w)] = True
    d = libbrk.dt_manhattan(occ)
    assert d.dtype == np.uint32 and d.shape == occ.shape
    assert d.flags.c_contiguous
    np.testing.assert_array_equal(d, brute_l1(occ))
    np.testing.assert_array_equal(libbrk.dt_manhattan(occ, max_dist=3),
                                  brute_l1(occ, 3))


def test_dt_equals_scipy_taxicab(plan):
    ndimage = pytest.importorskip("scipy.ndimage")
    ref = ndimage.distance_transform_cdt(plan == 0, metric="taxicab")
    np.testing.assert_array_equal(libbrk.dt_manhattan(plan), ref)


def test_dt_without_occupied_cells():
    z = np.zeros((4, 5), np.uint8)
    assert (libbrk.dt_manhattan(z) == libbrk.DT_INFINITY).all()
    assert (libbrk.dt_manhattan(z, max_dist=7) == 7).all()


def test_dt_layouts_agree(plan):
    ref = libbrk.dt_manhattan(plan)
    for v in (np.asfortranarray(plan), plan[::-1, ::-1][::-1, ::-1],
              np.pad(plan, 2)[2:-2, 2:-2], plan.astype(bool),
              plan.astype(np.float32)):
        np.testing.assert_array_equal(libbrk.dt_manhattan(v), ref)
    sub = plan[::3, ::2]
    np.testing.assert_array_equal(libbrk.dt_manhattan(sub),
                                  brute_l1(np.ascontiguousarray(sub)))
    flipped = plan[::-1, :]
    np.testing.assert_array_equal(libbrk.dt_manhattan(flipped),
                                  ref[::-1, :])


def test_dt_of_grid_and_path(plan, tmp_path):
    from conftest import write_pgm
    p = str(tmp_path / "m.pgm")
    write_pgm(p, plan)
    ref = libbrk.dt_manhattan(plan)
    np.testing.assert_array_equal(libbrk.dt_manhattan(p), ref)
    np.testing.assert_array_equal(
        libbrk.dt_manhattan(libbrk.Grid.from_array(plan)), ref)


def test_dt_out_in_place(plan):
    ref = libbrk.dt_manhattan(plan)
    out = np.empty(plan.shape, np.uint32)
    got = libbrk.dt_manhattan(plan, out=out)
    assert got is out
    np.testing.assert_array_equal(out, ref)
    fout = np.empty(plan.shape, np.uint32, order="F")
    libbrk.dt_manhattan(plan, out=fout)
    np.testing.assert_array_equal(fout, ref)
    big = np.zeros((plan.shape[0] * 2, plan.shape[1] * 3), np.uint32)
    view = big[::2, ::3]
    libbrk.dt_manhattan(plan, out=view)
    np.testing.assert_array_equal(view, ref)
    assert (big[1::2, :] == 0).all()          # nothing outside the view


@pytest.mark.parametrize("out, exc", [
    (np.empty((3, 3), np.uint32), ValueError),
    (np.empty((120, 150), np.int32), TypeError),
    (np.empty((120, 150), np.uint32)[::-1], ValueError),
])
def test_dt_bad_out_raises(plan, out, exc):
    with pytest.raises(exc):
        libbrk.dt_manhattan(plan, out=out)


def test_dt_bad_input_raises(plan):
    with pytest.raises(ValueError):
        libbrk.dt_manhattan(np.zeros((0, 3)))
    with pytest.raises(ValueError):
        libbrk.dt_manhattan(np.array([[np.nan, 1.0]]))
    with pytest.raises(ValueError):
        libbrk.dt_manhattan(plan, max_dist=-1)
    with pytest.raises(TypeError):
        libbrk.dt_manhattan(plan, max_dist=2.5)
    with pytest.raises(TypeError):
        libbrk.dt_manhattan(None)
