"""cffi build script (API, out-of-line mode) for the ``libbrk._brk`` module.

setup.py names it in ``cffi_modules``; ``python src/libbrk/_build.py`` also
builds the module in place for quick experiments.

Two ways to get the C library, chosen by the environment variable
``LIBBRK_USE_SYSTEM``:

``auto`` (default, unset)
    link the installed libbrk found by ``pkg-config libbrk`` when there is
    one of the major version this binding is written for; otherwise compile
    the C sources into the extension.
``1``
    the installed libbrk, or fail.
``0``
    always compile the C sources into the extension (vendored build).

The vendored build looks for the sources (``include/brk.h`` and
``src/*.c``) in ``LIBBRK_SOURCE_DIR`` when that is set, then in the
repository around this file (``bindings/python/../..``), then in the
``_vendor`` directory that ``setup.py sdist`` fills.  It defines
``BRK_HAVE_PNG`` and links libpng when ``pkg-config libpng`` finds it.
"""

from __future__ import annotations

import glob
import os
import shlex
import subprocess
import sys

from cffi import FFI

try:  # cffi >= 1.12
    from cffi import PkgConfigError
except ImportError:  # pragma: no cover - cffi too old, pyproject asks 1.12
    PkgConfigError = Exception  # type: ignore[misc,assignment]

#: The major version of libbrk whose header _cdef.h mirrors.
EXPECTED_MAJOR = 1

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE_ROOT = os.path.dirname(os.path.dirname(HERE))  # bindings/python

with open(os.path.join(HERE, "_cdef.h"), encoding="utf-8") as f:
    CDEF = f.read()

ffibuilder = FFI()
ffibuilder.cdef(CDEF)


def _preamble(mode: str) -> str:
    return (
        "#include <brk.h>\n"
        "static const char *libbrk_py_build_mode(void)\n"
        '{ return "%s"; }\n' % mode
    )


def _log(msg: str) -> None:
    sys.stderr.write("libbrk build: %s\n" % msg)


def _pkg_config(*args: str) -> str | None:
    exe = os.environ.get("PKG_CONFIG", "pkg-config")
    try:
        res = subprocess.run(
            [exe, *args], capture_output=True, text=True, check=False
        )
    except OSError:
        return None
    if res.returncode != 0:
        return None
    return res.stdout.strip()


def source_root() -> str | None:
    """The directory holding include/brk.h and src/*.c, or None."""
    candidates = []
    env = os.environ.get("LIBBRK_SOURCE_DIR")
    if env:
        candidates.append(env)
    candidates.append(os.path.join(PACKAGE_ROOT, "..", ".."))
    candidates.append(os.path.join(PACKAGE_ROOT, "_vendor"))
    for c in candidates:
        c = os.path.abspath(c)
        if os.path.isfile(os.path.join(c, "include", "brk.h")) and glob.glob(
            os.path.join(c, "src", "*.c")
        ):
            return c
    return None


def _configure_system(required: bool) -> bool:
    version = _pkg_config("--modversion", "libbrk")
    if version is None:
        if required:
            raise RuntimeError(
                "LIBBRK_USE_SYSTEM=1 but pkg-config finds no libbrk"
            )
        return False
    try:
        major = int(version.split(".")[0])
    except ValueError:
        major = -1
    if major != EXPECTED_MAJOR:
        msg = "installed libbrk %s is not major version %d" % (
            version,
            EXPECTED_MAJOR,
        )
        if required:
            raise RuntimeError(msg)
        _log(msg + "; building the C sources instead")
        return False
    kwds: dict = {}
    libdir = _pkg_config("--variable=libdir", "libbrk")
    if libdir and sys.platform.startswith("linux"):
        # An installed libbrk under /usr/local or a prefix is found at run
        # time without LD_LIBRARY_PATH.
        kwds["runtime_library_dirs"] = [libdir]
    try:
        ffibuilder.set_source_pkgconfig(
            "libbrk._brk", ["libbrk"], _preamble("system"), **kwds
        )
    except PkgConfigError as e:
        if required:
            raise
        _log("pkg-config libbrk failed (%s); building the C sources" % e)
        return False
    _log("linking the installed libbrk %s (pkg-config)" % version)
    return True


def _configure_vendored() -> None:
    root = source_root()
    if root is None:
        raise RuntimeError(
            "libbrk: no installed libbrk (pkg-config) and no C sources "
            "found; build from the libbrk repository, from an sdist, or set "
            "LIBBRK_SOURCE_DIR to a libbrk source tree"
        )
    sources = sorted(glob.glob(os.path.join(root, "src", "*.c")))
    define_macros = []
    include_dirs = [os.path.join(root, "include"), os.path.join(root, "src")]
    libraries = []
    extra_compile_args = []
    extra_link_args = []
    if os.name == "posix":
        libraries.append("m")
        # -ffp-contract=off: no fused multiply-add, as in the library's own
        # -std=c99 build, so that results equal the brk tool's bit for bit.
        extra_compile_args += ["-fvisibility=hidden", "-ffp-contract=off"]
    png = os.environ.get("LIBBRK_PNG", "auto")
    png_flags = None
    if png != "0":
        cflags = _pkg_config("--cflags", "libpng")
        libs = _pkg_config("--libs", "libpng")
        if cflags is not None and libs is not None:
            png_flags = (shlex.split(cflags), shlex.split(libs))
        elif png == "1":
            raise RuntimeError("LIBBRK_PNG=1 but pkg-config finds no libpng")
    if png_flags is not None:
        define_macros.append(("BRK_HAVE_PNG", "1"))
        for flag in png_flags[0]:
            if flag.startswith("-I"):
                include_dirs.append(flag[2:])
            else:
                extra_compile_args.append(flag)
        for flag in png_flags[1]:
            if flag.startswith("-l"):
                libraries.append(flag[2:])
            else:
                extra_link_args.append(flag)
    ffibuilder.set_source(
        "libbrk._brk",
        _preamble("vendored"),
        sources=sources,
        include_dirs=include_dirs,
        define_macros=define_macros,
        libraries=libraries,
        extra_compile_args=extra_compile_args,
        extra_link_args=extra_link_args,
    )
    _log(
        "compiling %d C sources from %s into the extension (%s)"
        % (len(sources), root, "with PNG" if png_flags else "without PNG")
    )


def configure() -> None:
    """Chooses the system or the vendored build (see the module help)."""
    mode = os.environ.get("LIBBRK_USE_SYSTEM", "auto").strip().lower()
    if mode in ("1", "yes", "true"):
        _configure_system(required=True)
    elif mode in ("0", "no", "false"):
        _configure_vendored()
    else:
        if not _configure_system(required=False):
            _configure_vendored()


configure()

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
