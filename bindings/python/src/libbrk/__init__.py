"""libbrk: map brokenness of 2D occupancy grid maps, from Python.

A binding (cffi, API mode) of the libbrk C library, which implements
A. Birk's "A Quantitative Assessment of Structural Errors in Grid Maps":
given an occupancy grid map and a reference, find the partitions of the map
that are each locally consistent with the reference but rotated or shifted
against each other, and report the degree of brokenness n_BN, each
partition's size and transform, and T_G.

    >>> import libbrk
    >>> report = libbrk.analyze("reference.yaml", "map.yaml", seed=1)
    >>> report.verdict, report.n_bn, report.t_global, report.labels.shape

``verdict`` is "ok", "partial" or "no_match"; on "no_match" (no part of the
map matches the reference) ``n_bn`` and ``t_global`` are None.

Main entry points: :func:`read_map`, :meth:`Grid.from_array` (zero-copy
over numpy arrays), :func:`dt_manhattan`, :func:`register`,
:func:`analyze`, :func:`perturb`, :class:`Context`, :func:`parameters`.
Errors are :class:`BrkError` subclasses; library warnings are
:class:`BrkWarning`.  The C API itself is reachable as ``libbrk.lib`` and
``libbrk.ffi`` (cffi objects) for what the Python layer does not cover.
"""

from ._brk import ffi, lib

#: Major version of the libbrk header this extension was compiled against.
BUILT_MAJOR: int = int(lib.BRK_VERSION_MAJOR)
_runtime = int(lib.brk_version_number())
if _runtime // 10000 != BUILT_MAJOR:
    raise ImportError(
        "libbrk: the C library that runs is %s (major %d) but this binding "
        "was built for major %d; rebuild the binding (pip install "
        "--force-reinstall ./bindings/python)"
        % (ffi.string(lib.brk_version_string()).decode(), _runtime // 10000,
           BUILT_MAJOR)
    )

from ._core import *  # noqa: E402,F401,F403
from ._core import __all__ as _core_all  # noqa: E402

#: "MAJOR.MINOR.PATCH" of the C library that runs (brk_version_string).
__version__: str = ffi.string(lib.brk_version_string()).decode()
#: (MAJOR, MINOR, PATCH) of the C library that runs.
version_info = (_runtime // 10000, _runtime // 100 % 100, _runtime % 100)
#: "system" (an installed libbrk found by pkg-config) or "vendored" (the C
#: sources compiled into the extension).
build_mode: str = ffi.string(lib.libbrk_py_build_mode()).decode()

__all__ = list(_core_all) + ["ffi", "lib", "BUILT_MAJOR", "__version__",
                             "version_info", "build_mode"]
