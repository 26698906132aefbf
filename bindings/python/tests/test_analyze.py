"""analyze and perturb: partitions, labels, JSON, determinism, bad input,
the verdict and the significance test."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import libbrk
from conftest import example


@pytest.fixture(scope="module")
def report(plan, broken):
    return libbrk.analyze(plan, broken, seed=1)


def test_analyze_finds_the_rotated_room(report, broken):
    assert report.verdict == "ok"
    assert report.scale == 1.0
    assert report.n_bn >= 1
    assert report.n_bn == len(report.partitions) - 1
    assert 0.0 < report.t_global <= 1.0
    assert report.t_global == pytest.approx(
        sum(p.norm for p in report.partitions[1:]))
    p1 = report.partitions[1]
    assert abs(p1.rel_theta_deg) == pytest.approx(25.0, abs=2.0)
    assert report.occupied_cells == int(np.count_nonzero(broken))
    fr = sum(p.fraction for p in report.partitions)
    assert fr + report.unassigned_fraction == pytest.approx(1.0)


def test_analyze_labels(report, broken):
    lab = report.labels
    assert lab.dtype == np.uint16 and lab.shape == broken.shape
    assert ((lab != libbrk.LABEL_NONE) == (broken != 0)).all()
    for p in report.partitions:
        assert int((lab == p.label).sum()) == p.cells
    assert set(np.unique(lab)) <= (
        {0, libbrk.LABEL_UNASSIGNED} | {p.label for p in report.partitions})


def test_analyze_json(report):
    doc = json.loads(report.to_json())
    assert doc["n_bn"] == report.n_bn
    assert doc["t_global"] == pytest.approx(report.t_global)
    assert doc["verdict"] == report.verdict
    assert doc["scale"] == report.scale
    assert len(doc["partitions"]) == len(report.partitions)
    for d, p in zip(doc["partitions"], report.partitions):
        assert d["index"] == p.index
        assert d["cells"] == p.cells
        assert d["theta_deg"] == pytest.approx(p.rel_theta_deg)
        assert d["conflict"] == pytest.approx(p.conflict)
        assert d["chance"] == pytest.approx(p.chance)
    n = libbrk.lib.brk_report_json(report._ptr, 0.0, 0, libbrk.ffi.NULL, 0)
    assert len(report.to_json().encode()) == n
    assert report.to_json(with_times=True) != ""


def test_analyze_resolution_of_the_pair(plan, broken):
    # metres come from the reference's resolution, else the map's
    # (brk_grid_pair_resolution), as in brk analyze
    for ref_res, map_res, want in ((0.05, 0.0, 0.05), (0.0, 0.05, 0.05),
                                   (0.0, 0.0, 0.0)):
        a = libbrk.Grid.from_array(plan, resolution=ref_res)
        b = libbrk.Grid.from_array(broken, resolution=map_res)
        rep = libbrk.analyze(a, b, seed=1)
        assert rep.resolution == want
        assert (json.loads(rep.to_json()).get("resolution") == want) == \
            (want > 0)
        assert libbrk.lib.brk_grid_pair_resolution(a._ptr, b._ptr) == want


def test_analyze_is_deterministic(plan, broken, report):
    again = libbrk.analyze(plan, broken, seed=1)
    assert again.to_json() == report.to_json()
    np.testing.assert_array_equal(again.labels, report.labels)
    ctx = libbrk.Context(seed=1)
    assert libbrk.analyze(plan, broken, context=ctx).to_json() == \
        report.to_json()


def test_analyze_layouts_agree(plan, broken, report):
    r = libbrk.analyze(np.asfortranarray(plan), broken[::-1][::-1].astype(
        bool), seed=1)
    assert r.to_json() == report.to_json()
    big = np.zeros((broken.shape[0] * 2, broken.shape[1] * 2), np.uint8)
    big[::2, ::2] = broken
    r = libbrk.analyze(libbrk.Grid.from_array(plan), big[::2, ::2], seed=1)
    assert r.to_json() == report.to_json()


def test_analyze_reference_against_itself(plan):
    r = libbrk.analyze(plan, plan, seed=1)
    assert r.verdict == "ok"
    assert r.n_bn == 0 and r.t_global == 0.0
    assert len(r.partitions) == 1
    p = r.partitions[0]
    assert 0.0 <= p.conflict <= 0.06     # max_conflict's default
    assert 0.0 <= p.chance <= 0.3        # max_chance's default
    assert r.scale == 1.0
    assert repr(r).startswith("<libbrk.Report verdict=ok n_bn=0 ")


def test_analyze_example_against_itself(example_map):
    r = libbrk.analyze(example_map, example_map, seed=1)
    assert r.verdict == "ok" and r.n_bn == 0 and r.t_global == 0.0
    assert r.unassigned_fraction == 0.0
    assert r.partitions[0].conflict <= 0.06
    assert r.partitions[0].chance <= 0.3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_analyze_unrelated_maps_no_match(example_map, unrelated_map, seed):
    # two different buildings: no partition passes its significance test
    r = libbrk.analyze(example_map, unrelated_map, seed=seed)
    assert r.verdict == "no_match"
    assert r.n_bn is None and r.t_global is None
    assert r.partitions == []
    assert r.scale == 1.0
    assert r.unassigned_fraction == 1.0
    assert r.occupied_cells > 0 and r.rounds
    assert set(np.unique(r.labels)) == {libbrk.LABEL_NONE,
                                        libbrk.LABEL_UNASSIGNED}
    doc = json.loads(r.to_json())
    assert doc["verdict"] == "no_match"
    assert doc["n_bn"] is None and doc["t_global"] is None
    assert doc["partitions"] == []
    assert libbrk.lib.brk_report_n_bn(r._ptr) == \
        libbrk.lib.BRK_N_BN_UNDEFINED
    assert math.isnan(libbrk.lib.brk_report_t_global(r._ptr))
    assert repr(r) == ("<libbrk.Report verdict=no_match n_bn=None "
                       "t_global=None partitions=0>")


def test_analyze_partitions_largest_first(plan, report):
    # the report numbers partitions by size, and the labels follow
    s = libbrk.perturb(np.pad(plan, 10), seed=3, bumps=3)
    several = libbrk.analyze(s.reference, s.map, seed=1)
    assert len(several.partitions) >= 3
    for r in (report, several):
        cells = [p.cells for p in r.partitions]
        assert cells == sorted(cells, reverse=True)
        assert [p.index for p in r.partitions] == list(range(len(cells)))
        for p in r.partitions:
            assert int((r.labels == p.label).sum()) == p.cells
        assert r.partitions[0].rel_theta == 0.0


def test_analyze_significance_parameters(plan, broken, report):
    # every partition has some conflict around it and agrees by chance
    # somewhat: with no conflict or no chance agreement allowed nothing
    # passes, and with all of the map to be explained the result is partial
    assert all(p.conflict > 0.0 and p.chance > 0.0
               for p in report.partitions)
    for params in ({"max_conflict": 0.0}, {"max_chance": 0.0}):
        r = libbrk.analyze(plan, broken, seed=1, **params)
        assert r.verdict == "no_match" and r.n_bn is None, params
    r = libbrk.analyze(plan, broken, seed=1, min_explained=1.0)
    assert r.verdict == "partial"
    assert r.n_bn == report.n_bn and r.t_global == report.t_global
    assert json.loads(r.to_json())["verdict"] == "partial"
    # the defaults, and a context that keeps them
    ctx = libbrk.Context(max_conflict=0.0)
    assert ctx.get("max_conflict") == 0.0
    assert libbrk.analyze(plan, broken, context=ctx).verdict == "no_match"
    ctx.update(max_conflict=0.06, max_chance=0.3, min_explained=0.5,
               walls=0)
    assert ctx.params() == libbrk.Context().params()
    assert libbrk.analyze(plan, broken, seed=1, context=ctx).to_json() \
        == report.to_json()
    for name, bad in (("max_conflict", 1.5), ("max_chance", -0.1),
                      ("min_explained", float("nan")), ("walls", 2),
                      ("walls", 0.5)):
        with pytest.raises(libbrk.OutOfRange):
            libbrk.analyze(plan, broken, **{name: bad})


def test_analyze_walls_parameter():
    # walls=1 analyses both maps as Grid.walls() gives them
    ref = libbrk.read_map(example("tb3-world-broken", "ref.yaml"))
    m = libbrk.read_map(example("tb3-world-broken", "map.yaml"))
    with_walls = libbrk.analyze(ref, m, seed=3, walls=1)
    assert with_walls.to_json() == libbrk.analyze(
        ref.walls(), m.walls(), seed=3).to_json()
    assert with_walls.occupied_cells == m.walls().occupied > m.occupied
    assert libbrk.analyze(ref, m, seed=3).occupied_cells == m.occupied


def test_analyze_paths(tmp_path, plan, broken, report):
    from conftest import write_pgm
    a, b = str(tmp_path / "r.pgm"), str(tmp_path / "m.pgm")
    write_pgm(a, plan)
    write_pgm(b, broken)
    assert libbrk.analyze(a, b, seed=1).to_json() == report.to_json()


def test_analyze_bad_input_raises(tmp_path, plan):
    with pytest.raises(libbrk.EmptyGrid):
        libbrk.analyze(plan, np.zeros_like(plan))
    with pytest.raises(libbrk.BrkIOError):
        libbrk.analyze(plan, str(tmp_path / "missing.yaml"))
    with pytest.raises(ValueError):
        libbrk.analyze(plan, np.zeros((0, 0)))
    with pytest.raises(ValueError):
        libbrk.analyze(plan, plan.astype(float) * np.nan)
    with pytest.raises(TypeError):
        libbrk.analyze(plan, plan, bogus=1)
    with pytest.raises(libbrk.OutOfRange):
        libbrk.analyze(plan, plan, min_partition=float("nan"))
    with pytest.raises(TypeError):
        libbrk.analyze(plan, None)


def test_report_write_labels(tmp_path, report):
    p = str(tmp_path / "labels.pgm")
    report.write_labels(p)
    assert open(p, "rb").read(2) == b"P5"


def test_perturb_scenario(plan):
    env = np.pad(plan, 10)
    s = libbrk.perturb(env, seed=3, bumps=1)
    assert isinstance(s.reference, libbrk.Grid)
    assert s.map.shape == s.labels.shape
    assert s.labels.dtype == np.uint16
    truth = json.loads(s.to_json())
    assert truth["n_bn"] == s.n_bn == len(s.partitions) - 1
    # the truth has no significance test
    assert all(math.isnan(p.conflict) and math.isnan(p.chance)
               for p in s.partitions)
    assert s.truth == s.to_json()
    assert ((s.labels != 0) == s.map.occupied_mask()).all()
    again = libbrk.perturb(env, seed=3, bumps=1)
    assert again.to_json() == s.to_json()
    np.testing.assert_array_equal(again.map.to_array(), s.map.to_array())
    # the scenario's grids outlive the scenario object
    ref = s.reference
    del s, again
    import gc
    gc.collect()
    assert ref.occupied > 0
    rep = libbrk.analyze(ref, libbrk.perturb(env, seed=3, bumps=1).map,
                         seed=1)
    assert rep.n_bn >= 0


def test_perturb_bad_input(tmp_path, plan):
    with pytest.raises(TypeError):
        libbrk.perturb(plan, nope=1)
    with pytest.raises(libbrk.BrkIOError):
        libbrk.perturb_carmen(str(tmp_path / "missing.log"), 0.05)
    with pytest.raises(ValueError):
        libbrk.perturb_carmen(str(tmp_path / "missing.log"), 0.0)


@pytest.mark.parametrize("shape, cells", [
    ((20, 30), [(0, x) for x in range(30)]),   # one wall along the edge
    ((1, 1), [(0, 0)]),                        # one cell
    ((5, 5), [(2, 2)]),
    ((3, 40), [(1, x) for x in range(0, 40, 3)]),   # a dotted line
])
def test_analyze_degenerate_maps_do_not_crash(shape, cells):
    a = np.zeros(shape, np.uint8)
    for y, x in cells:
        a[y, x] = 1
    try:
        r = libbrk.analyze(a, a, seed=1)
    except libbrk.BrkError as e:
        assert e.detail
    else:
        assert r.labels.shape == shape
        assert r.verdict in ("ok", "partial", "no_match")
        if r.partitions:
            assert r.n_bn == len(r.partitions) - 1
        else:
            assert r.verdict == "no_match" and r.n_bn is None


def _resampled(codes: np.ndarray, s: float) -> np.ndarray:
    """codes resampled by s as brki_grid_scaled does: nearest cells, and an
    occupied image of every occupied cell."""
    h, w = codes.shape
    W, H = int(math.ceil(w * s - 1e-9)), int(math.ceil(h * s - 1e-9))
    ix = np.clip(np.floor(np.arange(W) / s + 0.5).astype(int), 0, w - 1)
    iy = np.clip(np.floor(np.arange(H) / s + 0.5).astype(int), 0, h - 1)
    out = codes[np.ix_(iy, ix)].copy()
    ys, xs = np.nonzero(codes == libbrk.CELL_OCCUPIED)
    u = np.clip(np.floor(xs * s + 0.5).astype(int), 0, W - 1)
    v = np.clip(np.floor(ys * s + 0.5).astype(int), 0, H - 1)
    out[v, u] = libbrk.CELL_OCCUPIED
    return out


def test_analyze_scale_range(example_map):
    # a map drawn at 1.03 times the reference's cells per metre, declared
    # at the reference's resolution: the scale comes out as about 1 / 1.03
    ref = libbrk.read_map(example_map)
    codes = _resampled(ref.to_array(), 1.03)
    m = libbrk.Grid.from_array(codes, nonzero=False,
                               resolution=ref.resolution)
    rigid = libbrk.analyze(ref, m, seed=1)
    assert rigid.scale == 1.0
    r = libbrk.analyze(ref, m, seed=1, scale_range=0.05)
    assert r.n_bn == 0
    assert abs(r.scale * 1.03 - 1.0) < 0.005
    assert r.occupied_cells == m.occupied
    assert json.loads(r.to_json())["scale"] == pytest.approx(r.scale)
    reg = libbrk.register(ref, m, seed=1, scale_range=0.05)
    assert abs(reg.parts["scale"] * 1.03 - 1.0) < 0.005
