"""Context, parameters, errors, version."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import libbrk


def test_version_and_build():
    assert libbrk.__version__.count(".") == 2
    assert libbrk.version_info[0] == libbrk.BUILT_MAJOR
    assert libbrk.build_mode in ("system", "vendored")
    assert isinstance(libbrk.has_png(), bool)


def test_parameters_listing():
    ps = libbrk.parameters()
    names = [p.name for p in ps]
    assert len(names) == len(set(names)) > 20
    for p in ps:
        assert p.lower <= p.default <= p.upper
        assert p.description
    ctx = libbrk.Context()
    assert ctx.params() == {p.name: (int(p.default) if p.integer
                                     else p.default) for p in ps}


def test_context_set_get_reset():
    ctx = libbrk.Context(seed=5, dist_max=7)
    assert ctx.seed == 5 and ctx.get("dist_max") == 7
    assert isinstance(ctx.get("dist_max"), int)
    ctx.set("c_lock", 0.5)
    assert ctx.get("c_lock") == 0.5
    ctx.update({"c_lock": 2.0}, dist_max=3)
    assert ctx.get("c_lock") == 2.0 and ctx.get("dist_max") == 3
    ctx.seed = 2**64 - 1
    assert ctx.seed == 2**64 - 1
    ctx.reset()
    assert ctx.get("dist_max") == 10 or ctx.get("dist_max") == [
        p.default for p in libbrk.parameters() if p.name == "dist_max"][0]
    assert ctx.seed == 2**64 - 1


def test_unknown_parameter_raises_type_error():
    ctx = libbrk.Context()
    with pytest.raises(libbrk.UnknownParameter) as e:
        ctx.set("no_such_param", 1)
    assert isinstance(e.value, TypeError)
    assert isinstance(e.value, libbrk.BrkError)
    assert "no_such_param" in str(e.value)
    with pytest.raises(TypeError):
        ctx.get("no_such_param")
    with pytest.raises(TypeError):
        libbrk.Context(bogus=1)
    with pytest.raises(TypeError):
        libbrk.read_map("x.pgm", bogus=3)


@pytest.mark.parametrize("name, value", [
    ("dist_max", float("nan")),
    ("dist_max", 0),
    ("dist_max", 2.5),
    ("min_confidence", 1.5),
    ("c_lock", float("inf")),
])
def test_bad_parameter_value_raises(name, value):
    ctx = libbrk.Context()
    before = ctx.get(name)
    with pytest.raises(libbrk.OutOfRange) as e:
        ctx.set(name, value)
    assert isinstance(e.value, ValueError)
    assert name in str(e.value)
    assert ctx.get(name) == before            # left unchanged


def test_parameter_value_types():
    ctx = libbrk.Context()
    with pytest.raises(TypeError):
        ctx.set("c_lock", "1.0")
    with pytest.raises(TypeError):
        ctx.set("c_lock", True)
    ctx.set("c_lock", np.float32(0.25))
    assert ctx.get("c_lock") == 0.25


@pytest.mark.parametrize("seed, exc", [(-1, ValueError), (2**64, ValueError),
                                       (1.5, TypeError), ("1", TypeError)])
def test_bad_seed_raises(seed, exc):
    with pytest.raises(exc):
        libbrk.Context(seed)


def test_call_params_do_not_stick_to_a_context(tmp_path, plan):
    from conftest import write_pgm
    path = str(tmp_path / "m.pgm")
    write_pgm(path, plan)
    ctx = libbrk.Context(seed=3, dist_max=5)
    libbrk.read_map(path, context=ctx, dist_max=9, max_cells=10**6)
    assert ctx.get("dist_max") == 5 and ctx.seed == 3
    assert ctx.get("max_cells") == [p.default for p in libbrk.parameters()
                                    if p.name == "max_cells"][0]
    with pytest.raises(libbrk.OutOfRange):
        libbrk.read_map(path, context=ctx, c_lock=0.5,
                        dist_max=float("nan"))
    assert ctx.get("c_lock") == 1.0 and ctx.get("dist_max") == 5
    with pytest.raises(libbrk.TooLarge):
        libbrk.read_map(path, context=ctx, max_cells=10)
    libbrk.read_map(path, context=ctx)        # the limit did not stick
    with pytest.raises(TypeError):
        libbrk.read_map(path, bogus=1)
    with pytest.raises(TypeError):
        libbrk.dt_manhattan(np.eye(4), context="nope")


def test_error_hierarchy():
    st = {c: getattr(libbrk.lib, c) for c in dir(libbrk.lib)
          if c.startswith("BRK_E_")}
    pairs = {
        "BRK_E_INVALID_ARGUMENT": (libbrk.InvalidArgument, ValueError),
        "BRK_E_NO_MEMORY": (libbrk.NoMemory, MemoryError),
        "BRK_E_IO": (libbrk.BrkIOError, OSError),
        "BRK_E_FORMAT": (libbrk.FormatError, ValueError),
        "BRK_E_SIZE_MISMATCH": (libbrk.SizeMismatch, ValueError),
        "BRK_E_NOT_SUPPORTED": (libbrk.NotSupported, NotImplementedError),
        "BRK_E_REJECTED": (libbrk.RegistrationRejected, libbrk.BrkError),
        "BRK_E_INTERNAL": (libbrk.InternalError, RuntimeError),
        "BRK_E_TOO_LARGE": (libbrk.TooLarge, ValueError),
        "BRK_E_UNKNOWN_PARAM": (libbrk.UnknownParameter, TypeError),
        "BRK_E_OUT_OF_RANGE": (libbrk.OutOfRange, ValueError),
        "BRK_E_EMPTY": (libbrk.EmptyGrid, ValueError),
        "BRK_E_RESOLUTION": (libbrk.ResolutionMismatch, ValueError),
    }
    assert set(pairs) == set(st)
    from libbrk._core import _error
    for cname, (cls, base) in pairs.items():
        e = _error(st[cname], "detail here")
        assert type(e) is cls and isinstance(e, base)
        assert isinstance(e, libbrk.BrkError)
        assert e.status == st[cname] and e.detail == "detail here"
        assert str(e).startswith("detail here (")
        assert e.name == libbrk.ffi.string(
            libbrk.lib.brk_status_name(st[cname])).decode()
        back = pickle.loads(pickle.dumps(e))
        assert type(back) is cls and str(back) == str(e)
    unknown = _error(999)
    assert type(unknown) is libbrk.BrkError and unknown.name == "unknown"


def test_last_error_is_kept_on_the_context(tmp_path):
    ctx = libbrk.Context()
    with pytest.raises(libbrk.BrkIOError):
        libbrk.read_map(str(tmp_path / "missing.png"), context=ctx)
    assert "missing.png" in ctx.last_error
    assert "Context" in repr(ctx)


def test_pose_helpers():
    p = libbrk.Pose(math.pi / 2, 1.0, 2.0)
    assert p.theta_deg == pytest.approx(90.0)
    assert tuple(p) == (math.pi / 2, 1.0, 2.0)
