"""The reach envelope: a closed surface about the shoulder that agrees with the engine."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from workbench.core.arm import Arm
from workbench.core.envelope import MIN_RADIUS_M, icosphere, reach_envelope
from workbench.core.posture import solve_many
from workbench.core.transforms import MIRROR_X


def _winding_number(vertices, faces, point) -> float:
    """The generalised winding number of a closed surface about a point (1 inside, 0
    outside): the solid angles of its triangles (Van Oosterom and Strackee) over 4 pi."""
    a, b, c = (vertices[faces[:, i]] - point for i in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    num = np.sum(a * np.cross(b, c), axis=1)
    den = (la * lb * lc + np.sum(a * b, axis=1) * lc + np.sum(b * c, axis=1) * la
           + np.sum(c * a, axis=1) * lb)
    return float(np.sum(2.0 * np.arctan2(num, den)) / (4.0 * np.pi))


@pytest.fixture(scope="module")
def envelopes():
    out = {}
    for side in ("right", "left"):
        arm = Arm.preset("50M", side=side)
        out[side] = (arm, reach_envelope(arm))
    return out


def test_icosphere_is_a_closed_unit_sphere():
    v, f = icosphere(3)
    assert len(v) == 642 and len(f) == 1280
    assert np.allclose(np.linalg.norm(v, axis=1), 1.0)
    mesh = trimesh.Trimesh(v, f, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0
    with pytest.raises(ValueError, match="subdivisions"):
        icosphere(9)


@pytest.mark.parametrize("side", ["right", "left"])
def test_envelope_is_closed_and_contains_the_shoulder(envelopes, side):
    _, env = envelopes[side]
    mesh = trimesh.Trimesh(env.vertices, env.faces, process=False)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume > 0  # wound outwards
    assert env.contains(np.zeros((1, 3)))[0]
    assert _winding_number(env.vertices, env.faces, np.zeros(3)) == pytest.approx(1.0)
    assert np.all(env.radii >= MIN_RADIUS_M)
    # nothing beyond the arm's longest reach: shoulder-wrist plus wrist-grasp
    arm, _ = envelopes[side]
    assert env.radii.max() <= arm.reach_m + np.linalg.norm(arm.hand2grasp[:3, 3]) + 1e-6
    # most directions are reached (not the ones behind and across the body)
    assert env.verified.mean() > 0.9


def test_left_envelope_mirrors_the_right(envelopes):
    _, right = envelopes["right"]
    _, left = envelopes["left"]
    assert np.allclose(left.vertices, right.vertices @ MIRROR_X)


def _working_targets(env, side, n=160, seed=3):
    """Targets in front of the body (not across the chest, not near the shoulder), from 0.6
    to 1.35 times the envelope's radius in their direction."""
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(6 * n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    medial = -d[:, 0] if side == "right" else d[:, 0]
    d = d[(d[:, 1] > 0.2) & (medial < 0.7)][:n]
    r = env.radius_towards(d)
    rho = r * rng.uniform(0.6, 1.35, len(d))
    keep = rho > 0.25
    return d[keep] * rho[keep, None], r[keep], rho[keep]


@pytest.mark.parametrize("side", ["right", "left"])
def test_envelope_agrees_with_the_engine(envelopes, side):
    """Every target the engine reaches is inside (within 2 mm), every target it does not
    reach is outside (within 2 mm): the surface is the engine's reach boundary."""
    arm, env = envelopes[side]
    p, r, rho = _working_targets(env, side)
    batch = solve_many(arm, p)
    assert 0.2 < batch.converged.mean() < 0.9  # both kinds are tested
    inside = env.contains(p)
    tol = 0.002
    reached_outside = batch.converged & (rho > r + tol)
    missed_inside = ~batch.converged & (rho < r - tol)
    assert not reached_outside.any(), (p[reached_outside], rho[reached_outside] - r[
        reached_outside])
    assert not missed_inside.any(), (p[missed_inside], r[missed_inside] - rho[missed_inside])
    assert np.all(inside[batch.converged & (rho < r - tol)])
    assert not np.any(inside[~batch.converged & (rho > r + tol)])


def test_envelope_is_deterministic(envelopes):
    """(Its speed is measured by tests/bench/bench_reports.py, not asserted here.)"""
    arm, env = envelopes["right"]
    again = reach_envelope(arm)
    assert np.array_equal(again.radii, env.radii)


def test_envelope_refuses_a_non_arm():
    with pytest.raises(ValueError, match="arm"):
        reach_envelope("50M")
