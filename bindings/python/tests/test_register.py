"""register: recovers a known transform, determinism, masks, rejection."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import libbrk


def apply(pose, pts):
    th, tx, ty = pose
    c, s = math.cos(th), math.sin(th)
    x, y = pts[:, 0], pts[:, 1]
    return np.stack([c * x - s * y + tx, s * x + c * y + ty], axis=1)


@pytest.fixture(scope="module")
def moved(plan):
    true = (math.radians(30.0), 12.0, -5.0)
    return true, libbrk.Grid.from_array(plan).transform(true)


def test_register_recovers_known_transform(plan, moved):
    true, m = moved
    r = libbrk.register(plan, m, seed=1)
    assert r.accepted and r.reason == ""
    # The result maps map cells onto the reference: T_result o T_true ~ id
    pts = np.array([[0.0, 0.0], [150.0, 0.0], [0.0, 120.0], [75.0, 60.0]])
    back = apply(r.pose, apply(true, pts))
    assert np.abs(back - pts).max() < 2.0
    assert r.theta_deg == pytest.approx(-30.0, abs=1.0)
    assert 0.0 <= r.confidence <= 1.0
    assert r.hypotheses and r.hypotheses[0].theta == r.theta
    assert r.hypotheses[0].score == r.score
    assert set(r.parts) >= {"score", "d_psi", "agree", "disagree",
                            "overlap", "confidence", "evaluations"}


def test_register_json_is_the_c_text(plan, moved):
    _, m = moved
    r = libbrk.register(plan, m, seed=1)
    doc = json.loads(r.to_json())
    assert doc["theta_deg"] == pytest.approx(r.theta_deg)
    assert doc["tx"] == pytest.approx(r.tx) and doc["ty"] == pytest.approx(
        r.ty)
    n = libbrk.lib.brk_registration_json(r._ptr, 0.0, libbrk.ffi.NULL, 0)
    assert len(r.to_json().encode()) == n


def test_register_is_deterministic(plan, moved):
    _, m = moved
    a = libbrk.register(plan, m, seed=7)
    b = libbrk.register(plan, m, seed=7)
    ctx = libbrk.Context(seed=7)
    c = libbrk.register(plan, m, context=ctx)
    assert a.to_json() == b.to_json() == c.to_json()


def test_register_initial_guess_and_params(plan, moved):
    true, m = moved
    guess = (-true[0], -7.9, 10.3)
    r = libbrk.register(plan, m, seed=3, initial=guess, angle_range=5,
                        shift_range=10)
    assert r.theta_deg == pytest.approx(-30.0, abs=1.0)
    with pytest.raises(ValueError):
        libbrk.register(plan, m, initial=(0.0, 1.0))
    with pytest.raises(ValueError):
        libbrk.register(plan, m, initial=(float("nan"), 0.0, 0.0))
    with pytest.raises(TypeError):
        libbrk.register(plan, m, no_such=1)
    with pytest.raises(libbrk.OutOfRange):
        libbrk.register(plan, m, dist_max=float("nan"))


def test_register_masks(plan, moved):
    _, m = moved
    weight = np.full(plan.shape, 255, np.uint8)
    mask = np.ones(m.shape, bool)
    a = libbrk.register(plan, m, seed=2, ref_weight=weight, map_mask=mask)
    b = libbrk.register(plan, m, seed=2)
    assert a.to_json() == b.to_json()
    with pytest.raises(ValueError):
        libbrk.register(plan, m, ref_weight=np.ones((3, 3), np.uint8))
    with pytest.raises(ValueError):
        libbrk.register(plan, m, ref_weight=np.full(plan.shape, 300.0))
    with pytest.raises(ValueError):
        libbrk.register(plan, m, map_mask=np.full(m.shape, np.nan))


def test_register_rejected_raises_with_the_result(plan):
    rng = np.random.default_rng(0)
    noise = (rng.random(plan.shape) < 0.01).astype(np.uint8)
    with pytest.raises(libbrk.RegistrationRejected) as e:
        libbrk.register(plan, noise, seed=1, min_confidence=1.0)
    reg = e.value.registration
    assert isinstance(reg, libbrk.Registration)
    assert not reg.accepted and reg.reason
    assert e.value.status == libbrk.lib.BRK_E_REJECTED
    r = libbrk.register(plan, noise, seed=1, min_confidence=1.0,
                        accept_rejected=True)
    assert not r.accepted and r.reason == reg.reason
    assert json.loads(r.to_json())["accepted"] is False


def test_register_empty_map_raises(plan):
    with pytest.raises(libbrk.EmptyGrid):
        libbrk.register(plan, np.zeros_like(plan), seed=1)
    with pytest.raises(libbrk.EmptyGrid):
        libbrk.register(np.zeros_like(plan), plan, seed=1)


def test_register_resolution_of_the_pair(plan, moved):
    # metres come from the reference's resolution, else the map's
    # (brk_grid_pair_resolution), as in brk register
    _, m = moved
    cells = m.to_array()
    for ref_res, map_res, want in ((0.05, 0.0, 0.05), (0.0, 0.05, 0.05),
                                   (0.05, 0.05, 0.05), (0.0, 0.0, 0.0)):
        a = libbrk.Grid.from_array(plan, resolution=ref_res)
        b = libbrk.Grid.from_array(cells, nonzero=False, resolution=map_res)
        r = libbrk.register(a, b, seed=1)
        assert r.resolution == want
        assert ("tx_m" in json.loads(r.to_json())) == (want > 0)


def test_register_resolution_mismatch_raises(plan, moved):
    _, m = moved
    a = libbrk.Grid.from_array(plan, resolution=0.05)
    b = libbrk.Grid.from_array(m.to_array(), nonzero=False, resolution=0.1)
    with pytest.raises(libbrk.ResolutionMismatch):
        libbrk.register(a, b)
