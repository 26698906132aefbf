"""The Pythonic layer over the cffi module ``libbrk._brk``.

Everything public here is re-exported by :mod:`libbrk`; see its help for an
overview.  Conventions shared by every function:

- Arrays are ``(H, W)`` = ``(rows, columns)``; cell ``(x, y)`` of the C API
  is ``array[y, x]``.  Angles are radians (``*_deg`` attributes give
  degrees), translations cells, exactly as in the C API.
- ``ref``/``map`` arguments accept a :class:`Grid`, a 2-D numpy array
  (nonzero = occupied) or a path to a map file (ROS YAML, PNG, PGM).
- ``seed=None`` means the context's seed (0 for the fresh context a call
  makes when ``context`` is not given).  Keyword parameters (``**params``)
  are the names of ``brk params`` / :func:`parameters`; they apply to that
  call only.  An unknown name raises :class:`UnknownParameter` (a
  ``TypeError``, as for any unexpected keyword), a bad value
  :class:`OutOfRange` (a ``ValueError``).
- Failures raise a :class:`BrkError` subclass chosen by the C status, whose
  message joins ``brk_strerror`` and the context's ``brk_ctx_last_error``.
- Warnings of the library (for example the nav2 205/0.25 trap) are issued
  with :func:`warnings.warn` as :class:`BrkWarning` once the call returns;
  progress messages go to the :mod:`logging` logger ``"libbrk"``.
- cffi releases the GIL during every C call.  A :class:`Context` holds a
  lock, so one context may be shared by threads (their calls then take
  turns); separate contexts run in parallel.
"""

from __future__ import annotations

import logging
import math
import numbers
import operator
import os
import threading
import warnings
from dataclasses import dataclass
from typing import (
    Any,
    Dict,
    List,
    Optional,
    Sequence,
    Tuple,
    Union,
)

import numpy as np

from ._brk import ffi, lib

__all__ = [
    "BrkError",
    "InvalidArgument",
    "NoMemory",
    "BrkIOError",
    "FormatError",
    "SizeMismatch",
    "NotSupported",
    "RegistrationRejected",
    "InternalError",
    "TooLarge",
    "UnknownParameter",
    "OutOfRange",
    "EmptyGrid",
    "ResolutionMismatch",
    "BrkWarning",
    "Context",
    "Grid",
    "Pose",
    "Hypothesis",
    "Registration",
    "Partition",
    "Round",
    "Report",
    "Scenario",
    "ParamInfo",
    "parameters",
    "read_map",
    "dt_manhattan",
    "register",
    "analyze",
    "perturb",
    "perturb_carmen",
    "write_image",
    "has_png",
    "DT_INFINITY",
    "LABEL_NONE",
    "LABEL_UNASSIGNED",
    "CELL_FREE",
    "CELL_OCCUPIED",
    "CELL_UNKNOWN",
]

_logger = logging.getLogger("libbrk")

#: Value of :func:`dt_manhattan` where no occupied cell exists (uint32 max).
DT_INFINITY: int = int(lib.BRK_DT_INFINITY)
#: Label of a cell that is not an occupied cell of the map.
LABEL_NONE: int = int(lib.BRK_LABEL_NONE)
#: Label of an occupied cell that belongs to no partition.
LABEL_UNASSIGNED: int = int(lib.BRK_LABEL_UNASSIGNED)
#: Cell codes of :meth:`Grid.to_array` (``brk_cell``).
CELL_FREE: int = int(lib.BRK_CELL_FREE)
CELL_OCCUPIED: int = int(lib.BRK_CELL_OCCUPIED)
CELL_UNKNOWN: int = int(lib.BRK_CELL_UNKNOWN)

PathLike = Union[str, bytes, "os.PathLike[str]", "os.PathLike[bytes]"]
MapLike = Union["Grid", np.ndarray, PathLike, Sequence[Sequence[Any]]]
PoseLike = Union["Pose", Tuple[float, float, float], Sequence[float]]


# ---------------------------------------------------------------- errors --


class BrkError(Exception):
    """A libbrk call failed.

    Attributes: ``status`` (the ``brk_status`` code), ``name`` (its
    ``brk_status_name``, e.g. ``"io"``), ``strerror`` (``brk_strerror``)
    and ``detail`` (the context's last error message, naming the file or
    argument; may be empty).  ``str(e)`` is ``"detail (strerror)"``.
    """

    status: int
    name: str
    strerror: str
    detail: str

    def __init__(self, status: int, detail: str = "") -> None:
        strerror = _cstr(lib.brk_strerror(int(status)))
        text = "%s (%s)" % (detail, strerror) if detail else strerror
        super().__init__(text)
        # after Exception.__init__: OSError's own __init__ resets strerror
        self.status = int(status)
        self.name = _cstr(lib.brk_status_name(self.status))
        self.strerror = strerror
        self.detail = detail

    def __reduce__(self):  # picklable despite the custom __init__
        return (type(self), (self.status, self.detail))


class InvalidArgument(BrkError, ValueError):
    """BRK_E_INVALID_ARGUMENT: a bad argument (also a ``ValueError``)."""


class NoMemory(BrkError, MemoryError):
    """BRK_E_NO_MEMORY: an allocation failed (also a ``MemoryError``)."""


class BrkIOError(BrkError, OSError):  # type: ignore[misc]
    """BRK_E_IO: a file could not be opened, read or written (an
    ``OSError``; ``errno`` is not set, the C library reports the cause in
    the message)."""


class FormatError(BrkError, ValueError):
    """BRK_E_FORMAT: a file is malformed, truncated or not a map."""


class SizeMismatch(BrkError, ValueError):
    """BRK_E_SIZE_MISMATCH: buffer or grid sizes do not fit."""


class NotSupported(BrkError, NotImplementedError):
    """BRK_E_NOT_SUPPORTED: a feature not built in (e.g. PNG without
    libpng) or not applicable (e.g. writing into a wrapped grid)."""


class RegistrationRejected(BrkError):
    """BRK_E_REJECTED: the registration was judged unreliable.

    ``registration`` holds the rejected :class:`Registration` (pose,
    scores, ``reason``).  :func:`register` raises it unless
    ``accept_rejected=True``.
    """

    registration: Optional["Registration"]

    def __init__(
        self,
        status: int,
        detail: str = "",
        registration: Optional["Registration"] = None,
    ) -> None:
        super().__init__(status, detail)
        self.registration = registration

    def __reduce__(self):
        return (type(self), (self.status, self.detail, self.registration))


class InternalError(BrkError, RuntimeError):
    """BRK_E_INTERNAL: a bug in libbrk; please report it."""


class TooLarge(BrkError, ValueError):
    """BRK_E_TOO_LARGE: a grid over the ``max_cells`` limit."""


class UnknownParameter(BrkError, TypeError):
    """BRK_E_UNKNOWN_PARAM: no parameter of that name.  A ``TypeError``,
    like any unexpected keyword argument in Python."""


class OutOfRange(BrkError, ValueError):
    """BRK_E_OUT_OF_RANGE: a value outside its bounds, NaN, a fraction for
    an integer parameter, or an index past the end."""


class EmptyGrid(BrkError, ValueError):
    """BRK_E_EMPTY: a grid without any occupied cell."""


class ResolutionMismatch(BrkError, ValueError):
    """BRK_E_RESOLUTION: reference and map resolutions differ."""


class BrkWarning(UserWarning):
    """A warning of the C library, e.g. the nav2 205/0.25 trap."""


_STATUS_TO_EXCEPTION: Dict[int, type] = {
    int(lib.BRK_E_INVALID_ARGUMENT): InvalidArgument,
    int(lib.BRK_E_NO_MEMORY): NoMemory,
    int(lib.BRK_E_IO): BrkIOError,
    int(lib.BRK_E_FORMAT): FormatError,
    int(lib.BRK_E_SIZE_MISMATCH): SizeMismatch,
    int(lib.BRK_E_NOT_SUPPORTED): NotSupported,
    int(lib.BRK_E_REJECTED): RegistrationRejected,
    int(lib.BRK_E_INTERNAL): InternalError,
    int(lib.BRK_E_TOO_LARGE): TooLarge,
    int(lib.BRK_E_UNKNOWN_PARAM): UnknownParameter,
    int(lib.BRK_E_OUT_OF_RANGE): OutOfRange,
    int(lib.BRK_E_EMPTY): EmptyGrid,
    int(lib.BRK_E_RESOLUTION): ResolutionMismatch,
}


def _cstr(p: Any) -> str:
    if p == ffi.NULL:
        return ""
    return ffi.string(p).decode("utf-8", errors="replace")


def _error(status: int, detail: str = "") -> BrkError:
    cls = _STATUS_TO_EXCEPTION.get(int(status), BrkError)
    return cls(status, detail)


# ------------------------------------------------------------ callbacks --


@ffi.def_extern()
def libbrk_py_log(userdata: Any, level: int, message: Any) -> None:
    """Receives brk_ctx_set_log messages; queues them on the context.

    Runs inside a C call (with the GIL retaken by cffi): it only records,
    and the context turns the records into warnings after the call.  It
    must never raise.
    """
    try:
        queue = ffi.from_handle(userdata)
        queue.append((int(level), _cstr(message)))
    except BaseException:  # pragma: no cover - never raise into C
        pass


# ------------------------------------------------------------- helpers --


def _seed_value(seed: Any) -> int:
    try:
        s = operator.index(seed)
    except TypeError:
        raise TypeError("seed must be an integer, not %r" % (seed,)) from None
    if not 0 <= s < 2**64:
        raise ValueError("seed must be in [0, 2**64), got %d" % s)
    return s


def _real(name: str, value: Any) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, numbers.Real
    ):
        raise TypeError("%s must be a real number, not %r" % (name, value))
    return float(value)


def _path_bytes(path: Any) -> bytes:
    try:
        b = os.fsencode(path)
    except TypeError:
        raise TypeError(
            "a path must be str, bytes or os.PathLike, not %s"
            % type(path).__name__
        ) from None
    if b"\0" in b:
        raise ValueError("a path must not contain NUL bytes: %r" % (path,))
    if not b:
        raise ValueError("empty path")
    return b


def _is_path(obj: Any) -> bool:
    return isinstance(obj, (str, bytes, os.PathLike))


class _BaseBuffer:
    """Exposes the memory of a (possibly strided) array from its lowest
    address as a flat byte buffer, keeping the array alive."""

    __slots__ = ("array", "__array_interface__")

    def __init__(self, low: np.ndarray) -> None:
        self.array = low
        span = low.itemsize + sum(
            (n - 1) * abs(s) for n, s in zip(low.shape, low.strides)
        )
        self.__array_interface__ = {
            "shape": (span,),
            "typestr": "|u1",
            "data": (low.__array_interface__["data"][0],
                     not low.flags.writeable),
            "strides": None,
            "version": 3,
        }


def _flat_bytes(a: np.ndarray) -> Tuple[np.ndarray, int]:
    """The bytes that `a` spans (any strides, also negative or zero) as a
    1-D C-contiguous uint8 array sharing a's memory, and the byte offset
    of ``a[0, ..., 0]`` in it.  No copy is made; the result keeps `a`
    alive."""
    flip = tuple(
        slice(None, None, -1) if s < 0 else slice(None) for s in a.strides
    )
    low = a[flip]
    offset = sum((n - 1) * -s for n, s in zip(a.shape, a.strides) if s < 0)
    flat = np.asarray(_BaseBuffer(low))
    return flat, offset


def _out_pointer(out: np.ndarray, ctype: str) -> Tuple[Any, int, int, int]:
    """(pointer to out[0, 0], element count spanned, row and column
    strides in elements) for an output array with non-negative strides."""
    item = out.itemsize
    rs, cs = out.strides
    if rs < 0 or cs < 0 or rs % item or cs % item:
        raise ValueError(
            "out must have non-negative strides that are multiples of its "
            "item size, got %r" % (out.strides,)
        )
    if not out.flags.writeable:
        raise ValueError("out must be writeable")
    flat, offset = _flat_bytes(out)
    buf = ffi.from_buffer(ctype + "[]", flat, require_writable=True)
    count = flat.size // item
    return buf, count, rs // item, cs // item


def _json_text(fn: Any, *args: Any) -> str:
    n = fn(*args, ffi.NULL, 0)
    buf = ffi.new("char[]", n + 1)
    m = fn(*args, buf, n + 1)
    if m != n:  # pragma: no cover - the writers are deterministic
        raise InternalError(int(lib.BRK_E_INTERNAL), "JSON length changed")
    return ffi.string(buf, n).decode("utf-8")


# ------------------------------------------------------------- context --


class Context:
    """A libbrk context: seed, parameters, last error and a lock.

    ``Context(seed=0, **params)`` makes a context (``brk_ctx_new``) and
    sets the given parameters.  Pass it as ``context=`` to the functions
    to reuse parameters, or share it between threads: every call holds
    the context's lock (a re-entrant ``threading.RLock``) while it runs,
    because cffi releases the GIL and a ``brk_ctx`` must not be used by
    two threads at once.  Separate contexts run in parallel.

    The C context is freed when the object is garbage collected
    (``ffi.gc(ctx, brk_ctx_free)``); grids and results made with it keep
    it alive.
    """

    def __init__(self, seed: int = 0, **params: float) -> None:
        s = _seed_value(seed)
        p = ffi.new("brk_ctx **")
        st = lib.brk_ctx_new(p, s)
        if st != lib.BRK_OK:
            raise _error(st, "brk_ctx_new failed")
        self._ptr = ffi.gc(p[0], lib.brk_ctx_free)
        self._lock = threading.RLock()
        self._queue: List[Tuple[int, str]] = []
        self._handle = ffi.new_handle(self._queue)
        lib.brk_ctx_set_log(self._ptr, lib.libbrk_py_log, self._handle)
        for name, value in params.items():
            self.set(name, value)

    # -- seed and parameters
    @property
    def seed(self) -> int:
        """The seed every randomized operation starts its stream from."""
        with self._lock:
            return int(lib.brk_ctx_get_seed(self._ptr))

    @seed.setter
    def seed(self, value: int) -> None:
        s = _seed_value(value)
        with self._lock:
            lib.brk_ctx_seed(self._ptr, s)

    def set(self, name: str, value: float) -> None:
        """Sets parameter `name` (see :func:`parameters`).

        Raises :class:`UnknownParameter` (a ``TypeError``) for an unknown
        name and :class:`OutOfRange` (a ``ValueError``) for NaN, a value
        outside the bounds or a fraction given to an integer parameter.
        """
        if not isinstance(name, str):
            raise TypeError("parameter names are str, not %r" % (name,))
        v = _real(name, value)
        with self._lock:
            st = lib.brk_param_set_by_name(self._ptr, name.encode(), v)
            if st != lib.BRK_OK:
                raise self._failure(st, "parameter %r" % name)

    def get(self, name: str) -> float:
        """The value of parameter `name` (an ``int`` for integer
        parameters); :class:`UnknownParameter` for an unknown name."""
        if not isinstance(name, str):
            raise TypeError("parameter names are str, not %r" % (name,))
        out = ffi.new("double *")
        with self._lock:
            st = lib.brk_param_get_by_name(self._ptr, name.encode(), out)
            if st != lib.BRK_OK:
                raise self._failure(st, "parameter %r" % name)
        return _param_py_value(name, out[0])

    def update(self, params: Optional[Dict[str, float]] = None,
               **kw: float) -> None:
        """Sets several parameters, as :meth:`set` does for each."""
        for source in (params or {}), kw:
            for name, value in source.items():
                self.set(name, value)

    def reset(self) -> None:
        """Every parameter back to its default (the seed is kept)."""
        with self._lock:
            lib.brk_param_reset(self._ptr)

    def params(self) -> Dict[str, float]:
        """All parameters and their current values, in C enum order."""
        return {info.name: self.get(info.name) for info in parameters()}

    @property
    def last_error(self) -> str:
        """``brk_ctx_last_error``: details of the last failure, or ""."""
        with self._lock:
            return _cstr(lib.brk_ctx_last_error(self._ptr))

    def __repr__(self) -> str:
        return "<libbrk.Context seed=%d>" % self.seed

    # -- internals
    def _failure(self, status: int, what: str = "") -> BrkError:
        """The exception for `status`, with the context's message.  Call
        with the lock held, right after the failing call."""
        detail = _cstr(lib.brk_ctx_last_error(self._ptr))
        if not detail:
            detail = what
        return _error(status, detail)

    def _take_messages(self) -> List[Tuple[int, str]]:
        msgs = self._queue[:]
        del self._queue[:]
        return msgs


def _param_py_value(name: str, v: float) -> float:
    info = _PARAMS_BY_NAME.get(name)
    if info is not None and info.integer and math.isfinite(v):
        return int(v)
    return v


def _emit(messages: List[Tuple[int, str]], stacklevel: int) -> None:
    for level, text in messages:
        if level == lib.BRK_LOG_WARNING:
            warnings.warn(text, BrkWarning, stacklevel=stacklevel + 1)
        elif level == lib.BRK_LOG_INFO:
            _logger.info("%s", text)
        else:
            _logger.debug("%s", text)


class _Session:
    """The context of one public call: locked, with the call's seed and
    parameters applied and restored afterwards; warnings issued at the
    end.  ``with _Session(context, seed, params) as ctx: ...``"""

    __slots__ = ("ctx", "saved_seed", "saved", "owner")

    def __init__(self, context: Optional[Context], seed: Any,
                 params: Dict[str, Any]) -> None:
        if context is not None and not isinstance(context, Context):
            raise TypeError("context must be a libbrk.Context, not %r"
                            % (context,))
        self.owner = context is None
        self.ctx = Context(0) if context is None else context
        self.saved_seed: Optional[int] = None
        self.saved: List[Tuple[str, float]] = []
        s = None if seed is None else _seed_value(seed)
        for name, value in params.items():
            _real(name, value)
        self.ctx._lock.acquire()
        try:
            if s is not None:
                self.saved_seed = int(lib.brk_ctx_get_seed(self.ctx._ptr))
                lib.brk_ctx_seed(self.ctx._ptr, s)
            for name, value in params.items():
                if not self.owner:
                    self.saved.append((name, self.ctx.get(name)))
                self.ctx.set(name, value)
        except BaseException:
            self._restore()
            self.ctx._lock.release()
            raise

    def _restore(self) -> None:
        if self.owner:
            return
        for name, value in reversed(self.saved):
            lib.brk_param_set_by_name(self.ctx._ptr, name.encode(),
                                      float(value))
        if self.saved_seed is not None:
            lib.brk_ctx_seed(self.ctx._ptr, self.saved_seed)

    def __enter__(self) -> Context:
        return self.ctx

    def __exit__(self, *exc: Any) -> None:
        try:
            self._restore()
            messages = self.ctx._take_messages()
        finally:
            self.ctx._lock.release()
        # stack: warn <- _emit <- __exit__ <- public function <- caller
        _emit(messages, stacklevel=3)


# ----------------------------------------------------------- parameters --


@dataclass(frozen=True)
class ParamInfo:
    """One parameter of the C library (``brk_param_at`` and friends)."""

    name: str
    id: int
    default: float
    lower: float
    upper: float
    integer: bool
    description: str


def _load_params() -> List[ParamInfo]:
    out: List[ParamInfo] = []
    p = ffi.new("brk_param *")
    bounds = ffi.new("brk_bounds *")
    default = ffi.new("double *")
    i = 0
    while lib.brk_param_at(i, p) == lib.BRK_OK:
        pid = p[0]
        if lib.brk_param_bounds(pid, bounds, default) == lib.BRK_OK:
            out.append(
                ParamInfo(
                    name=_cstr(lib.brk_param_name(pid)),
                    id=int(pid),
                    default=float(default[0]),
                    lower=float(bounds.lower),
                    upper=float(bounds.upper),
                    integer=bool(lib.brk_param_is_integer(pid)),
                    description=_cstr(lib.brk_param_description(pid)),
                )
            )
        i += 1
    return out


_PARAMS: List[ParamInfo] = _load_params()
_PARAMS_BY_NAME: Dict[str, ParamInfo] = {p.name: p for p in _PARAMS}


def parameters() -> List[ParamInfo]:
    """Every parameter the functions accept as keywords, with bounds,
    default and one line of help, in C enum order (``brk params``)."""
    return list(_PARAMS)


def has_png() -> bool:
    """Whether the C library was built with PNG support (libpng)."""
    return bool(lib.brk_has_feature(lib.BRK_FEATURE_PNG))


# ----------------------------------------------------------------- grid --


class Grid:
    """An occupancy grid (``brk_grid``): free, occupied or unknown cells.

    Make one with :func:`read_map`, :meth:`Grid.from_array` (zero-copy
    over a numpy array), :meth:`Grid.new`, :meth:`copy`, :meth:`walls` or
    :meth:`transform`.  A grid is never modified by the library; grids
    may be shared between threads.
    """

    __slots__ = ("_ptr", "_ctx", "_keep", "_array", "_copied", "_address")
    _ptr: Any
    _ctx: "Context"
    _keep: Any
    _array: Optional[np.ndarray]
    _copied: bool
    _address: int

    def __init__(self) -> None:
        raise TypeError(
            "make grids with libbrk.read_map, Grid.from_array or Grid.new"
        )

    @classmethod
    def _adopt(cls, ptr: Any, ctx: Context, keep: Any = None,
               owned: bool = True) -> "Grid":
        g = object.__new__(cls)
        g._ptr = ffi.gc(ptr, lib.brk_grid_free) if owned else ptr
        g._ctx = ctx
        g._keep = keep
        g._array = None
        g._copied = False
        g._address = 0
        return g

    # -- construction
    @classmethod
    def new(cls, width: int, height: int, *,
            context: Optional[Context] = None) -> "Grid":
        """An owned, writable ``width`` x ``height`` grid, every cell
        free (``brk_grid_new``); set cells with :meth:`set`."""
        w = operator.index(width)
        h = operator.index(height)
        if w < 0 or h < 0:
            raise ValueError("width and height must be >= 0")
        with _Session(context, None, {}) as ctx:
            out = ffi.new("brk_grid **")
            st = lib.brk_grid_new(ctx._ptr, w, h, out)
            if st != lib.BRK_OK:
                raise ctx._failure(st, "Grid.new")
            return cls._adopt(out[0], ctx)

    @classmethod
    def from_array(
        cls,
        a: Any,
        *,
        resolution: float = 0.0,
        origin: Sequence[float] = (0.0, 0.0, 0.0),
        nonzero: bool = True,
        context: Optional[Context] = None,
    ) -> "Grid":
        """A grid over the 2-D array `a` (rows = y, columns = x).

        ``bool`` and ``uint8`` (also ``int8``) arrays are wrapped WITHOUT
        a copy (``ffi.from_buffer`` + ``brk_grid_wrap`` with the array's
        own strides: C- or Fortran-ordered, sliced, transposed, negative
        strides).  The grid keeps a reference to the array; the array
        must not be modified while the grid lives (the result of any call
        is undefined if it is).  Any other dtype is converted first, which
        is a copy: numbers must be finite (NaN raises ``ValueError``).

        With ``nonzero=True`` (the default) nonzero cells are occupied and
        zero cells free; with ``nonzero=False`` the values are cell codes
        ``CELL_FREE`` (0), ``CELL_OCCUPIED`` (1), ``CELL_UNKNOWN`` (2),
        anything else raises.  `resolution` is metres per cell (0 =
        unknown) and `origin` the ROS origin ``(x, y, yaw)`` of the
        bottom-left cell.
        """
        arr = np.asarray(a)
        if arr.ndim != 2:
            raise ValueError("a grid array must be 2-D, got shape %r"
                             % (arr.shape,))
        h, w = arr.shape
        if h == 0 or w == 0:
            raise ValueError("a grid array must not be empty, got shape %r"
                             % (arr.shape,))
        res = _real("resolution", resolution)
        if not math.isfinite(res) or res < 0:
            raise ValueError("resolution must be finite and >= 0, got %r"
                             % (resolution,))
        try:
            ox, oy, oyaw = (_real("origin", v) for v in origin)
        except ValueError:
            raise ValueError("origin must be (x, y, yaw)") from None
        copied = False
        if arr.dtype in (np.uint8, np.int8, np.bool_):
            data = arr if arr.dtype == np.uint8 else arr.view(np.uint8)
        elif arr.dtype.kind in "biuf":
            if arr.dtype.kind == "f" and not np.isfinite(arr).all():
                raise ValueError("grid array contains NaN or infinity")
            if nonzero:
                data = (arr != 0).view(np.uint8)
            else:
                if not np.isin(arr, (0, 1, 2)).all():
                    raise ValueError(
                        "with nonzero=False cells must be 0 (free), "
                        "1 (occupied) or 2 (unknown)")
                data = arr.astype(np.uint8)
            copied = True
        else:
            raise TypeError("cannot make a grid of dtype %s" % arr.dtype)
        flat, offset = _flat_bytes(data)
        buf = ffi.from_buffer("uint8_t[]", flat)
        ptr = ffi.cast("uint8_t *", buf) + offset
        rs, cs = data.strides
        flags = lib.BRK_WRAP_NONZERO if nonzero else lib.BRK_WRAP_CODES
        with _Session(context, None, {}) as ctx:
            out = ffi.new("brk_grid **")
            st = lib.brk_grid_wrap(ctx._ptr, ptr, w, h, rs, cs, flags, out)
            if st != lib.BRK_OK:
                raise ctx._failure(st, "Grid.from_array")
            g = cls._adopt(out[0], ctx, keep=(arr, data, flat, buf))
            for fn, args in ((lib.brk_grid_set_resolution, (res,)),
                             (lib.brk_grid_set_origin, (ox, oy, oyaw))):
                st = fn(g._ptr, *args)
                if st != lib.BRK_OK:
                    raise ctx._failure(st, "Grid.from_array metadata")
        g._array = arr
        g._copied = copied
        g._address = int(ffi.cast("uintptr_t", ptr))
        return g

    # -- shape and metadata
    @property
    def width(self) -> int:
        """Number of columns (x)."""
        return int(lib.brk_grid_width(self._ptr))

    @property
    def height(self) -> int:
        """Number of rows (y)."""
        return int(lib.brk_grid_height(self._ptr))

    @property
    def shape(self) -> Tuple[int, int]:
        """``(height, width)``, the shape of :meth:`to_array`."""
        return (self.height, self.width)

    @property
    def resolution(self) -> float:
        """Metres per cell; 0.0 when unknown."""
        return float(lib.brk_grid_resolution(self._ptr))

    @property
    def origin(self) -> Tuple[float, float, float]:
        """The ROS origin ``(x, y, yaw)``: pose of the bottom-left cell in
        metres and radians."""
        x = ffi.new("double *")
        y = ffi.new("double *")
        yaw = ffi.new("double *")
        lib.brk_grid_origin(self._ptr, x, y, yaw)
        return (float(x[0]), float(y[0]), float(yaw[0]))

    def count(self, cell: int) -> int:
        """Number of cells whose code is `cell` (``CELL_*``)."""
        return int(lib.brk_grid_count(self._ptr, cell))

    @property
    def counts(self) -> Dict[str, int]:
        """``{"free": n, "occupied": n, "unknown": n}``."""
        return {
            "free": self.count(CELL_FREE),
            "occupied": self.count(CELL_OCCUPIED),
            "unknown": self.count(CELL_UNKNOWN),
        }

    @property
    def occupied(self) -> int:
        """Number of occupied cells."""
        return self.count(CELL_OCCUPIED)

    @property
    def array(self) -> Optional[np.ndarray]:
        """The numpy array given to :meth:`from_array` (the very object,
        not a copy), or None for grids the library owns."""
        return self._array

    @property
    def copied(self) -> bool:
        """True when :meth:`from_array` had to convert (copy) the array
        because of its dtype; False when it wraps the array's memory."""
        return self._copied

    @property
    def writable(self) -> bool:
        """False for grids over numpy memory (read-only views)."""
        return self._array is None and self._keep is None

    # -- cells
    def get(self, x: int, y: int) -> int:
        """The cell code at column `x`, row `y`; IndexError outside."""
        xi, yi = operator.index(x), operator.index(y)
        if not (0 <= xi < self.width and 0 <= yi < self.height):
            raise IndexError("cell (%d, %d) outside a %dx%d grid"
                             % (xi, yi, self.width, self.height))
        return int(lib.brk_grid_get(self._ptr, xi, yi))

    def set(self, x: int, y: int, cell: int) -> None:
        """Sets a cell of an owned grid (``brk_grid_set``); grids over
        numpy memory raise :class:`NotSupported`."""
        xi, yi, c = operator.index(x), operator.index(y), operator.index(cell)
        if xi < 0 or yi < 0:
            raise IndexError("negative cell index")
        st = lib.brk_grid_set(self._ptr, xi, yi, c)
        if st != lib.BRK_OK:
            raise _error(st, "Grid.set(%d, %d, %d)" % (xi, yi, c))

    def to_array(self) -> np.ndarray:
        """The cell codes as a new ``uint8`` array of shape ``(H, W)``:
        ``CELL_FREE`` 0, ``CELL_OCCUPIED`` 1, ``CELL_UNKNOWN`` 2."""
        out = np.empty(self.shape, dtype=np.uint8)
        buf = ffi.from_buffer("uint8_t[]", out, require_writable=True)
        st = lib.brk_grid_export(self._ptr, buf, out.nbytes, 0, 0)
        if st != lib.BRK_OK:
            raise _error(st, "brk_grid_export")
        return out

    def occupied_mask(self) -> np.ndarray:
        """A new ``bool`` array ``(H, W)``, True on occupied cells."""
        return self.to_array() == CELL_OCCUPIED

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        a = self.to_array()
        return a if dtype is None else a.astype(dtype)

    # -- derived grids and files
    def copy(self, *, context: Optional[Context] = None) -> "Grid":
        """An owned, writable copy of cells and metadata."""
        with _Session(context or self._ctx, None, {}) as ctx:
            out = ffi.new("brk_grid **")
            st = lib.brk_grid_copy(ctx._ptr, self._ptr, out)
            if st != lib.BRK_OK:
                raise ctx._failure(st, "Grid.copy")
            return Grid._adopt(out[0], ctx)

    def walls(self, *, context: Optional[Context] = None) -> "Grid":
        """An owned, writable copy (cells and metadata) in which every
        cell that is not free but has a free 4-neighbour is occupied as
        well (``brk_grid_walls``): the walls of maps that draw them only
        as the edge between free and unknown space.  :func:`analyze`
        reads both maps so with the parameter ``walls=1``."""
        with _Session(context or self._ctx, None, {}) as ctx:
            out = ffi.new("brk_grid **")
            st = lib.brk_grid_walls(ctx._ptr, self._ptr, out)
            if st != lib.BRK_OK:
                raise ctx._failure(st, "Grid.walls")
            return Grid._adopt(out[0], ctx)

    def transform(self, pose: PoseLike, width: Optional[int] = None,
                  height: Optional[int] = None, *,
                  context: Optional[Context] = None) -> "Grid":
        """This grid resampled by `pose` ``(theta, tx, ty)`` into a new
        ``width`` x ``height`` grid (default: this grid's size): target
        cell p takes cell T^-1(p), nearest neighbour; cells from outside
        are unknown (``brk_grid_transform``)."""
        p = _pose(pose)
        w = self.width if width is None else operator.index(width)
        h = self.height if height is None else operator.index(height)
        if w < 0 or h < 0:
            raise ValueError("width and height must be >= 0")
        with _Session(context or self._ctx, None, {}) as ctx:
            out = ffi.new("brk_grid **")
            st = lib.brk_grid_transform(ctx._ptr, self._ptr, p, w, h, out)
            if st != lib.BRK_OK:
                raise ctx._failure(st, "Grid.transform")
            return Grid._adopt(out[0], ctx)

    def write(self, path: PathLike, image: Optional[PathLike] = None, *,
              context: Optional[Context] = None) -> None:
        """Writes the grid by the extension of `path`: ``.png``, ``.pgm``
        (occupied 0, free 254, unknown 205) or ``.yaml``/``.yml`` (a
        map_server YAML naming `image`, by default the YAML's own name with
        ``.png``, or ``.pgm`` without PNG support, beside it; a relative
        `image` is relative to the YAML's directory, as map_server reads
        it).  Atomic."""
        p = _path_bytes(path)
        lower = p.lower()
        with _Session(context or self._ctx, None, {}) as ctx:
            if lower.endswith((b".yaml", b".yml")):
                if image is None:
                    # beside the YAML, named relative to it
                    stem = os.path.basename(p).rsplit(b".", 1)[0]
                    img = stem + (b".png" if has_png() else b".pgm")
                else:
                    img = _path_bytes(image)
                st = lib.brk_grid_write_yaml(ctx._ptr, self._ptr, p, img)
            elif lower.endswith(b".png"):
                st = lib.brk_grid_write_png(ctx._ptr, self._ptr, p)
            elif lower.endswith(b".pgm"):
                st = lib.brk_grid_write_pgm(ctx._ptr, self._ptr, p)
            else:
                raise ValueError("cannot tell the format of %r: use .png, "
                                 ".pgm, .yaml or .yml" % (path,))
            if st != lib.BRK_OK:
                raise ctx._failure(st, os.fsdecode(p))

    def __repr__(self) -> str:
        return "<libbrk.Grid %dx%d resolution=%g occupied=%d>" % (
            self.width, self.height, self.resolution, self.occupied)


def _read(ctx: Context, path: Any) -> Grid:
    p = _path_bytes(path)
    out = ffi.new("brk_grid **")
    st = lib.brk_grid_read(ctx._ptr, p, out)
    if st != lib.BRK_OK:
        raise ctx._failure(st, os.fsdecode(p))
    return Grid._adopt(out[0], ctx)


def read_map(path: PathLike, *, context: Optional[Context] = None,
             **params: float) -> Grid:
    """Reads a map file (``brk_grid_read``), chosen by content: a ROS
    map_server YAML (its image, thresholds and mode), PNG or PGM.  Images
    without YAML use the ``occupied_thresh``/``free_thresh`` parameters,
    which may be given as keywords.  Raises :class:`BrkIOError` for a
    missing file and :class:`FormatError` for a malformed one."""
    with _Session(context, None, params) as ctx:
        return _read(ctx, path)


def _as_grid(ctx: Context, obj: Any, what: str) -> Grid:
    """A Grid for a Grid, a path or an array (nonzero = occupied)."""
    if isinstance(obj, Grid):
        return obj
    if _is_path(obj):
        return _read(ctx, obj)
    if obj is None:
        raise TypeError("%s must be a Grid, an array or a path, not None"
                        % what)
    try:
        return Grid.from_array(obj, context=ctx)
    except (ValueError, TypeError) as e:
        raise type(e)("%s: %s" % (what, e)) from None


# -------------------------------------------------------------------- DT --


def dt_manhattan(
    grid: MapLike,
    max_dist: Optional[int] = None,
    *,
    out: Optional[np.ndarray] = None,
    context: Optional[Context] = None,
) -> np.ndarray:
    """The exact L1 (taxicab) distance in cells from every cell to the
    nearest occupied cell, as ``uint32`` of shape ``(H, W)``
    (``brk_dt_manhattan``).

    `grid` is a :class:`Grid`, a path, or a 2-D array whose nonzero cells
    are occupied (wrapped without a copy for bool/uint8).  Distances are
    capped at `max_dist`; without it, a grid without occupied cells gives
    ``DT_INFINITY`` (2**32 - 1) everywhere.  The result is written in
    place into `out` when given (``uint32``, shape ``(H, W)``, any
    non-negative strides), else into a new ``np.empty`` array, through
    ``ffi.from_buffer``: no copy either way.
    """
    if max_dist is None:
        md = DT_INFINITY
    else:
        md = operator.index(max_dist)
        if not 0 <= md <= DT_INFINITY:
            raise ValueError("max_dist must be in [0, 2**32 - 1], got %d" % md)
    with _Session(context, None, {}) as ctx:
        g = _as_grid(ctx, grid, "grid")
        shape = g.shape
        if out is None:
            result = np.empty(shape, dtype=np.uint32)
        else:
            if not isinstance(out, np.ndarray) or out.dtype != np.uint32:
                raise TypeError("out must be a numpy uint32 array")
            if out.shape != shape:
                raise ValueError("out has shape %r, the grid %r"
                                 % (out.shape, shape))
            result = out
        buf, count, rs, cs = _out_pointer(result, "uint32_t")
        st = lib.brk_dt_manhattan(ctx._ptr, g._ptr, md, buf, count, rs, cs)
        if st != lib.BRK_OK:
            raise ctx._failure(st, "dt_manhattan")
    return result


# ---------------------------------------------------------- registration --


@dataclass(frozen=True)
class Pose:
    """A rigid transform mapping map cells onto reference cells:
    ``x' = cos(theta) x - sin(theta) y + tx``,
    ``y' = sin(theta) x + cos(theta) y + ty``; radians and cells."""

    theta: float
    tx: float
    ty: float

    @property
    def theta_deg(self) -> float:
        """`theta` in degrees."""
        return math.degrees(self.theta)

    def __iter__(self):
        return iter((self.theta, self.tx, self.ty))


@dataclass(frozen=True)
class Hypothesis:
    """One ranked, distinct registration hypothesis (index 0 is the
    result itself)."""

    theta: float
    tx: float
    ty: float
    score: float

    @property
    def theta_deg(self) -> float:
        """`theta` in degrees."""
        return math.degrees(self.theta)

    @property
    def pose(self) -> Pose:
        """The hypothesis' transform."""
        return Pose(self.theta, self.tx, self.ty)


def _pose(p: Any) -> Any:
    if isinstance(p, Pose):
        vals = (p.theta, p.tx, p.ty)
    else:
        try:
            vals = tuple(p)
        except TypeError:
            raise TypeError("a pose is (theta, tx, ty), not %r" % (p,)) \
                from None
        if len(vals) != 3:
            raise ValueError("a pose is (theta, tx, ty), got %d values"
                             % len(vals))
    theta, tx, ty = (_real("pose", v) for v in vals)
    for v in (theta, tx, ty):
        if not math.isfinite(v):
            raise ValueError("a pose must be finite, got %r" % (vals,))
    c = ffi.new("brk_pose2 *")
    c.theta, c.tx, c.ty = theta, tx, ty
    return c


_REG_PARTS = (
    ("score", "BRK_REG_SCORE"),
    ("d_psi", "BRK_REG_D_PSI"),
    ("agree", "BRK_REG_AGREE"),
    ("disagree", "BRK_REG_DISAGREE"),
    ("overlap", "BRK_REG_OVERLAP"),
    ("confidence", "BRK_REG_CONFIDENCE"),
    ("evaluations", "BRK_REG_EVALUATIONS"),
    ("map_cells", "BRK_REG_MAP_CELLS"),
    ("inlier_fraction", "BRK_REG_INLIER_FRACTION"),
    ("scale", "BRK_REG_SCALE"),
)


class Registration:
    """The result of :func:`register` (``brk_registration``).

    Attributes: ``theta`` (radians), ``theta_deg``, ``tx``, ``ty``
    (cells), ``pose``, ``score`` (Psi_1), ``confidence`` in [0, 1],
    ``accepted``, ``reason`` ("" when accepted), ``hypotheses`` (ranked
    :class:`Hypothesis` list, the first is the result), ``parts`` (every
    value of the result by name: score, d_psi, agree, disagree, overlap,
    confidence, evaluations, map_cells, inlier_fraction, scale: the map's
    scale, 1 unless ``scale_range`` > 0) and
    ``resolution`` (of the reference, else of the map, used by
    :meth:`to_json`).
    """

    __slots__ = {
        "_ptr": "the brk_registration (cffi, freed by the GC)",
        "_ctx": "the Context it was made with (kept alive)",
        "theta": "rotation in radians",
        "tx": "translation in x, cells",
        "ty": "translation in y, cells",
        "accepted": "False when the result was judged unreliable",
        "reason": "why it was rejected; empty when accepted",
        "hypotheses": "ranked distinct Hypothesis list; [0] is the result",
        "parts": "every value of the result by name (dict of floats)",
        "resolution": "metres per cell of the reference, else of the map",
    }
    _ptr: Any
    _ctx: "Context"
    theta: float
    tx: float
    ty: float
    accepted: bool
    reason: str
    hypotheses: List[Hypothesis]
    parts: Dict[str, float]
    resolution: float

    def __init__(self) -> None:
        raise TypeError("registrations are made by libbrk.register")

    @classmethod
    def _adopt(cls, ptr: Any, ctx: Context, resolution: float
               ) -> "Registration":
        r = object.__new__(cls)
        r._ptr = ffi.gc(ptr, lib.brk_registration_free)
        r._ctx = ctx
        pose = ffi.new("brk_pose2 *")
        lib.brk_registration_pose(ptr, pose)
        r.theta, r.tx, r.ty = float(pose.theta), float(pose.tx), float(pose.ty)
        r.accepted = bool(lib.brk_registration_accepted(ptr))
        r.reason = _cstr(lib.brk_registration_reason(ptr))
        r.parts = {name: float(lib.brk_registration_get(ptr,
                                                        getattr(lib, c)))
                   for name, c in _REG_PARTS}
        hyps = []
        score = ffi.new("double *")
        for i in range(int(lib.brk_registration_hypothesis_count(ptr))):
            if lib.brk_registration_hypothesis(ptr, i, pose, score) \
                    == lib.BRK_OK:
                hyps.append(Hypothesis(float(pose.theta), float(pose.tx),
                                       float(pose.ty), float(score[0])))
        r.hypotheses = hyps
        r.resolution = resolution
        return r

    @property
    def theta_deg(self) -> float:
        """The rotation in degrees."""
        return math.degrees(self.theta)

    @property
    def pose(self) -> Pose:
        """``Pose(theta, tx, ty)``."""
        return Pose(self.theta, self.tx, self.ty)

    @property
    def score(self) -> float:
        """Psi_1 = -D_psi + c_lock (agr - dis) at the result."""
        return self.parts["score"]

    @property
    def confidence(self) -> float:
        """Confidence in [0, 1] (see brk_register_arw(3))."""
        return self.parts["confidence"]

    def to_json(self, resolution: Optional[float] = None) -> str:
        """``brk_registration_json``: the JSON text ``brk register``
        prints, with metres when the resolution (default: the
        reference's) is > 0."""
        res = self.resolution if resolution is None else _real(
            "resolution", resolution)
        return _json_text(lib.brk_registration_json, self._ptr, res)

    def __repr__(self) -> str:
        return ("<libbrk.Registration theta_deg=%.3f tx=%.2f ty=%.2f "
                "score=%.4g confidence=%.3f%s>" % (
                    self.theta_deg, self.tx, self.ty, self.score,
                    self.confidence,
                    "" if self.accepted else " rejected: " + self.reason))


def _byte_mask(a: Any, shape: Tuple[int, int], what: str,
               weight: bool) -> np.ndarray:
    """A C-contiguous uint8 array of `shape` for ref_weight / map_mask
    (a copy unless it already is one)."""
    arr = np.asarray(a)
    if arr.shape != shape:
        raise ValueError("%s has shape %r, its grid %r"
                         % (what, arr.shape, shape))
    if arr.dtype == np.bool_:
        arr = arr.astype(np.uint8) * (255 if weight else 1)
    elif arr.dtype != np.uint8:
        if arr.dtype.kind not in "biuf":
            raise TypeError("%s must be numeric, not %s" % (what, arr.dtype))
        if arr.dtype.kind == "f" and not np.isfinite(arr).all():
            raise ValueError("%s contains NaN or infinity" % what)
        if weight:
            if arr.min() < 0 or arr.max() > 255:
                raise ValueError("%s must lie in [0, 255]" % what)
            arr = arr.astype(np.uint8)
        else:
            arr = (arr != 0).astype(np.uint8)
    return np.ascontiguousarray(arr)


def register(
    ref: MapLike,
    map: MapLike,
    seed: Optional[int] = None,
    initial: Optional[PoseLike] = None,
    ref_weight: Optional[Any] = None,
    map_mask: Optional[Any] = None,
    *,
    accept_rejected: bool = False,
    context: Optional[Context] = None,
    **params: float,
) -> Registration:
    """The rigid transform that best lays `map` onto `ref`
    (``brk_register_arw``, Birk and Carpin's Adaptive Random Walk).

    `initial` ``(theta, tx, ty)`` starts the search there (with
    ``angle_range``/``shift_range`` limiting it); None searches the full
    circle and every shift.  `ref_weight` (``uint8`` per reference cell:
    255 full weight, 0 ignored; ``bool`` is 0/255) and `map_mask` (per map
    cell, nonzero takes part) select ``brk_register_arw_masked``.  With
    ``scale_range=S`` > 0 (and neither of them) the map's scale is
    searched in [1 - S, 1 + S] too: ``parts["scale"]`` holds it and the
    pose is under it (x' = scale R(theta) x + t).

    A registration judged unreliable raises :class:`RegistrationRejected`
    whose ``registration`` attribute holds the result; with
    ``accept_rejected=True`` it is returned instead (``accepted`` False,
    ``reason`` set).  Same inputs, parameters and seed give the same
    result, bit for bit.
    """
    init = None if initial is None else _pose(initial)
    with _Session(context, seed, params) as ctx:
        r = _as_grid(ctx, ref, "ref")
        m = _as_grid(ctx, map, "map")
        rw = None if ref_weight is None else _byte_mask(
            ref_weight, r.shape, "ref_weight", weight=True)
        mm = None if map_mask is None else _byte_mask(
            map_mask, m.shape, "map_mask", weight=False)
        out = ffi.new("brk_registration **")
        rw_p = ffi.NULL if rw is None else ffi.from_buffer("uint8_t[]", rw)
        mm_p = ffi.NULL if mm is None else ffi.from_buffer("uint8_t[]", mm)
        init_p = ffi.NULL if init is None else init
        if rw is None and mm is None:
            st = lib.brk_register_arw(ctx._ptr, r._ptr, m._ptr, init_p, out)
        else:
            st = lib.brk_register_arw_masked(ctx._ptr, r._ptr, rw_p, m._ptr,
                                             mm_p, init_p, out)
        if st != lib.BRK_OK and st != lib.BRK_E_REJECTED:
            raise ctx._failure(st, "register")
        if out[0] == ffi.NULL:
            raise ctx._failure(lib.BRK_E_INTERNAL, "register: no result")
        # the resolution of the JSON, as brk register: the reference's,
        # else the map's (brk_grid_pair_resolution)
        reg = Registration._adopt(
            out[0], ctx, float(lib.brk_grid_pair_resolution(r._ptr, m._ptr)))
        if st == lib.BRK_E_REJECTED and not accept_rejected:
            detail = _cstr(lib.brk_ctx_last_error(ctx._ptr)) or reg.reason
            raise RegistrationRejected(st, detail, registration=reg)
    return reg


# -------------------------------------------------------------- analysis --


def _deg(x: float) -> float:
    return math.degrees(x)


@dataclass(frozen=True)
class Partition:
    """One partition L_i of the map (largest first: #L_0 >= #L_1 >= ...,
    equal sizes in the order found; 0 is the anchor).

    ``cells`` = #L_i, ``fraction`` = #L_i / #L^M, the absolute transform
    onto the reference (``theta``, ``tx``, ``ty``), the transform relative
    to partition 0 (``rel_theta``, ``rel_tx``, ``rel_ty``), ``norm`` =
    ||T_i|| = |wrap(rel_theta)| / pi, the registration's ``score`` and
    ``confidence``, and the two figures of the significance test every
    partition of :func:`analyze` passed (brk_analyze(3)): ``conflict``,
    the share of the known cells around it that contradict the reference
    under its pose (limit: parameter ``max_conflict``), and ``chance``, the
    mean share of its cells that agree at poses chosen by chance (limit:
    ``max_chance``).  Angles in radians; ``*_deg`` properties give
    degrees.  Values a source does not know are NaN: scores and the test
    of a generated scenario's truth, and ``conflict``/``chance`` when the
    test is off (``max_conflict=1`` and ``max_chance=1``).
    """

    index: int
    cells: int
    fraction: float
    theta: float
    tx: float
    ty: float
    rel_theta: float
    rel_tx: float
    rel_ty: float
    norm: float
    score: float
    confidence: float
    conflict: float
    chance: float

    @property
    def theta_deg(self) -> float:
        """Absolute rotation in degrees."""
        return _deg(self.theta)

    @property
    def rel_theta_deg(self) -> float:
        """Rotation relative to partition 0 in degrees (the JSON's
        ``theta_deg``)."""
        return _deg(self.rel_theta)

    @property
    def label(self) -> int:
        """The value of this partition's cells in the labels array."""
        return self.index + 1


_PART_FIELDS = (
    ("fraction", "BRK_PART_FRACTION"),
    ("theta", "BRK_PART_THETA"),
    ("tx", "BRK_PART_TX"),
    ("ty", "BRK_PART_TY"),
    ("rel_theta", "BRK_PART_REL_THETA"),
    ("rel_tx", "BRK_PART_REL_TX"),
    ("rel_ty", "BRK_PART_REL_TY"),
    ("norm", "BRK_PART_NORM"),
    ("score", "BRK_PART_SCORE"),
    ("confidence", "BRK_PART_CONFIDENCE"),
    ("conflict", "BRK_PART_CONFLICT"),
    ("chance", "BRK_PART_CHANCE"),
)


def _partition(get: Any, obj: Any, i: int) -> Partition:
    cells = float(get(obj, i, lib.BRK_PART_CELLS))
    kw = {name: float(get(obj, i, getattr(lib, c)))
          for name, c in _PART_FIELDS}
    return Partition(index=i, cells=int(cells) if math.isfinite(cells)
                     else 0, **kw)


@dataclass(frozen=True)
class Round:
    """One round of the analysis loop (register, grow, accept or stop):
    registration ``score`` and ``confidence``, ``region_cells`` grown,
    ``time`` in seconds and whether the region became a partition."""

    index: int
    score: float
    region_cells: int
    time: float
    confidence: float
    accepted: bool


def _labels(fn: Any, obj: Any, shape: Tuple[int, int]) -> np.ndarray:
    out = np.empty(shape, dtype=np.uint16)
    buf = ffi.from_buffer("uint16_t[]", out, require_writable=True)
    st = fn(obj, buf, out.size, 0, 0)
    if st != lib.BRK_OK:
        raise _error(st, "labels")
    return out


class Report:
    """The result of :func:`analyze` (``brk_report``).

    Attributes: ``verdict`` (``brk_report_verdict`` as its name, a str:
    ``"ok"`` when the partitions that pass their significance test explain
    at least ``min_explained`` of the map's occupied cells, ``"partial"``
    when they explain less, ``"no_match"`` when no partition passes),
    ``n_bn`` (degree of brokenness = partitions - 1; None when the verdict
    is ``"no_match"``: n_BN is undefined then, ``null`` in the JSON),
    ``t_global`` (T_G as a fraction; None exactly when ``n_bn`` is None),
    ``scale`` (the map's scale onto the reference, map cells to reference
    cells; 1.0 for the rigid analysis), ``unassigned_fraction``,
    ``occupied_cells`` (#L^M), ``time`` (seconds), ``partitions`` (list of
    :class:`Partition`, largest first; empty on ``"no_match"``),
    ``rounds`` (list of :class:`Round`), ``labels`` (``uint16``
    ``(H, W)``: 0 not occupied, k >= 1 partition k-1, ``LABEL_UNASSIGNED``
    65535 occupied but unassigned), ``resolution`` (of the reference, else
    of the map, used by :meth:`to_json`).
    """

    __slots__ = {
        "_ptr": "the brk_report (cffi, freed by the GC)",
        "_ctx": "the Context it was made with (kept alive)",
        "verdict": "'ok', 'partial' or 'no_match' (brk_report_verdict)",
        "n_bn": "degree of brokenness: partitions - 1; None on no_match",
        "t_global": "T_G, sum of the partitions' norms; None on no_match",
        "scale": "map cells to reference cells; 1.0 when rigid",
        "unassigned_fraction": "share of occupied cells in no partition",
        "occupied_cells": "#L^M, occupied cells of the map",
        "time": "wall-clock seconds of the analysis",
        "partitions": "list of Partition, largest first",
        "rounds": "list of Round, one per registration of the loop",
        "labels": "uint16 (H, W): 0 free, k partition k-1, 65535 unassigned",
        "resolution": "metres per cell of the reference, else of the map",
    }
    _ptr: Any
    _ctx: "Context"
    verdict: str
    n_bn: Optional[int]
    t_global: Optional[float]
    scale: float
    unassigned_fraction: float
    occupied_cells: int
    time: float
    partitions: List[Partition]
    rounds: List[Round]
    labels: np.ndarray
    resolution: float

    def __init__(self) -> None:
        raise TypeError("reports are made by libbrk.analyze")

    @classmethod
    def _adopt(cls, ptr: Any, ctx: Context, resolution: float) -> "Report":
        r = object.__new__(cls)
        r._ptr = ffi.gc(ptr, lib.brk_report_free)
        r._ctx = ctx
        r.verdict = _cstr(lib.brk_verdict_name(lib.brk_report_verdict(ptr)))
        n_bn = int(lib.brk_report_n_bn(ptr))
        # n_BN undefined (no partition passed its test): None, as the
        # JSON's null; T_G is undefined with it (NaN in C)
        undefined = n_bn == int(lib.BRK_N_BN_UNDEFINED)
        r.n_bn = None if undefined else n_bn
        r.t_global = None if undefined else float(
            lib.brk_report_t_global(ptr))
        r.scale = float(lib.brk_report_scale(ptr))
        r.unassigned_fraction = float(lib.brk_report_unassigned_fraction(ptr))
        r.occupied_cells = int(lib.brk_report_occupied_cells(ptr))
        r.time = float(lib.brk_report_time(ptr))
        r.partitions = [
            _partition(lib.brk_report_partition, ptr, i)
            for i in range(int(lib.brk_report_partition_count(ptr)))
        ]
        rounds = []
        for i in range(int(lib.brk_report_round_count(ptr))):
            def v(what: str) -> float:
                return float(lib.brk_report_round(ptr, i, getattr(lib, what)))
            cells = v("BRK_ROUND_REGION_CELLS")
            rounds.append(Round(
                index=i,
                score=v("BRK_ROUND_SCORE"),
                region_cells=int(cells) if math.isfinite(cells) else 0,
                time=v("BRK_ROUND_TIME"),
                confidence=v("BRK_ROUND_CONFIDENCE"),
                accepted=v("BRK_ROUND_ACCEPTED") == 1.0,
            ))
        r.rounds = rounds
        shape = (int(lib.brk_report_height(ptr)),
                 int(lib.brk_report_width(ptr)))
        r.labels = _labels(lib.brk_report_labels, ptr, shape)
        r.resolution = resolution
        return r

    @property
    def shape(self) -> Tuple[int, int]:
        """``(H, W)`` of the map and of ``labels``."""
        return self.labels.shape

    def to_json(self, with_times: bool = False,
                resolution: Optional[float] = None) -> str:
        """``brk_report_json``: the JSON ``brk analyze`` writes, byte for
        byte, for the same inputs, parameters and seed.  `with_times` adds
        wall-clock times (which differ between runs); metres are added
        when the resolution (default: the reference's, else the map's) is
        > 0."""
        res = self.resolution if resolution is None else _real(
            "resolution", resolution)
        return _json_text(lib.brk_report_json, self._ptr, res,
                          1 if with_times else 0)

    def write_labels(self, path: PathLike) -> None:
        """Writes ``labels`` as a 16-bit grey PNG (or PGM by extension),
        the labels image of ``brk analyze``."""
        write_image(path, self.labels, context=self._ctx)

    def __repr__(self) -> str:
        if self.n_bn is None or self.t_global is None:
            n_bn, t_global = "None", "None"
        else:
            n_bn, t_global = "%d" % self.n_bn, "%.4f" % self.t_global
        return "<libbrk.Report verdict=%s n_bn=%s t_global=%s " \
            "partitions=%d>" % (self.verdict, n_bn, t_global,
                                len(self.partitions))


def analyze(
    ref: MapLike,
    map: MapLike,
    seed: Optional[int] = None,
    *,
    context: Optional[Context] = None,
    **params: float,
) -> Report:
    """The partitions L_0..L_n of `map` against the reference `ref`
    (``brk_analyze``: Birk's Algorithm 1, register, mask, count).

    Every partition found is tested against chance (parameters
    ``max_conflict``, ``max_chance``); those that fail are dissolved and
    their cells unassigned.  :attr:`Report.verdict` says what is left:
    ``"ok"``, ``"partial"`` (less than ``min_explained`` of the map is
    explained) or ``"no_match"`` (nothing: ``n_bn`` and ``t_global`` are
    None).  A ``"no_match"`` is a result, not an error (``brk analyze``
    exits 3 for it).  With ``walls=1`` both maps are read as
    :meth:`Grid.walls` gives them.  With ``scale_range=S`` > 0 the map's
    scale is searched in [1 - S, 1 + S] as well (maps of a wrong or unknown
    resolution; about the cost of a few whole-map registrations more):
    :attr:`Report.scale` takes map cells to reference cells, and each
    partition's transform is x' = scale R(theta) x + t.

    The report is deterministic given inputs, parameters and seed (times
    aside): :meth:`Report.to_json` equals ``brk analyze -s SEED REF MAP``
    byte for byte.  Raises :class:`EmptyGrid` when a grid has no occupied
    cell and :class:`ResolutionMismatch` when both grids know their
    resolution and they differ.
    """
    with _Session(context, seed, params) as ctx:
        r = _as_grid(ctx, ref, "ref")
        m = _as_grid(ctx, map, "map")
        out = ffi.new("brk_report **")
        st = lib.brk_analyze(ctx._ptr, r._ptr, m._ptr, out)
        if st != lib.BRK_OK:
            raise ctx._failure(st, "analyze")
        # as brk analyze: the reference's, else the map's
        res = float(lib.brk_grid_pair_resolution(r._ptr, m._ptr))
        return Report._adopt(out[0], ctx, res)


# -------------------------------------------------------------- generator --


class Scenario:
    """A generated broken map with its ground truth (``brk_scenario``).

    ``reference`` and ``map`` are :class:`Grid` objects (borrowed from the
    scenario, which they keep alive), ``labels`` the segment of every
    occupied map cell (``uint16`` ``(H, W)``, as :attr:`Report.labels`),
    ``n_bn`` and ``partitions`` the truth (:class:`Partition` with cells,
    fraction, rel_* and norm; other values NaN).  :meth:`to_json` gives
    truth.json.
    """

    __slots__ = {
        "_ptr": "the brk_scenario (cffi, freed by the GC)",
        "_ctx": "the Context it was made with (kept alive)",
        "reference": "Grid built from the true poses",
        "map": "Grid built from the poses with bump noise",
        "labels": "uint16 (H, W): the true segment of each map cell",
        "n_bn": "the true degree of brokenness",
        "partitions": "the true partitions (Partition list, largest first)",
    }
    _ptr: Any
    _ctx: "Context"
    reference: Grid
    map: Grid
    labels: np.ndarray
    n_bn: int
    partitions: List[Partition]

    def __init__(self) -> None:
        raise TypeError("scenarios are made by libbrk.perturb")

    @classmethod
    def _adopt(cls, ptr: Any, ctx: Context) -> "Scenario":
        s = object.__new__(cls)
        s._ptr = ffi.gc(ptr, lib.brk_scenario_free)
        s._ctx = ctx
        s.reference = Grid._adopt(lib.brk_scenario_reference(ptr), ctx,
                                  keep=s._ptr, owned=False)
        s.map = Grid._adopt(lib.brk_scenario_map(ptr), ctx, keep=s._ptr,
                            owned=False)
        s.labels = _labels(lib.brk_scenario_labels, ptr, s.map.shape)
        s.n_bn = int(lib.brk_scenario_n_bn(ptr))
        s.partitions = [
            _partition(lib.brk_scenario_partition, ptr, i)
            for i in range(int(lib.brk_scenario_partition_count(ptr)))
        ]
        return s

    @property
    def truth(self) -> str:
        """truth.json (same as :meth:`to_json`)."""
        return self.to_json()

    def to_json(self) -> str:
        """``brk_scenario_json``: truth.json as ``brk perturb`` writes it
        (n_bn, partitions, bumps)."""
        return _json_text(lib.brk_scenario_json, self._ptr)

    def __repr__(self) -> str:
        return "<libbrk.Scenario %dx%d n_bn=%d>" % (
            self.map.width, self.map.height, self.n_bn)


def perturb(
    env: MapLike,
    seed: Optional[int] = None,
    *,
    context: Optional[Context] = None,
    **params: float,
) -> Scenario:
    """A broken map with ground truth (``brk_perturb``): a simulated robot
    scans the free space of `env`; the reference is built from the true
    poses, the map from poses that suffer bump noise (parameters bumps,
    pb, theta_max, shift_max, range, beams, step, frame_theta, frame_tx,
    frame_ty, salt).  The scenario's grids take the resolution and
    origin of `env` (``brk perturb`` sets 0.05 m when a file gives no
    resolution; pass a Grid with ``resolution=0.05`` for the same bytes)."""
    with _Session(context, seed, params) as ctx:
        e = _as_grid(ctx, env, "env")
        out = ffi.new("brk_scenario **")
        st = lib.brk_perturb(ctx._ptr, e._ptr, out)
        if st != lib.BRK_OK:
            raise ctx._failure(st, "perturb")
        return Scenario._adopt(out[0], ctx)


def perturb_carmen(
    log_path: PathLike,
    resolution: float,
    seed: Optional[int] = None,
    *,
    context: Optional[Context] = None,
    **params: float,
) -> Scenario:
    """As :func:`perturb`, with the poses and scans of a CARMEN log
    (FLASER lines) at `resolution` metres per cell
    (``brk_perturb_carmen``; ``brk perturb --carmen LOG --resolution R``).
    The log is read as plain text (decompress ``.gz`` logs first)."""
    p = _path_bytes(log_path)
    res = _real("resolution", resolution)
    if not (math.isfinite(res) and res > 0):
        raise ValueError("resolution must be > 0, got %r" % (resolution,))
    with _Session(context, seed, params) as ctx:
        out = ffi.new("brk_scenario **")
        st = lib.brk_perturb_carmen(ctx._ptr, p, res, out)
        if st != lib.BRK_OK:
            raise ctx._failure(st, os.fsdecode(p))
        return Scenario._adopt(out[0], ctx)


# ----------------------------------------------------------------- images --


def write_image(path: PathLike, pixels: np.ndarray, *,
                context: Optional[Context] = None) -> None:
    """Writes raw pixels (``brk_image_write``): ``uint8`` or ``uint16``,
    shape ``(H, W)`` (grey) or ``(H, W, 3)`` (RGB), as PNG (``.png``) or
    PGM/PPM (``.pgm``/``.ppm``) by the extension.  Atomic."""
    p = _path_bytes(path)
    a = np.asarray(pixels)
    if a.dtype not in (np.uint8, np.uint16):
        raise TypeError("pixels must be uint8 or uint16, not %s" % a.dtype)
    if a.ndim == 2:
        channels = 1
    elif a.ndim == 3 and a.shape[2] == 3:
        channels = 3
    else:
        raise ValueError("pixels must be (H, W) or (H, W, 3), got %r"
                         % (a.shape,))
    a = np.ascontiguousarray(a)
    h, w = a.shape[:2]
    buf = ffi.from_buffer(a)
    with _Session(context, None, {}) as ctx:
        st = lib.brk_image_write(ctx._ptr, p, buf, w, h, channels,
                                 8 * a.itemsize, a.strides[0])
        if st != lib.BRK_OK:
            raise ctx._failure(st, os.fsdecode(p))
