"""The binding gives the brk tool's bytes for the same inputs and seed.

Runs the brk tool ($BRK, build/brk of the repository, or PATH); skipped
without it, and per command while a command is not built.
"""

from __future__ import annotations

import glob
import gzip
import os
import shutil
import subprocess

import numpy as np
import pytest

import libbrk
from conftest import brk_has, example

SHARED_LOGS = os.environ.get("BRK_SHARED", "/work/shared") + "/logs"


def run(brk, *args, cwd=None):
    r = subprocess.run([brk, *map(str, args)], capture_output=True,
                       cwd=cwd)
    assert r.returncode == 0, r.stderr.decode(errors="replace")
    return r.stdout


def need(brk, command):
    if not brk_has(brk, command):
        pytest.skip("brk %s is not built yet" % command)


@pytest.fixture(scope="module")
def map_pair(tmp_path_factory, plan, broken):
    """ref.yaml and map.yaml (0.05 m) written by the binding."""
    d = tmp_path_factory.mktemp("pair")
    ref = libbrk.Grid.from_array(plan, resolution=0.05)
    m = libbrk.Grid.from_array(broken, resolution=0.05,
                               origin=(-1.0, 2.0, 0.0))
    ref.write(str(d / "ref.yaml"), str(d / "ref.pgm"))
    m.write(str(d / "map.yaml"), str(d / "map.pgm"))
    return str(d / "ref.yaml"), str(d / "map.yaml")


@pytest.mark.parametrize("seed, params", [(1, {}), (4, {"dist_max": 6})])
def test_cli_analyze_json_bytes(brk_tool, map_pair, seed, params):
    need(brk_tool, "analyze")
    ref, m = map_pair
    argv = ["analyze", "-s", seed]
    for k, v in params.items():
        argv += ["-P", "%s=%s" % (k, v)]
    labels = os.path.join(os.path.dirname(ref), "labels%d.pgm" % seed)
    cli = run(brk_tool, *argv, "--json", "-", "-l", labels, ref, m)
    report = libbrk.analyze(ref, m, seed=seed, **params)
    py = report.to_json()
    assert cli.decode() == py
    np.testing.assert_array_equal(read_pgm16(labels), report.labels)
    # and the same from numpy arrays with the same resolution
    a = libbrk.read_map(ref).to_array()
    b = libbrk.read_map(m).to_array()
    ga = libbrk.Grid.from_array(a, nonzero=False, resolution=0.05)
    gb = libbrk.Grid.from_array(b, nonzero=False, resolution=0.05)
    assert libbrk.analyze(ga, gb, seed=seed, **params).to_json() == py


def test_cli_register_json_bytes(brk_tool, map_pair):
    need(brk_tool, "register")
    ref, m = map_pair
    cli = run(brk_tool, "register", "-s", 3, "--json", "-", ref, m)
    py = libbrk.register(ref, m, seed=3)
    assert cli.decode() == py.to_json()
    # with parameters and an initial guess (degrees on the command line)
    # 6 degrees off the pose found, inside the range searched
    guess = py.pose.theta_deg + 6.0
    cli = run(brk_tool, "register", "-s", 5, "-P", "dist_max=6", "-P",
              "angle_range=10", "--initial", "%.17g,3,-2" % guess, "--json",
              "-", ref, m)
    py = libbrk.register(ref, m, seed=5, dist_max=6, angle_range=10,
                         initial=(np.radians(guess), 3.0, -2.0),
                         accept_rejected=True)
    assert cli.decode() == py.to_json()


def test_cli_register_rejected_json_bytes(brk_tool, map_pair, tmp_path,
                                          plan):
    need(brk_tool, "register")
    ref, _ = map_pair
    rng = np.random.default_rng(0)
    noise = (rng.random(plan.shape) < 0.01).astype(np.uint8)
    m = str(tmp_path / "noise.yaml")
    libbrk.Grid.from_array(noise, resolution=0.05).write(
        m, str(tmp_path / "noise.pgm"))
    r = subprocess.run([brk_tool, "register", "-s", "1", "-P",
                        "min_confidence=1", "--json", "-", ref, m],
                       capture_output=True)
    assert r.returncode == 1
    with pytest.raises(libbrk.RegistrationRejected) as e:
        libbrk.register(ref, m, seed=1, min_confidence=1)
    assert r.stdout.decode() == e.value.registration.to_json()


def read_pgm16(path):
    """A binary PGM (P5) with maxval > 255: big-endian 16-bit samples."""
    data = open(path, "rb").read()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    assert fields[0] == b"P5" and int(fields[3]) > 255
    w, h = int(fields[1]), int(fields[2])
    return np.frombuffer(data[pos + 1:], ">u2", count=w * h).reshape(h, w)


@pytest.mark.parametrize("max_dist", [None, 5])
def test_cli_dt_equal(brk_tool, tmp_path, map_pair, max_dist):
    need(brk_tool, "dt")
    ref, _ = map_pair
    out = str(tmp_path / "dt.pgm")
    extra = [] if max_dist is None else ["-m", max_dist]
    run(brk_tool, "dt", *extra, "-o", out, ref)
    d = libbrk.dt_manhattan(ref, max_dist)
    np.testing.assert_array_equal(read_pgm16(out), np.minimum(d, 65535))


def test_cli_perturb_truth_bytes(brk_tool, tmp_path, example_map):
    need(brk_tool, "perturb")
    out = tmp_path / "out"
    run(brk_tool, "perturb", "-q", "-s", 3, "-P", "bumps=1", example_map,
        str(out))
    s = libbrk.perturb(example_map, seed=3, bumps=1)
    assert (out / "truth.json").read_text() == s.to_json()
    for name, grid in (("map.yaml", s.map), ("ref.yaml", s.reference)):
        cli_grid = libbrk.read_map(str(out / name))
        np.testing.assert_array_equal(cli_grid.to_array(), grid.to_array())
        assert cli_grid.resolution == pytest.approx(grid.resolution)


def test_cli_perturb_carmen_truth_bytes(brk_tool, tmp_path):
    need(brk_tool, "perturb")
    logs = sorted(glob.glob(os.path.join(SHARED_LOGS, "*", "*.log.gz")),
                  key=os.path.getsize)
    if not logs:
        pytest.skip("no CARMEN logs under %s" % SHARED_LOGS)
    plain = tmp_path / "run.log"
    with gzip.open(logs[0], "rb") as src, open(plain, "wb") as dst:
        shutil.copyfileobj(src, dst)
    out = tmp_path / "out"
    run(brk_tool, "perturb", "-q", "-s", 2, "--carmen", plain,
        "--resolution", 0.1, str(out))
    s = libbrk.perturb_carmen(str(plain), 0.1, seed=2)
    assert (out / "truth.json").read_text() == s.to_json()


def test_cli_analyze_no_match_json_bytes(brk_tool, example_map,
                                         unrelated_map, tmp_path):
    # nothing matches: brk analyze exits 3 and still writes the report,
    # with "n_bn": null and "t_global": null, as the binding's to_json()
    need(brk_tool, "analyze")
    labels = str(tmp_path / "labels.pgm")
    r = subprocess.run([brk_tool, "analyze", "-s", "1", "--json", "-", "-l",
                        labels, example_map, unrelated_map],
                       capture_output=True)
    assert r.returncode == 3, r.stderr.decode(errors="replace")
    report = libbrk.analyze(example_map, unrelated_map, seed=1)
    assert report.verdict == "no_match" and report.n_bn is None
    assert r.stdout.decode() == report.to_json()
    np.testing.assert_array_equal(read_pgm16(labels), report.labels)


@pytest.mark.parametrize("params", [{"walls": 1}, {"max_conflict": 0.01},
                                    {"min_explained": 1.0}])
def test_cli_analyze_new_parameters_json_bytes(brk_tool, params):
    need(brk_tool, "analyze")
    ref = example("tb3-world-broken", "ref.yaml")
    m = example("tb3-world-broken", "map.yaml")
    argv = ["analyze", "-s", "3", "--json", "-"]
    for k, v in params.items():
        argv += ["-P", "%s=%s" % (k, v)]
    cli = run(brk_tool, *argv, ref, m)
    assert cli.decode() == libbrk.analyze(ref, m, seed=3, **params).to_json()
