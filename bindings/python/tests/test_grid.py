"""Grids: zero-copy wrapping of numpy arrays, files, metadata, bad input."""

from __future__ import annotations

import os
import struct
import zlib

import numpy as np
import pytest

import libbrk
from conftest import write_pgm


def codes(a: np.ndarray) -> np.ndarray:
    return (np.asarray(a) != 0).astype(np.uint8)


def test_grid_from_array_wraps_without_copy(plan):
    a = plan.copy()
    g = libbrk.Grid.from_array(a)
    assert g.array is a                       # the very object is kept
    assert not g.copied
    assert g._address == a.ctypes.data        # C sees the array's memory
    assert g.shape == a.shape and (g.width, g.height) == (a.shape[1],
                                                         a.shape[0])
    assert g.occupied == int(np.count_nonzero(a))
    # Mutating is documented as forbidden; doing it here shows the grid
    # reads the array's own memory, not a copy.
    a[0, 0] = 1
    assert g.get(0, 0) == libbrk.CELL_OCCUPIED
    a[0, 0] = 0
    assert g.get(0, 0) == libbrk.CELL_FREE


def test_grid_from_array_keeps_array_alive(plan):
    a = plan.copy()
    expected = codes(a)
    g = libbrk.Grid.from_array(a)
    del a
    import gc
    gc.collect()
    np.testing.assert_array_equal(g.to_array(), expected)


@pytest.mark.parametrize("make", [
    lambda a: np.ascontiguousarray(a),
    lambda a: np.asfortranarray(a),
    lambda a: np.ascontiguousarray(a.T).T,       # Fortran by transposition
    lambda a: np.pad(a, ((3, 4), (5, 6)))[3:-4, 5:-6],   # padded rows
    lambda a: np.repeat(np.repeat(a, 2, 0), 3, 1)[::2, ::3],   # strided
    lambda a: a[::-1, ::-1].copy()[::-1, ::-1],  # negative strides
    lambda a: np.asfortranarray(a[::-1, :])[::-1, :],  # F + negative rows
])
def test_grid_from_array_layouts_equal_c_order(plan, make):
    v = make(plan)
    np.testing.assert_array_equal(v, plan)
    g = libbrk.Grid.from_array(v)
    assert not g.copied
    lo = min(0, *(s * (n - 1) for s, n in zip(v.strides, v.shape)))
    assert v.ctypes.data + lo <= g._address
    assert g._address == v.ctypes.data
    np.testing.assert_array_equal(g.to_array(), codes(plan))
    np.testing.assert_array_equal(libbrk.dt_manhattan(v),
                                  libbrk.dt_manhattan(plan))


def test_grid_from_array_bool_is_wrapped(plan):
    b = plan.astype(bool)
    g = libbrk.Grid.from_array(b)
    assert not g.copied and g.array is b
    assert g._address == b.ctypes.data
    np.testing.assert_array_equal(g.to_array(), codes(plan))


def test_grid_from_array_read_only_array(plan):
    a = plan.copy()
    a.setflags(write=False)
    g = libbrk.Grid.from_array(a)
    assert g.occupied == int(np.count_nonzero(plan))


@pytest.mark.parametrize("dtype", [np.int32, np.float64, np.uint16,
                                   np.float32, np.int64])
def test_grid_from_array_other_dtypes_are_converted(plan, dtype):
    a = plan.astype(dtype) * 7
    g = libbrk.Grid.from_array(a)
    assert g.copied                           # documented: a copy
    np.testing.assert_array_equal(g.to_array(), codes(plan))


def test_grid_from_array_codes(plan):
    a = plan.copy()
    a[0:3, :] = libbrk.CELL_UNKNOWN
    g = libbrk.Grid.from_array(a, nonzero=False)
    np.testing.assert_array_equal(g.to_array(), a)
    assert g.counts["unknown"] == 3 * a.shape[1]
    assert sum(g.counts.values()) == a.size
    # nonzero=True turns unknown (2) into occupied
    assert libbrk.Grid.from_array(a).count(libbrk.CELL_UNKNOWN) == 0


def test_grid_from_array_bad_codes_raise(plan):
    a = plan.copy()
    a[3, 3] = 7
    with pytest.raises(libbrk.InvalidArgument):
        libbrk.Grid.from_array(a, nonzero=False)
    with pytest.raises(ValueError):
        libbrk.Grid.from_array(a.astype(float), nonzero=False)


def test_grid_from_array_metadata(plan):
    g = libbrk.Grid.from_array(plan, resolution=0.05, origin=(-1.5, 2.0,
                                                              0.25))
    assert g.resolution == 0.05
    assert g.origin == (-1.5, 2.0, 0.25)
    with pytest.raises(ValueError):
        libbrk.Grid.from_array(plan, resolution=float("nan"))
    with pytest.raises(ValueError):
        libbrk.Grid.from_array(plan, resolution=-1.0)


@pytest.mark.parametrize("bad, exc", [
    (np.zeros((0, 5), np.uint8), ValueError),
    (np.zeros((4, 0), np.uint8), ValueError),
    (np.zeros((3,), np.uint8), ValueError),
    (np.zeros((2, 3, 4), np.uint8), ValueError),
    (np.array([[1.0, np.nan], [0.0, 0.0]]), ValueError),
    (np.array([[1.0, np.inf], [0.0, 0.0]]), ValueError),
    (np.array([["a", "b"]]), TypeError),
])
def test_grid_from_array_bad_input_raises(bad, exc):
    with pytest.raises(exc):
        libbrk.Grid.from_array(bad)


def test_grid_lists_are_accepted():
    g = libbrk.Grid.from_array([[0, 1, 0], [0, 0, 1]])
    assert g.shape == (2, 3) and g.occupied == 2


def test_grid_constructor_is_private():
    with pytest.raises(TypeError):
        libbrk.Grid()


def test_grid_new_set_copy_transform():
    g = libbrk.Grid.new(6, 4)
    assert g.shape == (4, 6) and g.counts["free"] == 24
    g.set(2, 1, libbrk.CELL_OCCUPIED)
    assert g.get(2, 1) == libbrk.CELL_OCCUPIED
    with pytest.raises(IndexError):
        g.get(6, 0)
    with pytest.raises(libbrk.OutOfRange):
        g.set(9, 9, libbrk.CELL_OCCUPIED)
    c = g.copy()
    c.set(0, 0, libbrk.CELL_UNKNOWN)
    assert g.get(0, 0) == libbrk.CELL_FREE
    t = g.transform((0.0, 1.0, 2.0))
    assert t.get(3, 3) == libbrk.CELL_OCCUPIED
    wrapped = libbrk.Grid.from_array(np.zeros((3, 3), np.uint8))
    with pytest.raises(libbrk.NotSupported):
        wrapped.set(0, 0, libbrk.CELL_OCCUPIED)


def test_grid_walls():
    # a free room in unknown space, one occupied cell in its middle: the
    # unknown cells with a free 4-neighbour become occupied (the room's
    # outline, without its corners), nothing else changes
    a = np.full((6, 7), libbrk.CELL_UNKNOWN, np.uint8)
    a[1:5, 1:6] = libbrk.CELL_FREE
    a[2, 3] = libbrk.CELL_OCCUPIED
    g = libbrk.Grid.from_array(a, nonzero=False, resolution=0.05,
                               origin=(1.0, 2.0, 0.5))
    w = g.walls()
    want = a.copy()
    free = a == libbrk.CELL_FREE
    near = np.zeros_like(free)
    near[1:, :] |= free[:-1, :]
    near[:-1, :] |= free[1:, :]
    near[:, 1:] |= free[:, :-1]
    near[:, :-1] |= free[:, 1:]
    want[(a == libbrk.CELL_UNKNOWN) & near] = libbrk.CELL_OCCUPIED
    np.testing.assert_array_equal(w.to_array(), want)
    assert w.occupied == 1 + 2 * (4 + 5)
    assert w.counts["unknown"] == 4          # the corners
    np.testing.assert_array_equal(g.to_array(), a)   # g is unchanged
    assert w.resolution == 0.05 and w.origin == (1.0, 2.0, 0.5)
    assert w.writable and not g.writable
    w.set(0, 0, libbrk.CELL_FREE)
    assert g.get(0, 0) == libbrk.CELL_UNKNOWN
    # a map without unknown cells is its own walls
    plain = libbrk.Grid.from_array(np.eye(4, dtype=np.uint8))
    np.testing.assert_array_equal(plain.walls().to_array(),
                                  plain.to_array())


def test_read_map_example(example_map):
    g = libbrk.read_map(example_map)
    assert g.resolution == pytest.approx(0.05)
    assert g.origin == pytest.approx((-10.0, -10.0, 0.0))
    assert g.occupied > 0
    arr = g.to_array()
    assert arr.dtype == np.uint8 and arr.shape == g.shape
    assert set(np.unique(arr)) <= {0, 1, 2}
    assert int((arr == 1).sum()) == g.occupied


def test_read_map_missing_file_raises(tmp_path):
    path = str(tmp_path / "nope.pgm")
    with pytest.raises(libbrk.BrkIOError) as e:
        libbrk.read_map(path)
    assert isinstance(e.value, OSError)
    assert path in str(e.value) and e.value.name == "io"
    assert e.value.strerror == "input/output error"


def test_read_map_garbage_raises_format_error(tmp_path):
    p = tmp_path / "junk.pgm"
    p.write_bytes(b"P5\n12 nonsense\n")
    with pytest.raises(libbrk.FormatError):
        libbrk.read_map(p)


def test_read_map_bad_path_types():
    with pytest.raises(TypeError):
        libbrk.read_map(42)
    with pytest.raises(ValueError):
        libbrk.read_map("a\0b")


def test_read_map_max_cells_parameter(tmp_path, plan):
    p = str(tmp_path / "m.pgm")
    write_pgm(p, plan)
    with pytest.raises(libbrk.TooLarge):
        libbrk.read_map(p, max_cells=100)


def test_write_read_round_trip(tmp_path, plan):
    a = plan.copy()
    a[0:2, :] = libbrk.CELL_UNKNOWN
    g = libbrk.Grid.from_array(a, nonzero=False, resolution=0.1,
                               origin=(1.0, 2.0, 0.0))
    exts = [".pgm", ".yaml"] + ([".png"] if libbrk.has_png() else [])
    for ext in exts:
        p = str(tmp_path / ("m" + ext))
        g.write(p)
        back = libbrk.read_map(p)
        np.testing.assert_array_equal(back.to_array(), a)
        if ext == ".yaml":
            assert back.resolution == pytest.approx(0.1)
            assert back.origin[:2] == pytest.approx((1.0, 2.0))
    with pytest.raises(ValueError):
        g.write(str(tmp_path / "m.txt"))
    sub = tmp_path / "sub"
    sub.mkdir()
    g.write(str(sub / "n.yaml"))              # image beside the YAML
    assert sorted(os.listdir(sub))[1] == "n.yaml"
    np.testing.assert_array_equal(libbrk.read_map(str(sub / "n.yaml"))
                                  .to_array(), a)


def png_row_filters(path: str) -> list:
    """The filter type byte of each row of an 8-bit grey, non-interlaced
    PNG (libbrk's map images)."""
    with open(path, "rb") as f:
        data = f.read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width = 8, b"", 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            width, _, depth, ctype, _, _, interlace = struct.unpack(
                ">IIBBBBB", body)
            assert (depth, ctype, interlace) == (8, 0, 0)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    return [raw[i] for i in range(0, len(raw), width + 1)]


@pytest.mark.skipif(not libbrk.has_png(), reason="built without libpng")
def test_written_map_png_rows_are_unfiltered(tmp_path, plan):
    # A map image holds three grey values in long runs: PNG's row filters
    # make it larger and its decoding up to twice as slow, so libbrk
    # writes every row unfiltered (libpng would choose per row).
    a = plan.copy()
    a[0:30, :] = libbrk.CELL_UNKNOWN
    a[60:, 70:] = libbrk.CELL_UNKNOWN
    g = libbrk.Grid.from_array(a, nonzero=False, resolution=0.05)
    g.write(str(tmp_path / "m.png"))
    g.write(str(tmp_path / "y.yaml"))
    for name in ("m.png", "y.png"):
        filters = png_row_filters(str(tmp_path / name))
        assert len(filters) == a.shape[0]
        assert set(filters) == {0}, name
        np.testing.assert_array_equal(
            libbrk.read_map(str(tmp_path / name)).to_array(), a)


def test_nav2_trap_warns(tmp_path):
    img = np.full((20, 30), 254, np.uint8)
    img[5:15, 5:25] = 205
    img[0, :] = 0
    with open(tmp_path / "m.pgm", "wb") as f:
        f.write(b"P5\n30 20\n255\n" + img.tobytes())
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n")
    with pytest.warns(libbrk.BrkWarning, match="205"):
        g = libbrk.read_map(str(tmp_path / "m.yaml"))
    assert g.count(libbrk.CELL_UNKNOWN) == 0


def test_array_protocol(plan):
    g = libbrk.Grid.from_array(plan)
    np.testing.assert_array_equal(np.asarray(g), codes(plan))
    assert "Grid" in repr(g)


def test_write_image_16bit(tmp_path):
    px = (np.arange(12, dtype=np.uint16).reshape(3, 4) * 5000)
    libbrk.write_image(str(tmp_path / "x.pgm"), px)
    data = (tmp_path / "x.pgm").read_bytes()
    assert data.startswith(b"P5")
    with pytest.raises(TypeError):
        libbrk.write_image(str(tmp_path / "y.pgm"), px.astype(np.float32))


def test_warning_points_at_the_caller(tmp_path, plan):
    img = np.where(plan != 0, 0, 254).astype(np.uint8)
    img[60:100, 70:100] = 205
    with open(tmp_path / "m.pgm", "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (img.shape[1], img.shape[0]))
        f.write(img.tobytes())
    (tmp_path / "m.yaml").write_text(
        "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n")
    import warnings
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        libbrk.read_map(str(tmp_path / "m.yaml"))
        libbrk.analyze(str(tmp_path / "m.yaml"), str(tmp_path / "m.yaml"))
    trap = [x for x in w if issubclass(x.category, libbrk.BrkWarning)]
    assert len(trap) == 3                     # one per file read
    assert all(x.filename == __file__ for x in trap)
    with warnings.catch_warnings():
        warnings.simplefilter("error", libbrk.BrkWarning)
        with pytest.raises(libbrk.BrkWarning):
            libbrk.read_map(str(tmp_path / "m.yaml"))


def test_grid_from_broadcast_and_bytes_arrays():
    row = np.array([0, 1, 0, 0, 1], np.uint8)
    b = np.broadcast_to(row, (4, 5))          # row stride 0
    g = libbrk.Grid.from_array(b)
    assert not g.copied and g._address == b.ctypes.data
    np.testing.assert_array_equal(g.to_array(), np.tile(row, (4, 1)))
    np.testing.assert_array_equal(libbrk.dt_manhattan(b),
                                  np.tile([1, 0, 1, 1, 0], (4, 1)))
    raw = bytes([0, 1, 2, 0, 0, 1])           # read-only memory
    a = np.frombuffer(raw, np.uint8).reshape(2, 3)
    g = libbrk.Grid.from_array(a, nonzero=False)
    assert not g.copied and g.counts == {"free": 3, "occupied": 2,
                                         "unknown": 1}


def test_grid_over_max_cells_raises():
    ctx = libbrk.Context(max_cells=50)
    with pytest.raises(libbrk.TooLarge):
        libbrk.Grid.from_array(np.zeros((10, 10), np.uint8), context=ctx)
