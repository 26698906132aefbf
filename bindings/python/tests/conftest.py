"""Shared fixtures of the libbrk Python tests.

Maps are drawn here with numpy (a small floor plan), so that the tests need
nothing outside the repository.  Tests that compare with the brk tool find
it through $BRK, then build/brk of the repository, then PATH, and are
skipped without it.
"""

from __future__ import annotations

import os
import shutil
import subprocess

import numpy as np
import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))


def floor_plan(h: int = 120, w: int = 150) -> np.ndarray:
    """A uint8 occupancy array (1 = wall) of a few rooms with doors; no
    symmetry, so that registration has one answer."""
    a = np.zeros((h, w), dtype=np.uint8)
    a[5, 5:w - 5] = 1
    a[h - 6, 5:w - 5] = 1
    a[5:h - 5, 5] = 1
    a[5:h - 5, w - 6] = 1
    a[5:h - 40, 60] = 1                  # inner wall with a door below
    a[h - 30:h - 5, 60] = 1
    a[50, 60:w - 5] = 1                  # a corridor wall with a door
    a[50, 95:105] = 0
    a[80:h - 5, 110] = 1
    a[20:35, 20:23] = 1                  # a pillar and a cupboard
    a[90:96, 25:45] = 1
    a[65:70, 120:140] = 1
    return a


def rotated_room_map(a: np.ndarray, deg: float = 25.0) -> np.ndarray:
    """`a` with its right half (columns >= 75) rotated by `deg` about its
    centre: a map broken into two partitions."""
    h, w = a.shape
    out = a.copy()
    out[:, 75:] = 0
    ys, xs = np.nonzero(a[:, 75:])
    xs = xs + 75
    cx, cy = 110.0, h / 2.0
    t = np.radians(deg)
    nx = np.cos(t) * (xs - cx) - np.sin(t) * (ys - cy) + cx
    ny = np.sin(t) * (xs - cx) + np.cos(t) * (ys - cy) + cy
    nx = np.rint(nx).astype(int)
    ny = np.rint(ny).astype(int)
    ok = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
    out[ny[ok], nx[ok]] = 1
    return out


def write_pgm(path: str, occ: np.ndarray) -> None:
    """A binary PGM (P5): occupied 0, free 254 (map_saver values)."""
    img = np.where(occ != 0, 0, 254).astype(np.uint8)
    with open(path, "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (img.shape[1], img.shape[0]))
        f.write(img.tobytes())


def find_brk() -> str | None:
    cand = [os.environ.get("BRK"), os.path.join(REPO, "build", "brk"),
            shutil.which("brk")]
    for c in cand:
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return None


def brk_has(brk: str, command: str) -> bool:
    """Whether the brk tool implements `command` (-h exits 0)."""
    r = subprocess.run([brk, command, "-h"], capture_output=True)
    return r.returncode == 0


@pytest.fixture(scope="session")
def plan() -> np.ndarray:
    return floor_plan()


@pytest.fixture(scope="session")
def broken(plan: np.ndarray) -> np.ndarray:
    return rotated_room_map(plan)


@pytest.fixture(scope="session")
def brk_tool() -> str:
    b = find_brk()
    if b is None:
        pytest.skip("the brk tool is not built (make cli, or set $BRK)")
    return b


def example(*parts: str) -> str:
    """The path of a file under examples/; skips the test without it."""
    p = os.path.join(REPO, "examples", *parts)
    if not os.path.isfile(p):
        pytest.skip("examples/%s is absent" % "/".join(parts))
    return p


@pytest.fixture(scope="session")
def example_map() -> str:
    return example("tb3-world", "map.yaml")


@pytest.fixture(scope="session")
def unrelated_map() -> str:
    """A map of another building than example_map's: analysed against
    example_map as reference, nothing of it matches (verdict no_match)."""
    return example("aws-small-house", "map.yaml")
