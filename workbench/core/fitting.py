"""Primitives fitted to a part's faces: what the designer tags a control with, from the faces
they picked (:func:`fit_primitive`), by least squares on the points and normals sampled
from them; each fit says how well it fits (:class:`FitResult`).

Pure: numpy, scipy (imported by the fits that use it); no Qt, no VTK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.primitives import (
    _CLASSES,
    PRIMITIVE_KINDS,
    Box,
    Cylinder,
    Primitive,
    PushPoint,
    Rod,
    Sphere,
    _canonical_sign,
    _normals,
    _points,
    suggest_kind,
)
from workbench.core.transforms import is_number

__all__ = ["PLANE_FLATNESS", "PLANE_NORMAL_AGREEMENT_DEG", "FitResult", "fit_box",
           "fit_cylinder", "fit_plane", "fit_primitive", "fit_sphere"]


#: A patch is taken as a plane (a push point) when its RMS distance from the fitted plane is
#: below this fraction of its extent and its face normals agree with the plane normal.
PLANE_FLATNESS = 0.01


PLANE_NORMAL_AGREEMENT_DEG = 10.0


# ---------------------------------------------------------------------------------------
# Fitting
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FitResult:
    """How well a primitive fits the points it was fitted to.

    Attributes
    ----------
    rms_m, max_m : float
        RMS and largest absolute distance (m) of the points from the primitive's surface.
    n_points : int
        Points the fit used (a patch fit drops cap and bore points: see
        :func:`fit_primitive`).
    """

    rms_m: float
    max_m: float
    n_points: int


def _result(residuals: np.ndarray) -> FitResult:
    r = np.abs(np.asarray(residuals, dtype=float))
    return FitResult(float(np.sqrt(np.mean(r * r))), float(np.max(r)), int(r.size))


def _perpendicular_basis(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.eye(3)[int(np.argmin(np.abs(a)))]
    e1 = np.cross(a, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(a, e1)


def _circle_kasa(xy: np.ndarray) -> tuple[np.ndarray, float]:
    """Algebraic circle fit (Kasa): a linear start for the geometric fit."""
    a = np.column_stack([2.0 * xy, np.ones(len(xy))])
    b = np.sum(xy * xy, axis=1)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    centre = sol[:2]
    r2 = sol[2] + centre @ centre
    return centre, float(np.sqrt(r2)) if r2 > 0 else float(np.sqrt(np.mean(b)))


def _cylinder_from_axis(pts: np.ndarray, a0: np.ndarray, loss: str = "linear",
                        f_scale: float = 1.0):
    """Geometric least-squares cylinder started from axis ``a0`` (points already scaled).

    The axis is ``normalise(a0 + u e1 + v e2)`` and passes through ``p0 + s e1 + t e2``
    (``e1, e2`` perpendicular to ``a0``): four line parameters and the radius, so the problem
    has no gauge freedom left for least_squares to wander in.
    """
    e1, e2 = _perpendicular_basis(a0)
    centre2, r0 = _circle_kasa(np.column_stack([pts @ e1, pts @ e2]))
    p0 = centre2[0] * e1 + centre2[1] * e2

    def line(x):
        a = a0 + x[0] * e1 + x[1] * e2
        a = a / np.linalg.norm(a)
        return a, p0 + x[2] * e1 + x[3] * e2

    def residuals(x):
        a, p = line(x)
        d = pts - p
        radial = d - np.outer(d @ a, a)
        return np.linalg.norm(radial, axis=1) - x[4]

    from scipy.optimize import least_squares  # here: its import costs 0.35 s of every start

    sol = least_squares(residuals, np.array([0.0, 0.0, 0.0, 0.0, r0]), loss=loss,
                        f_scale=f_scale, x_scale="jac", method="trf")
    a, p = line(sol.x)
    return a, p, abs(float(sol.x[4])), residuals(sol.x)


def _axial_extent(pts: np.ndarray, a: np.ndarray, p: np.ndarray):
    t = (pts - p) @ a
    lo, hi = float(np.min(t)), float(np.max(t))
    return p + 0.5 * (lo + hi) * a, hi - lo


def _scaled(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre and scale points so least_squares works on numbers near 1 whatever the unit."""
    c = points.mean(axis=0)
    s = float(np.sqrt(np.mean(np.sum((points - c) ** 2, axis=1))))
    if s <= 0.0:
        raise ValueError("points: all points coincide")
    return (points - c) / s, c, s


def _cylinder_axis_candidates(pts: np.ndarray, normals: np.ndarray | None) -> list[np.ndarray]:
    cands: list[np.ndarray] = []
    if normals is not None:
        # The axis is the direction most perpendicular to the surface normals: the smallest
        # eigenvector of their scatter (the cylinder side's normals all lie in the plane
        # perpendicular to the axis).
        _, vecs = np.linalg.eigh(normals.T @ normals)
        cands.append(vecs[:, 0])
    _, _, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)
    cands.extend(vt)
    unique: list[np.ndarray] = []
    for c in cands:
        if all(abs(float(c @ u)) < 0.999 for u in unique):
            unique.append(c / np.linalg.norm(c))
    return unique


def fit_cylinder(points, normals=None) -> tuple[Cylinder, FitResult]:
    """Least-squares cylinder through points on its side surface.

    A good start decides whether least squares finds the cylinder: with ``normals`` the start
    axis is the direction most perpendicular to them (smallest eigenvector of the normals'
    scatter), which works even for a small patch (a 90 deg sector) of the side; the PCA axes
    of the points are tried as well, and the geometric fit (axis direction, axis point, radius;
    scipy's least_squares) with the smallest residual wins. Length and centre come from the
    points' extent along the axis.

    Parameters
    ----------
    points : (n, 3) float
        Points on the side surface (m), n >= 6. Cap points must be left out (they are not on
        the side: :func:`fit_primitive` selects side points by their normals).
    normals : (n, 3) float, optional
        Outward surface normals at the points.

    Returns
    -------
    (Cylinder, FitResult)
        The residual is each point's distance from the side surface, ``|dist to axis - r|``.
    """
    pts = _points(points, "points", 6)
    nrm = _normals(normals, len(pts))
    scaled, c, s = _scaled(pts)
    best = None
    for a0 in _cylinder_axis_candidates(scaled, nrm):
        a, p, r, res = _cylinder_from_axis(scaled, a0)
        cost = float(np.mean(res * res))
        if best is None or cost < best[0]:
            best = (cost, a, p, r)
    _, a, p, r = best
    a = _canonical_sign(a)
    p = c + s * p
    centre, length = _axial_extent(pts, a, p)
    radius = s * r
    d = pts - centre
    residuals = np.linalg.norm(d - np.outer(d @ a, a), axis=1) - radius
    return Cylinder(centre, a, radius, max(length, 1e-9)), _result(residuals)


def fit_sphere(points) -> tuple[Sphere, FitResult]:
    """Sphere through points on its surface: algebraic fit, then geometric refinement.

    The algebraic fit (``|x|^2 = 2 c.x + k``, linear) needs no start and is exact on perfect
    data; it is biased under noise on a small patch, so a geometric least-squares fit of
    ``|x - c| - r`` refines it.

    Parameters
    ----------
    points : (n, 3) float
        n >= 4 points, not all in one plane (m).

    Returns
    -------
    (Sphere, FitResult)
    """
    pts = _points(points, "points", 4)
    scaled, c, s = _scaled(pts)
    a = np.column_stack([2.0 * scaled, np.ones(len(scaled))])
    if np.linalg.matrix_rank(a, tol=1e-9) < 4:
        raise ValueError("points: a sphere needs points that do not all lie in one plane")
    sol, *_ = np.linalg.lstsq(a, np.sum(scaled * scaled, axis=1), rcond=None)
    c0 = sol[:3]
    r0 = float(np.sqrt(max(sol[3] + c0 @ c0, 1e-12)))

    def residuals(x):
        return np.linalg.norm(scaled - x[:3], axis=1) - x[3]

    from scipy.optimize import least_squares  # here: its import costs 0.35 s of every start

    fit = least_squares(residuals, np.r_[c0, r0], x_scale="jac", method="trf")
    centre = c + s * fit.x[:3]
    radius = s * abs(float(fit.x[3]))
    res = np.linalg.norm(pts - centre, axis=1) - radius
    return Sphere(centre, radius), _result(res)


def fit_plane(points, normals=None) -> tuple[PushPoint, FitResult]:
    """Plane through points (SVD), as a push point at their centroid.

    Parameters
    ----------
    points : (n, 3) float
        n >= 3 points, not all on one line (m).
    normals : (n, 3) float, optional
        Outward surface normals: they choose the sign of the plane normal (towards the person
        pressing). Without them the sign is the one whose largest component is positive.

    Returns
    -------
    (PushPoint, FitResult)
        The residual is each point's distance from the plane.
    """
    pts = _points(points, "points", 3)
    nrm = _normals(normals, len(pts))
    centroid = pts.mean(axis=0)
    _, sv, vt = np.linalg.svd(pts - centroid, full_matrices=False)
    if sv[1] <= 1e-12 * max(sv[0], 1e-300):
        raise ValueError("points: a plane needs points that are not all on one line")
    n = vt[2]
    if nrm is not None:
        n = n if float(np.sum(nrm @ n)) >= 0.0 else -n
    else:
        n = _canonical_sign(n)
    return PushPoint(centroid, n), _result((pts - centroid) @ n)


def _box_signed_distance(pts: np.ndarray, box: Box) -> np.ndarray:
    local = (pts - box.centre) @ box.rotation
    q = np.abs(local) - 0.5 * box.size
    outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
    inside = np.minimum(np.max(q, axis=1), 0.0)
    return outside + inside


def fit_box(points) -> tuple[Box, FitResult]:
    """Oriented bounding box of the points (trimesh's minimum-volume OBB).

    A lever or toggle is seldom exactly a box; the bounding box is what the hand closes on and
    what must clear the panel, so the box encloses every point rather than averaging them.

    Parameters
    ----------
    points : (n, 3) float
        n >= 4 points, not all in one plane (m).

    Returns
    -------
    (Box, FitResult)
        The residual is each point's distance from the box surface.
    """
    import trimesh

    pts = _points(points, "points", 4)
    try:
        to_origin, extents = trimesh.bounds.oriented_bounds(pts)
    except Exception as exc:  # qhull raises its own error types on degenerate input
        raise ValueError(f"points: no oriented bounding box ({exc})") from None
    box2world = np.linalg.inv(to_origin)
    rot = box2world[:3, :3]
    if np.linalg.det(rot) < 0.0:
        rot = rot * np.array([1.0, 1.0, -1.0])
    extents = np.maximum(np.asarray(extents, dtype=float), 1e-9)
    box = Box(box2world[:3, 3], rot, extents)
    return box, _result(_box_signed_distance(pts, box))


# -- fitting to a mesh patch ------------------------------------------------------------
def _cylinder_signed_distance(pts, cyl):
    d = pts - cyl.centre
    t = d @ cyl.axis
    rho = np.linalg.norm(d - np.outer(t, cyl.axis), axis=1)
    q = np.column_stack([rho - cyl.radius, np.abs(t) - 0.5 * cyl.length])
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(np.max(q, axis=1), 0.0)


def _signed_distance(pts: np.ndarray, prim: Primitive) -> np.ndarray:
    if isinstance(prim, Cylinder | Rod):
        return _cylinder_signed_distance(pts, prim)
    if isinstance(prim, Sphere):
        return np.linalg.norm(pts - prim.centre, axis=1) - prim.radius
    if isinstance(prim, Box):
        return _box_signed_distance(pts, prim)
    return (pts - prim.position) @ prim.normal


def _surface_normal(pts: np.ndarray, prim: Primitive) -> np.ndarray:
    """Outward normal of the primitive's surface nearest each point (the face that the signed
    distance is measured to)."""
    if isinstance(prim, Sphere):
        d = pts - prim.centre
        return d / np.maximum(np.linalg.norm(d, axis=1), 1e-12)[:, None]
    if isinstance(prim, Cylinder | Rod):
        d = pts - prim.centre
        t = d @ prim.axis
        radial = d - np.outer(t, prim.axis)
        rho = np.linalg.norm(radial, axis=1)
        on_side = (rho - prim.radius) >= (np.abs(t) - 0.5 * prim.length)
        cap = np.outer(np.where(t >= 0.0, 1.0, -1.0), prim.axis)
        side = radial / np.maximum(rho, 1e-12)[:, None]
        return np.where(on_side[:, None], side, cap)
    if isinstance(prim, Box):
        local = (pts - prim.centre) @ prim.rotation
        face = np.argmax(np.abs(local) - 0.5 * prim.size, axis=1)
        sign = np.sign(local[np.arange(len(pts)), face])
        return prim.rotation[:, face].T * np.where(sign == 0.0, 1.0, sign)[:, None]
    return np.tile(prim.normal, (len(pts), 1))


def _kind_score(pts: np.ndarray, nrm: np.ndarray, prim: Primitive) -> float:
    """How badly a candidate explains a patch: the median distance of the samples from its
    surface relative to its size, plus how much the samples' normals disagree with the
    surface's (a huge sphere or cylinder is close to any flat patch, but its normals are not
    the patch's)."""
    dist = float(np.median(np.abs(_signed_distance(pts, prim)))) / _size(prim)
    agreement = float(np.mean(np.abs(np.einsum("ij,ij->i", nrm, _surface_normal(pts, prim)))))
    return dist + (1.0 - agreement)


def _size(prim: Primitive) -> float:
    """The length a residual is compared with when kinds compete."""
    if isinstance(prim, Cylinder | Rod | Sphere):
        return prim.radius
    if isinstance(prim, Box):
        return float(np.median(prim.size)) / 2.0
    raise TypeError(prim)


def _outward_side(pts, nrm, a, p, sin_side) -> np.ndarray:
    """Points on the outer side surface: normal perpendicular to the axis within the side
    tolerance and pointing away from it within 30 deg (drops caps, bores and flute walls)."""
    d = pts - p
    radial = d - np.outer(d @ a, a)
    rho = np.maximum(np.linalg.norm(radial, axis=1), 1e-12)
    outward = np.einsum("ij,ij->i", radial, nrm) > np.cos(np.radians(30.0)) * rho
    return outward & (np.abs(nrm @ a) < sin_side)


def _fit_cylinder_patch(pts: np.ndarray, nrm: np.ndarray) -> tuple[Cylinder, FitResult] | None:
    """Cylinder fit to a picked patch or part, using only its side surface.

    A picked knob has caps, chamfers and bores besides its side; fitting them all pulls the
    radius away from the surface the fingers touch. For each candidate axis (the normals'
    least and most spread eigenvectors: side-dominated and cap-dominated parts, and the PCA
    axes) the side points are those whose normal is within 25 deg of perpendicular to the
    axis; after a first fit, only the outward-facing ones (normal within 30 deg of the radial
    direction) are kept, which drops bores, and the fit is repeated with a robust loss so that
    a skirt or a flute does not drag the radius. Candidates are ranked by residual relative to
    radius plus the disagreement of the normals with the fitted surface (so that a flat cap
    cannot masquerade as a huge cylinder).
    """
    scaled, c, s = _scaled(pts)
    _, vecs = np.linalg.eigh(nrm.T @ nrm)
    cands = [vecs[:, 0], vecs[:, 2], *_cylinder_axis_candidates(scaled, None)]
    unique: list[np.ndarray] = []
    for cand in cands:
        if all(abs(float(cand @ u)) < 0.995 for u in unique):
            unique.append(cand / np.linalg.norm(cand))
    sin_side = np.sin(np.radians(25.0))
    best = None
    for a0 in unique:
        side = np.abs(nrm @ a0) < sin_side
        if side.sum() < max(12, 0.05 * len(pts)):
            continue
        a, p, r, _ = _cylinder_from_axis(scaled[side], a0)
        keep = None
        for _ in range(2):
            selected = _outward_side(scaled, nrm, a, p, sin_side)
            if selected.sum() < 12:
                keep = None
                break
            keep = selected
            a, p, r, res = _cylinder_from_axis(scaled[keep], a, loss="soft_l1",
                                               f_scale=0.02 * max(r, 1e-6))
        if keep is None:
            continue
        # Drop what the robust fit calls outliers (a skirt, a pointer) and refit plainly, so
        # that the axis comes from the grip surface alone.
        mad = float(np.median(np.abs(res - np.median(res))))
        inlier = np.abs(res - np.median(res)) <= max(3.0 * 1.4826 * mad, 0.01 * r)
        if inlier.sum() >= 12:
            keep = np.flatnonzero(keep)[inlier]
            a, p, r, res = _cylinder_from_axis(scaled[keep], a)
        d = scaled[keep] - p
        radial = d - np.outer(d @ a, a)
        e1, e2 = _perpendicular_basis(a)
        if r > 10.0 * max(np.ptp(d @ e1), np.ptp(d @ e2)):
            continue  # an almost flat patch: not a cylinder
        unit_radial = radial / np.maximum(np.linalg.norm(radial, axis=1), 1e-12)[:, None]
        agreement = float(np.mean(np.abs(np.einsum("ij,ij->i", unit_radial, nrm[keep]))))
        score = float(np.median(np.abs(res))) / max(r, 1e-12) + (1.0 - agreement)
        if best is None or score < best[0]:
            best = (score, a, p, r, keep)
    if best is None:
        return None
    _, a, p, r, keep = best
    a = _canonical_sign(a)
    p = c + s * p
    centre, length = _axial_extent(pts, a, p)  # the whole part's extent along the axis
    radius = s * r
    d = pts[keep] - p
    residuals = np.linalg.norm(d - np.outer(d @ a, a), axis=1) - radius
    return Cylinder(centre, a, radius, max(length, 1e-9)), _result(residuals)


def _sample_patch(vertices, faces, face_ids, n_samples: int, seed: int):
    import trimesh

    verts = _points(vertices, "vertices", 3)
    try:
        tri = np.asarray(faces)
    except (TypeError, ValueError):
        raise ValueError("faces: expected an (m, 3) array of vertex indices") from None
    if tri.ndim != 2 or tri.shape[1] != 3 or tri.shape[0] == 0:
        raise ValueError(f"faces: expected shape (m, 3) with m >= 1, got {tri.shape}")
    if not np.issubdtype(tri.dtype, np.integer):
        raise ValueError("faces: must be integer vertex indices")
    if tri.min() < 0 or tri.max() >= len(verts):
        raise ValueError(f"faces: vertex indices must be in [0, {len(verts) - 1}]")
    if face_ids is not None:
        ids = np.asarray(face_ids)
        if ids.ndim != 1 or ids.size == 0 or not np.issubdtype(ids.dtype, np.integer):
            raise ValueError("face_ids: expected a non-empty sequence of face indices")
        if ids.min() < 0 or ids.max() >= len(tri):
            raise ValueError(f"face_ids: face indices must be in [0, {len(tri) - 1}]")
        tri = tri[np.unique(ids)]
    mesh = trimesh.Trimesh(verts, tri, process=False)
    area = mesh.area_faces
    if not np.any(area > 0.0):
        raise ValueError("faces: the patch has no area")
    # Area-weighted sampling: each part of the surface counts by its area, not by how finely
    # the CAD exporter happened to triangulate it.
    pts, idx = trimesh.sample.sample_surface(mesh, int(n_samples), seed=seed)
    return np.asarray(pts), np.asarray(mesh.face_normals[idx])


def fit_primitive(vertices, faces, face_ids=None, kind: str | None = None, *,
                  n_samples: int = 4000, seed: int = 0) -> tuple[Primitive, FitResult]:
    """Fit a primitive to a picked part or patch of a triangle mesh.

    The patch is sampled area-weighted (with the faces' normals) by trimesh. With ``kind`` the
    primitive of that kind is fitted. Without it, a flat patch (RMS distance below
    :data:`PLANE_FLATNESS` of its extent, normals within
    :data:`PLANE_NORMAL_AGREEMENT_DEG`) is a push point at the patch centroid with the plane's
    outward normal; otherwise cylinder, sphere and box are fitted and the one with the
    smallest median distance of all samples from its surface, relative to its size, wins; a
    winning cylinder thinner than :data:`ROD_MAX_RADIUS_M` becomes a rod (:func:`suggest_kind`).

    Parameters
    ----------
    vertices : (v, 3) float
        Mesh vertices in metres (convert a millimetre CAD file first).
    faces : (m, 3) int
        Triangles.
    face_ids : sequence of int, optional
        The picked faces; all faces when omitted (a whole part).
    kind : str, optional
        One of :data:`PRIMITIVE_KINDS`.
    n_samples : int
        Surface samples; ``seed`` makes them reproducible.

    Returns
    -------
    (primitive, FitResult)
        For a cylinder or rod the result covers the side points the fit used (caps and bores
        excluded); for the other kinds all samples.
    """
    if kind is not None and kind not in _CLASSES:
        raise ValueError(f"kind: must be one of {', '.join(PRIMITIVE_KINDS)} or None, "
                         f"got {kind!r}")
    if not is_number(n_samples) or int(n_samples) < 50:
        raise ValueError(f"n_samples: must be an integer >= 50, got {n_samples!r}")
    pts, nrm = _sample_patch(vertices, faces, face_ids, int(n_samples), seed)

    if kind == "push_point":
        return fit_plane(pts, nrm)
    if kind in ("cylinder", "rod"):
        fitted = _fit_cylinder_patch(pts, nrm)
        if fitted is None:  # no side surface found: fall back to all points
            fitted = fit_cylinder(pts, nrm)
        cyl, res = fitted
        cls = Rod if kind == "rod" else Cylinder
        return cls(cyl.centre, cyl.axis, cyl.radius, cyl.length), res
    if kind == "sphere":
        return fit_sphere(pts)
    if kind == "box":
        return fit_box(pts)

    plane, plane_res = fit_plane(pts, nrm)
    extent = float(np.sqrt(np.mean(np.sum((pts - plane.position) ** 2, axis=1))))
    agree = np.mean(nrm @ plane.normal > np.cos(np.radians(PLANE_NORMAL_AGREEMENT_DEG)))
    if plane_res.rms_m <= PLANE_FLATNESS * extent and agree >= 0.95:
        return plane, plane_res

    candidates: list[tuple[float, Primitive, FitResult]] = []
    fitted = _fit_cylinder_patch(pts, nrm)
    if fitted is not None:
        candidates.append((0.0, *fitted))
    # Normals that all lie in one plane (within about 7 deg) are a cylinder's or a prism's:
    # a sphere band that thin cannot be told from a cylinder, and CAD is full of cylinders.
    spread = np.linalg.eigvalsh(nrm.T @ nrm)
    fits = (fit_box,) if spread[0] < 0.005 * spread.sum() else (fit_sphere, fit_box)
    for fit in fits:
        try:
            candidates.append((0.0, *fit(pts)))
        except ValueError:
            continue
    if not candidates:
        return plane, plane_res
    scored = []
    for _, prim, res in candidates:
        if _size(prim) > 10.0 * extent:
            continue  # far larger than the patch: a flat-ish patch, not this kind
        scored.append((_kind_score(pts, nrm, prim), prim, res))
    if not scored:
        return plane, plane_res
    _, prim, res = min(scored, key=lambda item: item[0])
    if isinstance(prim, Cylinder) and suggest_kind(prim) == "rod":
        prim = Rod(prim.centre, prim.axis, prim.radius, prim.length)
    return prim, res
