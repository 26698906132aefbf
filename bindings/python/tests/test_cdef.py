"""_cdef.h is in step with include/brk.h: every function, enum value and
constant of the header is declared to cffi (the header only grows, so a
name missing here is one the binding cannot reach)."""

from __future__ import annotations

import os
import re

import pytest

from conftest import REPO

HEADER = os.path.join(REPO, "include", "brk.h")
CDEF = os.path.join(REPO, "bindings", "python", "src", "libbrk", "_cdef.h")

# Macros with bodies, which cffi cannot read (see _cdef.h).
NOT_IN_CDEF = {"BRK_H", "BRK_VERSION_STR_", "BRK_VERSION_STR",
               "BRK_VERSION_STRING", "BRK_API", "BRK_DEPRECATED"}


def _names(path):
    text = re.sub(r"/\*.*?\*/", " ", open(path, encoding="utf-8").read(),
                  flags=re.S)
    funcs = set(re.findall(r"\b(brk_\w+)\s*\(", text))
    consts = set(re.findall(r"^\s*(BRK_[A-Z0-9_]+)\s*[=,]", text, re.M))
    consts |= set(re.findall(r"^\s*(BRK_[A-Z0-9_]+)\s*$", text, re.M))
    consts |= set(re.findall(r"^#\s*define\s+(BRK_[A-Z0-9_]+)", text, re.M))
    return funcs, consts - NOT_IN_CDEF


def test_cdef_declares_the_whole_header():
    if not os.path.isfile(HEADER):
        pytest.skip("include/brk.h is absent (not a repository checkout)")
    h_funcs, h_consts = _names(HEADER)
    c_funcs, c_consts = _names(CDEF)
    assert len(h_funcs) > 80 and "brk_report_verdict" in h_funcs
    assert sorted(h_funcs - c_funcs) == []
    assert sorted(h_consts - c_consts) == []
    # and nothing that the header does not have (the binding's own
    # declarations are named libbrk_py_*)
    assert sorted(c_funcs - h_funcs) == []
    assert sorted(c_consts - h_consts) == []
