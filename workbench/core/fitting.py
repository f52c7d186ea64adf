"""Primitives fitted to a part's faces: what the designer tags a control with, from the faces
they picked (:func:`fit_primitive`), by least squares on the points and normals sampled
from them; each fit says how well it fits (:class:`FitResult`).

A fit must not mislead. One that means nothing (a cylinder of 614 m on a flat patch, a box
with no thickness) is refused with :class:`DegenerateFit`, whose message says why and what
to choose instead; one that may be wrong (a rounded rim is no sphere, a surface that turns
away from the primitive's) comes with a :attr:`FitResult.warning`. Fitted axes and push
normals point away from the part's body, towards the person (:func:`fit_primitive`, "Axis
sign"), since the sign decides the thumb side and the sense of a turn.

Pure: numpy, and trimesh for sampling and bounding boxes; no Qt, no VTK.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from workbench.core._fit_orient import (
    ORIENT_FEATURE_SIZE_RATIO,
    ORIENT_MIN_COS,
    PERSON_DIRECTION,
    orient,
)
from workbench.core._fit_points import (
    FLAT_RADIUS_RATIO,
    PLANE_FLATNESS,
    PLANE_NORMAL_AGREEMENT_DEG,
    DegenerateFit,
    FitResult,
    _axial_extent,
    _box_signed_distance,
    _cylinder_axis_candidates,
    _cylinder_from_axis,
    _cylinder_through,
    _flat_refusal,
    _flatness,
    _kind_score,
    _length_text,
    _perpendicular_basis,
    _plane_refusal,
    _result,
    _scaled,
    _size,
    _span_across,
    _squared_up,
    _surface_normal,
    fit_box,
    fit_cylinder,
    fit_plane,
    fit_sphere,
)
from workbench.core.primitives import (
    _CLASSES,
    PRIMITIVE_KINDS,
    Box,
    Cylinder,
    Primitive,
    Rod,
    Sphere,
    _canonical_sign,
    _points,
    suggest_kind,
)
from workbench.core.transforms import is_number

__all__ = ["BEHIND_RAYS", "BOX_FLAT_RATIO", "FIT_UNCERTAIN_DEVIATION_DEG", "FLAT_RADIUS_RATIO",
           "ORIENT_FEATURE_SIZE_RATIO", "ORIENT_MIN_COS", "PERSON_DIRECTION",
           "PLANE_FLATNESS", "PLANE_NORMAL_AGREEMENT_DEG", "SCREEN_SAMPLES",
           "SPHERE_MAX_DEVIATION_DEG", "SPHERE_OVER_CYLINDER_DEG", "DegenerateFit",
           "FitResult", "fit_box", "fit_cylinder", "fit_plane", "fit_primitive", "fit_sphere"]

#: A box fitted to a patch thinner than this fraction of the narrower side of its footprint
#: is a face, not a solid: its thickness is taken from the part behind the patch. 1/20 keeps
#: a 2 mm tab picked whole (2 of 10 mm) a solid and a single face (0 mm) a face.
BOX_FLAT_RATIO = 0.05

#: A sphere explains a patch only if half the patch's area (by face) turns less than this from
#: the sphere's surface. A sphere tessellated with 12 segments a circle (30 deg facets) turns
#: 3.4 deg, an 8-segment one 5.1 deg; the outer band of a torus (a gear's or a wheel's
#: rounded rim) of tube radius 4 mm and ring radius 30 mm turns 10 deg for +-30 deg of the
#: tube, 17 deg for +-45 deg. An engineering estimate, from those measurements.
SPHERE_MAX_DEVIATION_DEG = 6.0

#: When the automatic choice weighs a sphere against a cylinder, the sphere must turn with
#: the patch by this much better (in the median deviation above): on a narrow band the two
#: cannot be told apart, and a cylinder has the axis a turn needs. An engineering estimate.
SPHERE_OVER_CYLINDER_DEG = 3.0

#: A fit to a picked patch whose surface turns more than this from the patch's, for half its
#: area, is reported as uncertain: the patch may be none of the primitives (a torus, a
#: free-form grip). Not applied to whole parts, whose caps, bores and flutes turn away from
#: any one primitive. An engineering estimate.
FIT_UNCERTAIN_DEVIATION_DEG = 10.0




#: The candidate axes of a cylinder are compared on at most this many of the samples (every
#: candidate costs several least-squares fits); the winner is refitted on all of them, so
#: the result is as accurate as before. A candidate's score differs from a wrong one's by
#: far more than the sampling noise of 1,000 samples (its relative standard error is
#: 1/sqrt(1000), 3%): an engineering estimate, checked by the tests on the real knobs.
SCREEN_SAMPLES = 1000

#: The thickness behind a flat patch is measured along this many rays from its samples (the
#: median of their first hits), enough for a median, cheap for a part of 40,000 faces.
BEHIND_RAYS = 64

#: A surface behind a patch nearer than this fraction of the part's size is the patch's own
#: plane (a coplanar neighbour face), not the back of the part: numerical tolerance.
_BEHIND_MIN_DEPTH_FRACTION = 1e-6

#: A closed mesh wound inwards (a mirrored export) has a negative signed volume; below this
#: fraction of its size cubed the volume is noise (an open sheet) and the winding is kept.
_INWARD_MIN_VOLUME_FRACTION = 1e-6


def _outward_side(pts, nrm, a, p, sin_side) -> np.ndarray:
    """Points on the outer side surface: normal perpendicular to the axis within the side
    tolerance and pointing away from it within 30 deg (drops caps, bores and flute walls)."""
    d = pts - p
    radial = d - np.outer(d @ a, a)
    rho = np.maximum(np.linalg.norm(radial, axis=1), 1e-12)
    outward = np.einsum("ij,ij->i", radial, nrm) > np.cos(np.radians(30.0)) * rho
    return outward & (np.abs(nrm @ a) < sin_side)


def _refine_cylinder(scaled, nrm, a, p, r, sin_side, passes: int):
    """A cylinder from a start (axis ``a`` through ``p``, radius ``r``; scaled points) fitted
    to the outer side surface alone: ``passes`` rounds of selecting the outward side points and
    refitting them with a robust loss (so that a skirt or a flute does not drag the radius),
    then the robust fit's outliers (beyond 3 x 1.4826 MAD, at least 1% of r) dropped and the
    rest refitted plainly, so that the axis comes from the grip surface alone.

    Returns ``(score, a, p, r, keep)`` (keep: the indices used), or None when there is no side
    surface or it is flat (radius beyond :data:`FLAT_RADIUS_RATIO` times its span). The score
    is the median residual relative to the radius plus the disagreement of the normals with
    the fitted surface (so that a flat cap cannot masquerade as a huge cylinder).
    """
    keep = None
    res = None
    for _ in range(passes):
        selected = _outward_side(scaled, nrm, a, p, sin_side)
        if selected.sum() < 12:
            return None
        keep = selected
        a, p, r, res = _cylinder_from_axis(scaled[keep], a, loss="soft_l1",
                                           f_scale=0.02 * max(r, 1e-6))
    keep = np.flatnonzero(keep)
    mad = float(np.median(np.abs(res - np.median(res))))
    inlier = np.abs(res - np.median(res)) <= max(3.0 * 1.4826 * mad, 0.01 * r)
    if inlier.sum() >= 12:
        keep = keep[inlier]
        a, p, r, res = _cylinder_from_axis(scaled[keep], a)
    if r > FLAT_RADIUS_RATIO * _span_across(scaled[keep], a):
        return None  # an almost flat patch: not a cylinder
    d = scaled[keep] - p
    radial = d - np.outer(d @ a, a)
    unit_radial = radial / np.maximum(np.linalg.norm(radial, axis=1), 1e-12)[:, None]
    agreement = float(np.mean(np.abs(np.einsum("ij,ij->i", unit_radial, nrm[keep]))))
    score = float(np.median(np.abs(res))) / max(r, 1e-12) + (1.0 - agreement)
    return score, a, p, r, keep


def _fit_cylinder_patch(pts: np.ndarray, nrm: np.ndarray) -> tuple[Cylinder, FitResult] | None:
    """Cylinder fit to a picked patch or part, using only its side surface.

    A picked knob has caps, chamfers and bores besides its side; fitting them all pulls the
    radius away from the surface the fingers touch. For each candidate axis (the normals'
    least and most spread eigenvectors: side-dominated and cap-dominated parts, and the PCA
    axes) the side points are those whose normal is within 25 deg of perpendicular to the
    axis; after a first fit, only the outward-facing ones (normal within 30 deg of the radial
    direction) are kept, which drops bores, and the fit is repeated robustly
    (:func:`_refine_cylinder`). The candidates are compared on the first
    :data:`SCREEN_SAMPLES` samples (they are drawn at random, so these are a random subset);
    the best is refitted on all of them.
    """
    scaled, c, s = _scaled(pts)
    _, vecs = np.linalg.eigh(nrm.T @ nrm)
    cands = [vecs[:, 0], vecs[:, 2], *_cylinder_axis_candidates(scaled, None)]
    unique: list[np.ndarray] = []
    for cand in cands:
        if all(abs(float(cand @ u)) < 0.995 for u in unique):
            unique.append(cand / np.linalg.norm(cand))
    sin_side = np.sin(np.radians(25.0))
    sub, sub_nrm = scaled[:SCREEN_SAMPLES], nrm[:SCREEN_SAMPLES]
    best = None
    for a0 in unique:
        side = np.abs(sub_nrm @ a0) < sin_side
        if side.sum() < max(12, 0.05 * len(sub)):
            continue
        # a first look: a wrong axis crawls for a hundred steps towards an ever larger
        # radius; 30 steps show what a candidate is, and the robust refit goes on from there
        a, p, r, _ = _cylinder_from_axis(sub[side], a0, max_steps=30)
        found = _refine_cylinder(sub, sub_nrm, a, p, r, sin_side, passes=1)
        if found is not None and (best is None or found[0] < best[0]):
            best = found
    if best is not None and len(sub) < len(scaled):
        best = _refine_cylinder(scaled, nrm, *best[1:4], sin_side, passes=1)
    if best is None:
        return None
    _, a, p, r, keep = best
    a = _canonical_sign(a)
    p = c + s * p
    centre, length = _axial_extent(pts, a, p)  # the whole patch's extent along the axis
    radius = s * r
    d = pts[keep] - p
    residuals = np.linalg.norm(d - np.outer(d @ a, a), axis=1) - radius
    return Cylinder(centre, a, radius, max(length, 1e-9)), _result(residuals)


# -- the picked faces and the part around them -----------------------------------------
@dataclass(frozen=True)
class _Patch:
    """The picked faces, read once: area-weighted samples for the fits, the faces themselves
    for judging them (metres; normals outward, as the part's winding says)."""

    points: np.ndarray  # (n, 3) samples
    normals: np.ndarray  # (n, 3) the sampled faces' normals
    vertices: np.ndarray  # (k, 3) the patch's vertices: what a box must enclose
    centroids: np.ndarray  # (m, 3) the patch's face centroids
    face_normals: np.ndarray  # (m, 3)
    areas: np.ndarray  # (m,)
    whole: bool  # the patch is the whole part


@dataclass(frozen=True)
class _Part:
    """What the rest of the part says about a patch: where its body is."""

    centroid: np.ndarray  # area-weighted centroid of the part's surface
    size: float  # its bounding-box diagonal
    behind: np.ndarray  # (j, 3, 3) the part's triangles that are not the patch's


def _check_mesh(vertices, faces, face_ids) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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
    if face_ids is None:
        return verts, tri, np.arange(len(tri))
    ids = np.asarray(face_ids)
    if ids.ndim != 1 or ids.size == 0 or not np.issubdtype(ids.dtype, np.integer):
        raise ValueError("face_ids: expected a non-empty sequence of face indices")
    if ids.min() < 0 or ids.max() >= len(tri):
        raise ValueError(f"face_ids: face indices must be in [0, {len(tri) - 1}]")
    return verts, tri, np.unique(ids)


def _read_patch(vertices, faces, face_ids, n_samples: int, seed: int) -> tuple[_Patch, _Part]:
    """Validate the mesh and the pick; sample the patch and describe the part around it.

    A closed mesh wound inwards (a mirrored export: negative signed volume) has its normals
    turned round here, so that every rule below may take them as outward.
    """
    import trimesh

    verts, tri, ids = _check_mesh(vertices, faces, face_ids)
    corners = verts[tri]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    double_area = np.linalg.norm(cross, axis=1)
    if not np.any(double_area[ids] > 0.0):
        raise ValueError("faces: the patch has no area")
    centroids = corners.mean(axis=1)
    weight = double_area / max(float(double_area.sum()), 1e-300)
    part_centroid = weight @ centroids
    used = verts[np.unique(tri)]
    size = float(np.linalg.norm(np.ptp(used, axis=0)))
    volume = float(np.einsum("ij,ij->i", centroids - part_centroid, cross).sum()) / 6.0
    outward = -1.0 if volume < -_INWARD_MIN_VOLUME_FRACTION * size ** 3 else 1.0
    normals = outward * cross / np.maximum(double_area, 1e-300)[:, None]

    mesh = trimesh.Trimesh(verts, tri[ids], process=False)
    # Area-weighted sampling: each part of the surface counts by its area, not by how finely
    # the CAD exporter happened to triangulate it.
    pts, idx = trimesh.sample.sample_surface(mesh, int(n_samples), seed=seed)
    others = np.ones(len(tri), dtype=bool)
    others[ids] = False
    patch = _Patch(np.asarray(pts, dtype=float), normals[ids][np.asarray(idx)],
                   verts[np.unique(tri[ids])], centroids[ids], normals[ids],
                   0.5 * double_area[ids], bool(len(ids) == len(tri)))
    return patch, _Part(part_centroid, size, corners[others])


def _weighted_median(values: np.ndarray, weights: np.ndarray) -> float:
    order = np.argsort(values)
    cumulative = np.cumsum(weights[order])
    return float(values[order][np.searchsorted(cumulative, 0.5 * cumulative[-1])])


def _deviation_deg(prim: Primitive, patch: _Patch) -> float:
    """How far the patch's surface turns from the primitive's: the area-weighted median, over
    the patch's faces, of the angle between a face's normal and the primitive's surface normal
    at the face's centroid (sign ignored). Faces, not samples: a facet's normal is the true
    surface's at its centroid, so tessellation adds little, while a torus band turns away
    from any sphere systematically."""
    cos = np.abs(np.einsum("ij,ij->i", patch.face_normals,
                           _surface_normal(patch.centroids, prim)))
    return _weighted_median(np.degrees(np.arccos(np.clip(cos, 0.0, 1.0))), patch.areas)


# -- the sign of an axis -----------------------------------------------------------------
# -- a box on a face ---------------------------------------------------------------------
def _depth_behind(triangles: np.ndarray, origins: np.ndarray, n: np.ndarray,
                  min_depth: float) -> np.ndarray:
    """Per ray from each origin along ``-n``: the distance to the first of ``triangles`` it
    meets beyond ``min_depth`` (inf where it meets none).

    The rays are parallel, so in the frame (e1, e2, n) a ray meets a triangle where its foot
    lies inside the triangle's projection: a 2D barycentric test for every ray and triangle at
    once, in blocks, after dropping the triangles whose projection misses all the rays.
    """
    e1, e2 = _perpendicular_basis(n)
    frame = np.column_stack([e1, e2, n])
    tri = triangles @ frame
    o = origins @ frame
    lo, hi = o[:, :2].min(axis=0), o[:, :2].max(axis=0)
    near = (np.all(tri[:, :, :2].max(axis=1) >= lo, axis=1)
            & np.all(tri[:, :, :2].min(axis=1) <= hi, axis=1)
            & (tri[:, :, 2].min(axis=1) < o[:, 2].max() - min_depth))
    tri = tri[near]
    best = np.full(len(o), np.inf)
    block = max(1, 200_000 // max(len(o), 1))
    for start in range(0, len(tri), block):
        t = tri[start:start + block]
        a, ab, ac = t[:, 0], t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]
        det = ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0]
        edge_on = np.abs(det) <= 1e-30  # seen edge-on along the rays: no area to meet
        det = np.where(edge_on, 1.0, det)
        q = o[:, None, :2] - a[None, :, :2]
        l1 = (q[..., 0] * ac[:, 1] - q[..., 1] * ac[:, 0]) / det
        l2 = (ab[:, 0] * q[..., 1] - ab[:, 1] * q[..., 0]) / det
        inside = (l1 >= 0.0) & (l2 >= 0.0) & (l1 + l2 <= 1.0) & ~edge_on
        depth = o[:, None, 2] - (a[:, 2] + l1 * ab[:, 2] + l2 * ac[:, 2])
        depth = np.where(inside & (depth > min_depth), depth, np.inf)
        best = np.minimum(best, depth.min(axis=1, initial=np.inf))
    return best


def _fit_box_patch(patch: _Patch, part: _Part) -> tuple[Box, FitResult]:
    """A box for a patch: the patch's oriented bounding box, or, for a face (thinner than
    :data:`BOX_FLAT_RATIO` of its footprint), the face's footprint (its minimum-area
    rectangle) given the thickness of the part behind it: from the face to the median of
    where :data:`BEHIND_RAYS` rays from it, into the part, first meet the part's far side (a
    tab's back, a knob's base). A face with nothing behind it (an open surface) has no
    thickness to give: refused."""
    import trimesh

    plane, _ = fit_plane(patch.points, patch.normals)
    n = plane.normal
    e1, e2 = _perpendicular_basis(n)
    height = patch.vertices @ n
    own = float(np.ptp(height))
    uv = np.column_stack([patch.vertices @ e1, patch.vertices @ e2])
    try:
        to_rect, rect = trimesh.bounds.oriented_bounds_2D(uv)
    except Exception:  # qhull's own errors: the face is a line
        to_rect, rect = None, np.zeros(2)
    if own >= BOX_FLAT_RATIO * float(np.min(rect)) or to_rect is None:
        box, res = fit_box(patch.vertices)
        return box, _result(_box_signed_distance(patch.points, box))
    rays = patch.points[np.linspace(0, len(patch.points) - 1, BEHIND_RAYS).astype(int)]
    depth = _depth_behind(part.behind, rays, n, _BEHIND_MIN_DEPTH_FRACTION * part.size)
    hit = np.isfinite(depth)
    if hit.sum() < 0.5 * len(rays):
        raise DegenerateFit("the patch is one flat face with nothing of the part behind it: a "
                            "box needs a thickness; choose a push point, or tag the whole "
                            "part", "box", ("push_point",))
    back = float(np.median(rays[hit] @ n - depth[hit]))  # where the rays meet the far side
    thickness = max(own, float(np.max(height)) - back)
    rect2plane = np.linalg.inv(to_rect)
    r1 = rect2plane[0, 0] * e1 + rect2plane[1, 0] * e2
    r1 /= np.linalg.norm(r1)
    centre2 = rect2plane[:2, 2]
    centre = (centre2[0] * e1 + centre2[1] * e2
              + (float(np.max(height)) - 0.5 * thickness) * n)
    box = _squared_up(centre, np.column_stack([r1, np.cross(n, r1), n]),
                      [float(rect[0]), float(rect[1]), thickness])
    res = _result(_box_signed_distance(patch.points, box))
    note = f"thickness {_length_text(thickness)}, from the part behind the face"
    return box, dataclasses.replace(res, note=note)


# -- the patch fit ---------------------------------------------------------------------
def _fit_kind(kind: str, patch: _Patch, part: _Part) -> tuple[Primitive, FitResult]:
    """The primitive of ``kind`` for the patch (refused with :class:`DegenerateFit` where it
    would mislead), with a warning where it may."""
    pts, nrm = patch.points, patch.normals
    warning = ""
    if kind in ("cylinder", "rod", "sphere"):
        flat, rms, _ = _flatness(pts, nrm)
        if flat:
            raise _plane_refusal(kind, rms, _span_across(patch.vertices), _what(patch))
    if kind == "push_point":
        prim, res = fit_plane(pts, nrm)
    elif kind in ("cylinder", "rod"):
        fitted = _fit_cylinder_patch(pts, nrm)
        if fitted is None:  # no side surface found: fall back to all points
            cyl, res, span = _cylinder_through(pts, nrm)
            if cyl.radius > FLAT_RADIUS_RATIO * span:
                raise _flat_refusal(kind, cyl.radius, span, _what(patch))
            fitted = cyl, res
        cyl, res = fitted
        cls = Rod if kind == "rod" else Cylinder
        prim = cls(cyl.centre, cyl.axis, cyl.radius, cyl.length)
    elif kind == "sphere":
        prim, res = fit_sphere(pts)
        deviation = _deviation_deg(prim, patch)
        if deviation > SPHERE_MAX_DEVIATION_DEG:
            warning = (f"the {_what(patch)} is not a sphere: half its area turns more than "
                       f"{deviation:.0f} deg from the sphere's surface (a rounded rim or a "
                       f"torus is no sphere); a cylinder may suit it better")
    else:
        prim, res = _fit_box_patch(patch, part)
    if not warning and not patch.whole:
        warning = _uncertain(prim, patch)
    return prim, dataclasses.replace(res, warning=warning)


def _what(patch: _Patch) -> str:
    return "part" if patch.whole else "patch"


def _uncertain(prim: Primitive, patch: _Patch) -> str:
    deviation = _deviation_deg(prim, patch)
    if deviation <= FIT_UNCERTAIN_DEVIATION_DEG:
        return ""
    what = prim.kind.replace("_", " ")
    return (f"uncertain: half the patch turns more than {deviation:.0f} deg from the {what}'s "
            f"surface; the patch may be none of the primitives (a torus, a free-form grip): "
            f"check the {what}, or pick a smaller patch")


def _why_not_a_sphere(sphere: Sphere, cylinder, patch: _Patch) -> str:
    """Why the automatic choice passes a fitted sphere over ("" when it does not): the patch
    does not turn with it (:data:`SPHERE_MAX_DEVIATION_DEG`), or turns with the cylinder
    about as well (:data:`SPHERE_OVER_CYLINDER_DEG`)."""
    deviation = _deviation_deg(sphere, patch)
    if deviation > SPHERE_MAX_DEVIATION_DEG:
        return (f"half the {_what(patch)} turns more than {deviation:.0f} deg from its surface "
                f"(a rounded rim or a torus is no sphere)")
    if cylinder is not None:
        along_cylinder = _deviation_deg(cylinder[0], patch)
        if deviation > along_cylinder - SPHERE_OVER_CYLINDER_DEG:
            return (f"the {_what(patch)} follows a cylinder about as well ("
                    f"{along_cylinder:.0f} against {deviation:.0f} deg: a narrow band or "
                    f"rim), and a cylinder has the axis a turn needs")
    return ""


def _fit_automatic(patch: _Patch, part: _Part) -> tuple[Primitive, FitResult]:
    """The kind that explains the patch best (:func:`fit_primitive`), with a warning when the
    choice is uncertain."""
    pts, nrm = patch.points, patch.normals
    plane, plane_res = fit_plane(pts, nrm)
    if _flatness(pts, nrm)[0]:
        return plane, plane_res

    candidates: list[tuple[Primitive, FitResult]] = []
    cylinder = _fit_cylinder_patch(pts, nrm)
    if cylinder is not None:
        candidates.append(cylinder)
    # Normals that all lie in one plane (within about 7 deg) are a cylinder's or a prism's:
    # a sphere band that thin cannot be told from a cylinder, and CAD is full of cylinders.
    spread = np.linalg.eigvalsh(nrm.T @ nrm)
    if spread[0] >= 0.005 * spread.sum():
        try:
            candidates.append(fit_sphere(pts))
        except DegenerateFit:
            pass
    try:
        candidates.append(_fit_box_patch(patch, part))
    except ValueError:  # no thickness behind a face, or no box at all
        pass
    span = _span_across(patch.vertices)
    scored = [(_kind_score(pts, nrm, prim), prim, res) for prim, res in candidates
              if _size(prim) <= FLAT_RADIUS_RATIO * span]
    # A sphere must turn with the patch, and clearly better than the cylinder: a rounded rim
    # (a band of a torus) is as close to a sphere as to a cylinder, but it has an axis.
    passed_over = None
    for item in scored:
        if isinstance(item[1], Sphere):
            why = _why_not_a_sphere(item[1], cylinder, patch)
            if why:
                passed_over = (item, why)
    if passed_over is not None:
        scored.remove(passed_over[0])
    if not scored:
        return plane, dataclasses.replace(
            plane_res, warning=f"uncertain: no primitive fits the {_what(patch)}; the push "
                               f"point is at its centroid")
    score, prim, res = min(scored, key=lambda item: item[0])
    if isinstance(prim, Cylinder) and suggest_kind(prim) == "rod":
        prim = Rod(prim.centre, prim.axis, prim.radius, prim.length)
    warning = ""
    sphere = None if passed_over is None else passed_over[0][1]
    if sphere is not None and passed_over[0][0] <= score and sphere.radius <= span:
        # a sphere as close as the winner, and no larger than the patch: a real alternative
        warning = (f"uncertain: a sphere of radius {_length_text(sphere.radius)} fits the "
                   f"points as closely, but {passed_over[1]}: the "
                   f"{prim.kind.replace('_', ' ')} is proposed; check it")
    elif not patch.whole:
        warning = _uncertain(prim, patch)
    return prim, dataclasses.replace(res, warning=warning)


def fit_primitive(vertices, faces, face_ids=None, kind: str | None = None, *,
                  n_samples: int = 4000, seed: int = 0,
                  person_at_m=None) -> tuple[Primitive, FitResult]:
    """Fit a primitive to a picked part or patch of a triangle mesh.

    The patch is sampled area-weighted (with the faces' normals) by trimesh. With ``kind`` the
    primitive of that kind is fitted. Without it, a flat patch (RMS distance below
    :data:`PLANE_FLATNESS` of its extent, normals within
    :data:`PLANE_NORMAL_AGREEMENT_DEG`) is a push point at the patch centroid with the plane's
    outward normal; otherwise cylinder, sphere and box are fitted and the one with the
    smallest median distance of all samples from its surface, relative to its size, wins; a
    winning cylinder thinner than :data:`ROD_MAX_RADIUS_M` becomes a rod (:func:`suggest_kind`).

    What may mislead is refused or said:

    - a cylinder, rod or sphere on a flat patch (flat as a push point's above, or a radius
      beyond :data:`FLAT_RADIUS_RATIO` times the patch's extent) is refused
      (:class:`DegenerateFit`): any radius fits a plane;
    - a box on a single face takes its thickness from the part behind the face (the note
      says so), and is refused when nothing is behind it;
    - a sphere is chosen only when half the patch turns less than
      :data:`SPHERE_MAX_DEVIATION_DEG` from it, and by :data:`SPHERE_OVER_CYLINDER_DEG`
      less than from the cylinder (a rounded rim, a band of a torus, is close to a sphere
      but has an axis); a sphere passed over that fitted as closely is a warning, and so is a
      forced sphere that the patch does not follow;
    - a fit to a patch that turns more than :data:`FIT_UNCERTAIN_DEVIATION_DEG` from the
      primitive, for half its area, is a warning.

    Axis sign: a cylinder's or rod's axis and a push point's normal point away from the part,
    towards the person, by the first cue that decides (:func:`_oriented`): a push point's
    outward face normals (a closed mesh wound inwards is turned round first); away from the
    part's body when the part is at least :data:`ORIENT_FEATURE_SIZE_RATIO` times the
    primitive and its centroid lies beyond the primitive's end (a knob moulded on a panel);
    towards ``person_at_m`` (or :data:`PERSON_DIRECTION`) within 60 deg of the axis; else the
    sign whose largest component is positive. So the same part gives the same axis whichever
    way its triangles are wound or its axis was found; the result's note says which cue
    decided.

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
    person_at_m : (3,) float, optional
        Where the person is, in the vertices' frame (e.g. a manikin's shoulders, metres).

    Returns
    -------
    (primitive, FitResult)
        For a cylinder or rod the result covers the side points the fit used (caps and bores
        excluded); for the other kinds all samples.

    Raises
    ------
    DegenerateFit
        When the kind asked for would mislead (a ValueError, so a caller that shows
        ValueErrors shows it).
    """
    if kind is not None and kind not in _CLASSES:
        raise ValueError(f"kind: must be one of {', '.join(PRIMITIVE_KINDS)} or None, "
                         f"got {kind!r}")
    if not is_number(n_samples) or int(n_samples) < 50:
        raise ValueError(f"n_samples: must be an integer >= 50, got {n_samples!r}")
    person = None
    if person_at_m is not None:
        try:
            person = np.asarray(person_at_m, dtype=float).reshape(3)
        except (TypeError, ValueError):
            person = None
        if person is None or not np.all(np.isfinite(person)):
            raise ValueError(f"person_at_m: expected 3 finite numbers, got {person_at_m!r}")
    patch, part = _read_patch(vertices, faces, face_ids, int(n_samples), seed)
    if kind is None:
        prim, res = _fit_automatic(patch, part)
    else:
        prim, res = _fit_kind(kind, patch, part)
    prim, note = orient(prim, patch, part, person)
    return prim, dataclasses.replace(res, note="; ".join(x for x in (note, res.note) if x))
