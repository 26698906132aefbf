"""setup.py for libbrk: only what pyproject.toml cannot say.

- ``cffi_modules`` builds ``libbrk._brk`` (see src/libbrk/_build.py for the
  system/vendored choice and LIBBRK_USE_SYSTEM).
- The version is read from include/brk.h, the single source of truth.
- Wheels are tagged abi3 (cp38): cffi builds the extension against the
  limited C API of CPython, so one wheel serves every CPython >= 3.8.
- ``sdist`` copies the C sources (include/brk.h, src/*.c, src/*.h) into
  ``_vendor/`` of the archive, so that an sdist builds away from the
  repository.
"""

import glob
import os
import platform
import re
import shutil
import sys

from setuptools import setup
from setuptools.command.sdist import sdist

HERE = os.path.dirname(os.path.abspath(__file__))


def _source_root():
    for c in (
        os.environ.get("LIBBRK_SOURCE_DIR") or "",
        os.path.join(HERE, "..", ".."),
        os.path.join(HERE, "_vendor"),
    ):
        if c and os.path.isfile(os.path.join(c, "include", "brk.h")):
            return os.path.abspath(c)
    return None


def _version():
    root = _source_root()
    if root is None:
        return "1.0.0"
    with open(os.path.join(root, "include", "brk.h"), encoding="utf-8") as f:
        text = f.read()
    parts = [
        re.search(r"#define BRK_VERSION_%s (\d+)" % k, text).group(1)
        for k in ("MAJOR", "MINOR", "PATCH")
    ]
    return ".".join(parts)


class sdist_with_sources(sdist):
    """An sdist that carries the C sources in _vendor/."""

    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        root = _source_root()
        if root is None:
            raise SystemExit("sdist: the libbrk C sources are not found")
        dst = os.path.join(base_dir, "_vendor")
        os.makedirs(os.path.join(dst, "include"), exist_ok=True)
        os.makedirs(os.path.join(dst, "src"), exist_ok=True)
        shutil.copy2(os.path.join(root, "include", "brk.h"),
                     os.path.join(dst, "include", "brk.h"))
        for path in glob.glob(os.path.join(root, "src", "*.[ch]")):
            shutil.copy2(path, os.path.join(dst, "src"))
        for name in ("LICENSE", "COPYING"):
            if os.path.isfile(os.path.join(root, name)):
                shutil.copy2(os.path.join(root, name), dst)


options = {}
if platform.python_implementation() == "CPython" and not hasattr(
        sys, "gettotalrefcount"):
    options["bdist_wheel"] = {"py_limited_api": "cp38"}

setup(
    version=_version(),
    options=options,
    cffi_modules=["src/libbrk/_build.py:ffibuilder"],
    cmdclass={"sdist": sdist_with_sources},
)
