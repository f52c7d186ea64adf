"""The reach envelope of an arm: the outer surface of the grasp points it can reach.

Plain numpy (no VTK here: ``actors.reach_envelope_actor`` draws it), built on the core's
forward kinematics and Jacobian, so the envelope is exactly the workspace of the arm model
within its joint limits (``docs/kinematics.md``), for the grasp the arm holds
(``Arm.hand2grasp``).

How it is built (why not with ``posture.solve_many``: see the notes of
:func:`reach_envelope`):

1. **Directions**: the vertices of an icosphere about the shoulder (subdivision 4: 2562
   directions, about 4 degrees apart; 3.7 cm apart at a 60 cm reach).
2. **Sampling**: postures drawn uniformly inside the joint limits (the elbow biased towards
   straight, where the reach is), their grasp points binned to the nearest direction; each
   direction keeps its farthest grasp point and the posture that reached it.
3. **Refinement**: each direction's best posture is perturbed within the limits, with a
   shrinking step, and the farthest points re-binned; a few rounds bring the sampled reach
   to within millimetres of the limit-bound maximum.
4. **Projection**: the farthest point of a bin lies near, not on, its direction. Each
   direction's radius is then *verified*: damped least squares inside the joint limits
   moves the grasp point onto ``radius * direction`` exactly; where it cannot get there the
   radius is reduced until it can. Every vertex of the envelope is thus a grasp point some
   posture within the limits reaches (to :data:`VERIFY_TOL_M`).

The surface is the icosphere with each vertex pushed out to its direction's radius: closed,
star-shaped about the shoulder, triangles wound outwards. It is the *outer* boundary of the
workspace: points close to the shoulder (nearer than the fully flexed elbow allows) are not
reachable although they lie inside. Directions in which no posture reaches at all (behind
and across the body, where the shoulder's limits stop the arm) get :data:`MIN_RADIUS_M`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import lru_cache

import numpy as np
from scipy.spatial import cKDTree

from workbench.core.arm import Arm
from workbench.core.kinematics import Frames, forward_many, jacobian
from workbench.core.transforms import MIRROR_X

__all__ = ["MIN_RADIUS_M", "VERIFY_TOL_M", "ReachEnvelope", "icosphere", "reach_envelope"]

#: A grasp point counts as reached on its direction when within this (metres).
VERIFY_TOL_M = 5e-4
#: The envelope's radius in a direction no posture within the limits reaches.
MIN_RADIUS_M = 0.05
#: How a radius is reduced when the projection cannot reach it: the first step, the largest,
#: and the number of attempts (steps grow by 1.6 each: 2 mm ... 30 mm, 17 cm in all).
_SHRINK_M = 0.002
_MAX_SHRINK_M = 0.03
_ATTEMPTS = 10
#: For how many attempts the sampled postures (the direction's and its neighbours') are
#: tried as seeds as well as where the last attempt ended.
_SEEDED_ATTEMPTS = 2
#: An unverified direction with at least this many verified neighbours (of 5 or 6) is
#: retried from theirs.
_HOLE_NEIGHBOURS = 4
#: Damped least-squares iterations per projection (most converge in 3-5).
_ITERATIONS = 15


def icosphere(subdivisions: int) -> tuple[np.ndarray, np.ndarray]:
    """A unit icosphere: ``(n, 3) float`` unit vertices and ``(m, 3) int`` outward faces.

    ``10 * 4**s + 2`` vertices and ``20 * 4**s`` faces for ``s`` subdivisions.
    """
    if not isinstance(subdivisions, int) or not 0 <= subdivisions <= 6:
        raise ValueError(f"subdivisions: expected an int in [0, 6], got {subdivisions!r}")
    t = (1.0 + 5.0 ** 0.5) / 2.0
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
             (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    v = np.array(verts, dtype=float)
    f = np.array(faces, dtype=np.int64)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = len(v) + inverse.reshape(3, -1).T  # (m, 3): midpoints of edges 01, 12, 20
        v = np.concatenate([v, 0.5 * (v[unique[:, 0]] + v[unique[:, 1]])])
        a, b, c = f[:, 0], f[:, 1], f[:, 2]
        ab, bc, ca = mid[:, 0], mid[:, 1], mid[:, 2]
        f = np.concatenate([np.stack(s, 1) for s in
                            ((a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca))])
    v /= np.linalg.norm(v, axis=1, keepdims=True)
    return v, f


@dataclass(frozen=True, eq=False)
class ReachEnvelope:
    """An arm's reach envelope in its shoulder frame (metres).

    Attributes
    ----------
    directions : (n, 3) float
        Unit vectors from the shoulder (the icosphere's vertices).
    radii : (n,) float
        The reach along each direction.
    faces : (m, 3) int
        Triangles over the directions, wound outwards.
    verified : (n,) bool
        Whether a posture within the limits was found reaching ``radius * direction``;
        False only where nothing is reached (the radius is then :data:`MIN_RADIUS_M`).
    side : str
        The arm, ``"right"`` or ``"left"``.
    """

    directions: np.ndarray
    radii: np.ndarray
    faces: np.ndarray
    verified: np.ndarray
    side: str

    @property
    def vertices(self) -> np.ndarray:
        """``(n, 3) float``: the surface's vertices in the shoulder frame."""
        return self.directions * self.radii[:, None]

    def radius_towards(self, points: np.ndarray) -> np.ndarray:
        """The envelope's radius along the directions of ``(k, 3)`` shoulder-frame points.

        The ray from the shoulder through each point is intersected with the surface's flat
        triangle around its direction (the surface is star-shaped about the shoulder).
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        norm = np.linalg.norm(p, axis=1)
        u = np.where(norm[:, None] > 1e-12, p / np.maximum(norm, 1e-12)[:, None],
                     [0.0, 0.0, 1.0])  # the shoulder itself: any direction
        tree = cKDTree(self.directions)
        _, nearest = tree.query(u)
        incident = _incident_faces(self.faces, len(self.directions))
        verts = self.vertices
        out = np.full(len(p), np.nan)
        for slot in range(incident.shape[1]):
            f = incident[nearest, slot]
            ok = f >= 0
            tri = self.faces[np.where(ok, f, 0)]
            d = self.directions[tri]  # (k, 3, 3) unit vertex directions
            # Barycentric coordinates of u in the cone of the triangle.
            coeff = np.linalg.solve(np.swapaxes(d, 1, 2), u[:, :, None])[:, :, 0]
            inside = ok & np.all(coeff >= -1e-9, axis=1) & np.isnan(out)
            a, b, c = verts[tri[:, 0]], verts[tri[:, 1]], verts[tri[:, 2]]
            n = np.cross(b - a, c - a)
            with np.errstate(divide="ignore", invalid="ignore"):
                s = np.sum(n * a, axis=1) / np.sum(n * u, axis=1)
            out[inside] = s[inside]
        # (a direction on no fan of its nearest vertex, numerically: that vertex's radius)
        missing = np.isnan(out)
        out[missing] = self.radii[nearest[missing]]
        return out

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether ``(k, 3)`` shoulder-frame points lie inside the surface (bool ``(k,)``)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        return np.linalg.norm(p, axis=1) < self.radius_towards(p)


def _incident_faces(faces: np.ndarray, n: int) -> np.ndarray:
    """``(n, 6) int``: the faces around each vertex, padded with -1."""
    flat = faces.reshape(-1)
    order = np.argsort(flat, kind="stable")
    counts = np.bincount(flat, minlength=n)
    width = int(counts.max())
    out = np.full((n, width), -1, dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank = np.arange(len(flat)) - np.repeat(starts, counts)
    out[flat[order], rank] = order // 3
    return out


class _DirectionBins:
    """Nearest icosphere vertex of unit vectors, by a latitude-longitude lookup table.

    Binning is only the sampling's heuristic (every radius is verified on its exact
    direction afterwards), so the table's cells (a fraction of the vertex spacing) may put
    a point on a neighbour of its nearest vertex; in exchange a lookup costs an index, not a
    tree search.
    """

    def __init__(self, directions: np.ndarray, n_lat: int = 360) -> None:
        self.n_lat, self.n_lon = n_lat, 2 * n_lat
        lat = (np.arange(self.n_lat) + 0.5) / self.n_lat * np.pi - np.pi / 2
        lon = (np.arange(self.n_lon) + 0.5) / self.n_lon * 2 * np.pi - np.pi
        la, lo = np.meshgrid(lat, lon, indexing="ij")
        u = np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], -1)
        _, idx = cKDTree(directions).query(u.reshape(-1, 3))
        self.table = idx.reshape(self.n_lat, self.n_lon)

    def __call__(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(radii, bin index)`` of ``(k, 3)`` points about the origin."""
        r = np.linalg.norm(points, axis=1)
        z = np.clip(points[:, 2] / np.maximum(r, 1e-12), -1.0, 1.0)
        i = np.minimum(((np.arcsin(z) + np.pi / 2) / np.pi * self.n_lat).astype(np.int64),
                       self.n_lat - 1)
        lon = np.arctan2(points[:, 1], points[:, 0])
        j = np.minimum(((lon + np.pi) / (2 * np.pi) * self.n_lon).astype(np.int64),
                       self.n_lon - 1)
        return r, self.table[i, j]


@lru_cache(maxsize=8)
def _bins(subdivisions: int) -> _DirectionBins:
    return _DirectionBins(icosphere(subdivisions)[0], n_lat=90 * 2 ** (subdivisions // 2))


def _vertex_neighbours(faces: np.ndarray, n: int) -> np.ndarray:
    """``(n, k) int``: each vertex's neighbours along the edges, padded with -1."""
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    both = np.concatenate([edges, edges[:, ::-1]])
    order = np.argsort(both[:, 0], kind="stable")
    both = both[order]
    counts = np.bincount(both[:, 0], minlength=n)
    out = np.full((n, int(counts.max())), -1, dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank = np.arange(len(both)) - np.repeat(starts, counts)
    out[both[:, 0], rank] = both[:, 1]
    return out


def _bin_max(r: np.ndarray, idx: np.ndarray, q: np.ndarray, best_r: np.ndarray,
             best_q: np.ndarray) -> None:
    """Keep, per bin, the sample farthest out (in place)."""
    order = np.argsort(r)
    cand_r = np.full_like(best_r, -1.0)
    cand_q = np.zeros_like(best_q)
    cand_r[idx[order]] = r[order]  # the last write per bin is its largest radius
    cand_q[idx[order]] = q[order]
    better = cand_r > best_r
    best_r[better] = cand_r[better]
    best_q[better] = cand_q[better]


def _grasp_points(arm: Arm, q: np.ndarray) -> np.ndarray:
    return forward_many(arm, q).grasp[:, :3, 3]


def _project(arm: Arm, q: np.ndarray, targets: np.ndarray, iterations: int):
    """Damped least squares inside the limits from ``q`` towards ``targets`` (right arm).

    Rows stop iterating once within :data:`VERIFY_TOL_M`, or once stalled (a step that gains
    less than 2 %: stuck against a joint limit). Returns the postures, their grasp points and
    their distances from the targets.
    """
    lo, hi = arm.lower, arm.upper
    damping = 1e-4
    q = np.array(q, dtype=float)
    g = np.empty_like(targets)
    err = np.full(len(q), np.inf)
    active = np.arange(len(q))
    for it in range(iterations + 1):
        frames = forward_many(arm, q[active])
        g[active] = frames.grasp[:, :3, 3]
        e = targets[active] - g[active]
        prev = err[active]
        err[active] = np.linalg.norm(e, axis=1)
        moving = (err[active] >= VERIFY_TOL_M) & (err[active] < 0.98 * prev)
        if it == iterations or not moving.any():
            break
        active, e = active[moving], e[moving]
        sub = Frames(*(getattr(frames, f.name)[moving] for f in fields(Frames)))
        jac = jacobian(arm, q[active], sub)[:, :3, :]
        jjt = jac @ np.swapaxes(jac, 1, 2) + damping * np.eye(3)
        step = np.swapaxes(jac, 1, 2) @ np.linalg.solve(jjt, e[:, :, None])
        q[active] = np.clip(q[active] + step[:, :, 0], lo, hi)
    return q, g, err


def _fill_holes(arm: Arm, directions: np.ndarray, radii: np.ndarray, verified: np.ndarray,
                reached_q: np.ndarray, around: np.ndarray) -> None:
    """Retry unverified directions most of whose neighbours are verified (in place).

    Such a direction is more likely a projection that failed than a hole in the workspace:
    it is retried from each verified neighbour's posture, at the smallest of their radii and
    nearer, so that the surface does not show a spike down to the shoulder for it.
    """
    nb_ok = np.where(around >= 0, verified[np.maximum(around, 0)], False)
    holes = np.flatnonzero(~verified & (nb_ok.sum(axis=1) >= _HOLE_NEIGHBOURS))
    if not len(holes):
        return
    nb_r = np.where(nb_ok[holes], radii[np.maximum(around[holes], 0)], np.inf)
    start = nb_r.min(axis=1)
    for fraction in (1.0, 0.95, 0.88, 0.8):
        for slot in range(around.shape[1]):
            left = holes[~verified[holes]]
            if not len(left):
                return
            k = np.searchsorted(holes, left)
            seed_of = around[left, slot]
            usable = (seed_of >= 0) & verified[np.maximum(seed_of, 0)]
            left, k, seed_of = left[usable], k[usable], seed_of[usable]
            if not len(left):
                continue
            r = fraction * start[k]
            q, _, err = _project(arm, reached_q[seed_of], directions[left] * r[:, None],
                                 iterations=_ITERATIONS)
            won = err < VERIFY_TOL_M
            verified[left[won]] = True
            radii[left[won]] = r[won]
            reached_q[left[won]] = q[won]


def reach_envelope(arm: Arm, subdivisions: int = 4, samples: int = 40_000,
                   refine_rounds: int = 8, perturbations: int = 8,
                   seed: int = 0) -> ReachEnvelope:
    """The reach envelope of ``arm`` holding its grasp, in its shoulder frame.

    Parameters
    ----------
    arm : Arm
        Segment lengths, joint limits and the grasp (``hand2grasp``) that is reached with.
    subdivisions : int
        Of the icosphere of directions (3: 642 directions, 4: 2562, 5: 10242).
    samples : int
        Random postures of the first pass.
    refine_rounds : int
        Perturbation rounds about each direction's best posture.
    perturbations : int
        Perturbed postures per direction and round.
    seed : int
        The random generator's seed: the same arguments give the same envelope.

    Returns
    -------
    ReachEnvelope

    Notes
    -----
    ``posture.solve_many`` decides reach for the analysis, but as a sampler of the boundary
    it is slow: a target it cannot reach in closed form goes through the iterative final
    adjustment, 20-40 ms each (measured: 150-230 mixed targets per second, against about
    2000 per second for the closed-form stages alone), and half the targets of any boundary
    search are such. The workspace within the limits is what the engine reaches where it
    converges: in front of the body the two agree to a millimetre
    (``tests/render/test_envelope.py``). Across the chest, where the shoulder's limits
    make the workspace's edge ragged, the surface is coarser (a few centimetres); that is
    inside the torso, where no control is.

    About a second for the default 2562 directions (2 cores, numpy); the scene view caches
    one envelope per body and arm.
    """
    if not isinstance(arm, Arm):
        raise ValueError(f"arm: expected an Arm, got {type(arm).__name__}")
    if not isinstance(samples, int) or samples < 1000:
        raise ValueError(f"samples: expected an int >= 1000, got {samples!r}")
    side = arm.side
    right = arm.with_side("right")  # the left arm is its mirror image: mirror at the end
    directions, faces = icosphere(subdivisions)
    n = len(directions)
    bins = _bins(subdivisions)
    rng = np.random.default_rng(seed)
    lo, hi = right.lower, right.upper

    best_r = np.full(n, -1.0)
    best_q = np.zeros((n, 7))
    q = rng.uniform(lo, hi, (samples, 7))
    q[:, 3] = lo[3] + (hi[3] - lo[3]) * rng.random(samples) ** 3
    r, idx = bins(_grasp_points(right, q))
    _bin_max(r, idx, q, best_r, best_q)

    neighbours = _incident_faces(faces, n)
    k = int(perturbations)
    for round_ in range(refine_rounds):
        # Empty directions are seeded from a neighbour's best posture, so that regions the
        # first pass missed fill in from their edges.
        seeded = best_r > 0
        empty = np.flatnonzero(~seeded)
        if len(empty):
            nb_faces = neighbours[empty]
            nb_verts = faces[np.where(nb_faces >= 0, nb_faces, 0)].reshape(len(empty), -1)
            nb_r = best_r[nb_verts]
            pick = nb_verts[np.arange(len(empty)), np.argmax(nb_r, axis=1)]
            has = best_r[pick] > 0
            best_q[empty[has]] = best_q[pick[has]]
        sources = np.flatnonzero(seeded | (best_q.any(axis=1)))
        sigma = np.radians(25.0) * 0.72 ** round_
        qq = np.repeat(best_q[sources], k, axis=0)
        qq = np.clip(qq + rng.normal(0.0, sigma, qq.shape), lo, hi)
        r, idx = bins(_grasp_points(right, qq))
        _bin_max(r, idx, qq, best_r, best_q)

    # Verify every radius on its exact direction, reducing it where it cannot be reached.
    radii = np.where(best_r > 0, best_r, MIN_RADIUS_M)
    verified = np.zeros(n, dtype=bool)
    todo = np.flatnonzero(best_r > 0)
    q = best_q[todo]
    around = _vertex_neighbours(faces, n)
    reached_q = np.zeros((n, 7))
    for attempt in range(_ATTEMPTS):
        targets = directions[todo] * radii[todo, None]
        q, g, err = _project(right, q, targets, iterations=_ITERATIONS)
        ok = err < VERIFY_TOL_M
        # A projection stuck against a limit may get there from the sampled posture of the
        # direction or of a neighbour.
        seeds = [todo] + [around[todo, slot] for slot in range(around.shape[1])]
        for seed_all in seeds if attempt < _SEEDED_ATTEMPTS else ():
            if ok.all():
                break
            bad = np.flatnonzero(~ok)
            seed_of = seed_all[bad]
            usable = (seed_of >= 0) & (best_r[np.maximum(seed_of, 0)] > 0)
            bad, seed_of = bad[usable], seed_of[usable]
            if not len(bad):
                continue
            q2, g2, err2 = _project(right, best_q[seed_of], targets[bad],
                                    iterations=_ITERATIONS)
            won = err2 < VERIFY_TOL_M
            q[bad[won]], g[bad[won]], ok[bad[won]] = q2[won], g2[won], True
        verified[todo[ok]] = True
        reached_q[todo[ok]] = q[ok]
        # Where the target is not reached, try nearer: where the projection got to along
        # the direction if it ended close to it (the shortfall is then radial), and at least
        # a step nearer.
        along = np.sum(g * directions[todo], axis=1)
        off_ray = np.linalg.norm(g - along[:, None] * directions[todo], axis=1)
        keep = ~ok
        todo, q, along, off_ray = todo[keep], q[keep], along[keep], off_ray[keep]
        if not len(todo):
            break
        step = min(_SHRINK_M * 1.6 ** attempt, _MAX_SHRINK_M)
        guess = np.where(off_ray < 0.01, np.minimum(radii[todo] - step, along),
                         radii[todo] - step)
        radii[todo] = np.maximum(guess, MIN_RADIUS_M)
    # Directions never verified fall back to the minimum: no posture was found there.
    radii[todo] = MIN_RADIUS_M
    _fill_holes(right, directions, radii, verified, reached_q, around)

    if side == "left":
        directions = directions @ MIRROR_X
        faces = faces[:, ::-1].copy()  # a mirror turns the winding inside out
    for arr in (directions, radii, faces, verified):
        arr.setflags(write=False)
    return ReachEnvelope(directions=directions, radii=radii, faces=faces, verified=verified,
                         side=side)
