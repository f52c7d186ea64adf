"""Primitives fitted to points (and their normals) by least squares, and the fits' quality:
the solvers under :func:`workbench.core.fitting.fit_primitive`, which works on a part's
picked faces (sampling, the choice of kind, the axis sign, a box's depth behind a face).

A fit that means nothing is refused with :class:`DegenerateFit` (a cylinder or a sphere on
a flat patch, a box with no thickness), naming the kind and what to choose instead.

Pure: numpy; no Qt, no VTK.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.primitives import (
    Box,
    Cylinder,
    Primitive,
    PushPoint,
    Rod,
    Sphere,
    _canonical_sign,
    _normals,
    _points,
)

__all__ = ["FLAT_RADIUS_RATIO", "PLANE_FLATNESS", "PLANE_NORMAL_AGREEMENT_DEG", "DegenerateFit",
           "FitResult", "fit_box", "fit_cylinder", "fit_plane", "fit_sphere"]

#: A patch is taken as a plane (a push point) when its RMS distance from the fitted plane is
#: below this fraction of its extent and its face normals agree with the plane normal.
PLANE_FLATNESS = 0.01


PLANE_NORMAL_AGREEMENT_DEG = 10.0

#: A cylinder or sphere whose radius is more than this many times the patch's extent across
#: it is no fit: the patch then spans less than 1/10 rad (5.7 deg) of the circle, so it is
#: flat or nearly so, and every radius from there to infinity fits it about as well (a
#: cylinder of 614 m fits a flat 50 mm patch to 0.000 mm). An engineering estimate.
FLAT_RADIUS_RATIO = 10.0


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
    warning : str
        Why the fit may mislead, in words a designer reads, with what to try instead; ""
        when nothing is known against it. A small RMS does not make a fit right: a huge
        sphere or cylinder is close to any gently curved patch.
    note : str
        How the fit was made where the designer should know it (where the axis' sign came
        from, where a box's thickness came from); "" when there is nothing to say.
    """

    rms_m: float
    max_m: float
    n_points: int
    warning: str = ""
    note: str = ""


class DegenerateFit(ValueError):
    """A fit refused because it would mislead: a cylinder or sphere on a flat patch (any
    radius fits it), a box with no thickness. The message says why and what to choose
    instead, in words a designer reads.

    Attributes
    ----------
    kind : str
        The kind refused.
    alternatives : tuple of str
        Kinds that suit the patch.
    """

    def __init__(self, message: str, kind: str, alternatives: tuple[str, ...] = ()) -> None:
        super().__init__(message)
        self.kind = kind
        self.alternatives = tuple(alternatives)

    def __reduce__(self):  # picklable, for a fit run in a worker process
        return type(self), (str(self), self.kind, self.alternatives)


def _result(residuals: np.ndarray) -> FitResult:
    r = np.abs(np.asarray(residuals, dtype=float))
    return FitResult(float(np.sqrt(np.mean(r * r))), float(np.max(r)), int(r.size))


def _length_text(metres: float) -> str:
    """A length for people: millimetres, metres from 10 m (a radius of 614 m reads better than
    614,000 mm)."""
    if metres >= 10.0:
        return f"{metres:,.0f} m"
    return f"{metres * 1000.0:.2f} mm" if metres < 0.001 else f"{metres * 1000.0:.1f} mm"


def _flat_refusal(kind: str, radius: float, span: float, what: str = "patch") -> DegenerateFit:
    word = {"rod": "rod", "sphere": "sphere"}.get(kind, "cylinder")
    return DegenerateFit(
        f"the {what} is flat: a {word} of radius {_length_text(radius)} fits it (the {what} is "
        f"{_length_text(span)} across); choose a box or a push point", kind,
        ("box", "push_point"))


def _plane_refusal(kind: str, rms: float, span: float, what: str = "patch") -> DegenerateFit:
    word = {"rod": "rod", "sphere": "sphere"}.get(kind, "cylinder")
    return DegenerateFit(
        f"the {what} is flat (it departs from a plane by {_length_text(rms)} RMS across "
        f"{_length_text(span)}): a {word} fitted to it has no meaningful radius; choose a box "
        f"or a push point", kind, ("box", "push_point"))


def _flatness(pts: np.ndarray, nrm: np.ndarray | None = None) -> tuple[bool, float, float]:
    """Whether points are a plane's: their RMS distance from their plane is below
    :data:`PLANE_FLATNESS` of their extent (RMS distance from their centroid) and, with
    normals, 95% of these lie within :data:`PLANE_NORMAL_AGREEMENT_DEG` of the plane's.
    Returns (flat, RMS distance from the plane, largest extent)."""
    centroid = pts.mean(axis=0)
    d = pts - centroid
    _, sv, vt = np.linalg.svd(d, full_matrices=False)
    rms = float(sv[2] / np.sqrt(len(pts)))
    extent = float(np.sqrt(np.mean(np.sum(d * d, axis=1))))
    flat = rms <= PLANE_FLATNESS * extent
    if flat and nrm is not None:
        cos = np.abs(nrm @ vt[2])
        flat = bool(np.mean(cos > np.cos(np.radians(PLANE_NORMAL_AGREEMENT_DEG))) >= 0.95)
    return flat, rms, float(np.max(np.ptp(d @ vt.T, axis=0)))


def _span_across(pts: np.ndarray, axis: np.ndarray | None = None) -> float:
    """The points' largest extent across ``axis`` (or in any direction without one): what a
    radius is compared with to tell a curved patch from a flat one."""
    d = pts - pts.mean(axis=0)
    if axis is not None:
        d = d - np.outer(d @ axis, axis)
    _, _, vt = np.linalg.svd(d, full_matrices=False)
    return float(np.max(np.ptp(d @ vt.T, axis=0)))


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


def _levenberg_marquardt(model, x0, f_scale: float | None = None,
                         max_steps: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Least squares over a handful of parameters: Levenberg-Marquardt with Marquardt's
    diagonal scaling, on the normal equations.

    ``model(x)`` returns the residuals and their Jacobian. With ``f_scale`` the loss is
    soft-L1, ``2 f^2 (sqrt(1 + (r/f)^2) - 1)`` (scipy's ``soft_l1``), minimised by reweighting
    each step's residuals by ``1 / sqrt(1 + (r/f)^2)``: a skirt or a flute then pulls on the
    fit like a constant, not like its distance. scipy's least_squares does the same for any
    problem, at several times the cost per step on these five-parameter fits (an SVD of the
    Jacobian each step, its bookkeeping): it was most of a fit's time. Stops when a step
    lowers the loss by less than 1e-8 of it (scipy's ``ftol``) or moves the parameters by
    less than 1e-8 (relative), or after ``max_steps``.

    Returns the parameters and their residuals.
    """
    def loss(r: np.ndarray) -> float:
        if f_scale is None:
            return float(r @ r)
        return float(np.sum(2.0 * f_scale ** 2 * (np.sqrt(1.0 + (r / f_scale) ** 2) - 1.0)))

    x = np.asarray(x0, dtype=float).copy()
    r, jac = model(x)
    cost = loss(r)
    damping = 1e-3
    for _ in range(max_steps):
        w = 1.0 if f_scale is None else 1.0 / np.sqrt(1.0 + (r / f_scale) ** 2)
        weighted = jac * (w[:, None] if f_scale is not None else w)
        normal = jac.T @ weighted
        gradient = weighted.T @ r
        scale = np.maximum(np.diag(normal), 1e-12 * max(float(np.max(np.diag(normal))), 1e-300))
        while True:
            try:
                step = np.linalg.solve(normal + damping * np.diag(scale), -gradient)
            except np.linalg.LinAlgError:
                step = None
            if step is not None and np.all(np.isfinite(step)):
                r_new, jac_new = model(x + step)
                cost_new = loss(r_new)
                if np.isfinite(cost_new) and cost_new <= cost:
                    break
            damping *= 10.0
            if damping > 1e12:
                return x, r
        done = (cost - cost_new <= 1e-8 * cost
                or np.linalg.norm(step) <= 1e-8 * (1.0 + np.linalg.norm(x)))
        x, r, jac, cost = x + step, r_new, jac_new, cost_new
        damping = max(damping / 10.0, 1e-12)
        if done:
            break
    return x, r


def _cylinder_from_axis(pts: np.ndarray, a0: np.ndarray, loss: str = "linear",
                        f_scale: float = 1.0, max_steps: int = 100):
    """Geometric least-squares cylinder started from axis ``a0`` (points already scaled).

    The axis is ``normalise(a0 + u e1 + v e2)`` and passes through ``p0 + s e1 + t e2``
    (``e1, e2`` perpendicular to ``a0``): four line parameters and the radius, so the problem
    has no gauge freedom left for the solver to wander in. The Jacobian is analytic: with w
    the unit radial vector and t = d.a, moving the axis point along e changes a distance by
    -w.e, tilting the axis towards e by -t w.e / |n|; the radius enters with -1 (finite
    differences would cost five more evaluations a step).
    """
    e1, e2 = _perpendicular_basis(a0)
    centre2, r0 = _circle_kasa(np.column_stack([pts @ e1, pts @ e2]))
    p0 = centre2[0] * e1 + centre2[1] * e2
    minus_one = np.full(len(pts), -1.0)

    def line(x):
        a = a0 + x[0] * e1 + x[1] * e2
        a = a / np.linalg.norm(a)
        return a, p0 + x[2] * e1 + x[3] * e2

    def model(x):
        n = a0 + x[0] * e1 + x[1] * e2
        length = float(np.linalg.norm(n))
        a = n / length
        d = pts - (p0 + x[2] * e1 + x[3] * e2)
        t = d @ a
        radial = d - np.outer(t, a)
        rho = np.linalg.norm(radial, axis=1)
        w = radial / np.maximum(rho, 1e-12)[:, None]
        we1, we2 = w @ e1, w @ e2
        tilt = -t / length
        return rho - x[4], np.column_stack([tilt * we1, tilt * we2, -we1, -we2, minus_one])

    x, res = _levenberg_marquardt(model, np.array([0.0, 0.0, 0.0, 0.0, r0]),
                                  f_scale if loss == "soft_l1" else None, max_steps)
    a, p = line(x)
    return a, p, abs(float(x[4])), res


def _axial_extent(pts: np.ndarray, a: np.ndarray, p: np.ndarray):
    t = (pts - p) @ a
    lo, hi = float(np.min(t)), float(np.max(t))
    return p + 0.5 * (lo + hi) * a, hi - lo


def _scaled(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre and scale points so the solver works on numbers near 1 whatever the unit."""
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
    :func:`_levenberg_marquardt`) with the smallest residual wins. Length and centre come from the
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
        The axis' sign is the one whose largest component is positive: the points alone do
        not say which end faces the person (:func:`fit_primitive` orients it).

    Raises
    ------
    DegenerateFit
        If the points are flat (as :func:`fit_primitive` tells a push point), or the radius is
        more than :data:`FLAT_RADIUS_RATIO` times their extent across the axis (nearly flat:
        any larger radius fits them as well).
    """
    pts = _points(points, "points", 6)
    nrm = _normals(normals, len(pts))
    flat, rms, span = _flatness(pts, nrm)
    if flat:
        raise _plane_refusal("cylinder", rms, span)
    cyl, res, span = _cylinder_through(pts, nrm)
    if cyl.radius > FLAT_RADIUS_RATIO * span:
        raise _flat_refusal("cylinder", cyl.radius, span)
    return cyl, res


def _cylinder_through(pts: np.ndarray, nrm: np.ndarray | None):
    """:func:`fit_cylinder` without the check: the cylinder, its result and the points'
    extent across its axis (what the radius is checked against)."""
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
    return (Cylinder(centre, a, radius, max(length, 1e-9)), _result(residuals),
            _span_across(pts, a))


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

    Raises
    ------
    DegenerateFit
        If the points lie in one plane or nearly so (as :func:`fit_primitive` tells a push
        point), or the radius is more than :data:`FLAT_RADIUS_RATIO` times their extent.
    """
    pts = _points(points, "points", 4)
    scaled, c, s = _scaled(pts)
    a = np.column_stack([2.0 * scaled, np.ones(len(scaled))])
    if np.linalg.matrix_rank(a, tol=1e-9) < 4:
        raise DegenerateFit("points: a sphere needs points that do not all lie in one plane "
                            "(the patch is flat); choose a box or a push point", "sphere",
                            ("box", "push_point"))
    flat, rms, span = _flatness(pts)
    if flat:
        raise _plane_refusal("sphere", rms, span)
    sol, *_ = np.linalg.lstsq(a, np.sum(scaled * scaled, axis=1), rcond=None)
    c0 = sol[:3]
    r0 = float(np.sqrt(max(sol[3] + c0 @ c0, 1e-12)))

    minus_one = np.full(len(scaled), -1.0)

    def model(x):
        d = scaled - x[:3]
        dist = np.linalg.norm(d, axis=1)
        u = d / np.maximum(dist, 1e-12)[:, None]
        return dist - x[3], np.column_stack([-u, minus_one])

    x, _ = _levenberg_marquardt(model, np.r_[c0, r0])
    centre = c + s * x[:3]
    radius = s * abs(float(x[3]))
    span = _span_across(pts)
    if radius > FLAT_RADIUS_RATIO * span:
        raise _flat_refusal("sphere", radius, span)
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

    Raises
    ------
    DegenerateFit
        If the points lie in one plane: a box of no thickness (:func:`fit_primitive` takes a
        flat patch's thickness from the part behind it).
    """
    import trimesh

    pts = _points(points, "points", 4)
    try:
        with np.errstate(invalid="ignore", divide="ignore"):  # a flat hull's mass properties
            to_origin, extents = trimesh.bounds.oriented_bounds(pts)
    except Exception as exc:  # qhull raises its own error types on degenerate input
        raise ValueError(f"points: no oriented bounding box ({exc})") from None
    box2world = np.linalg.inv(to_origin)
    rot = box2world[:3, :3]
    if np.linalg.det(rot) < 0.0:
        rot = rot * np.array([1.0, 1.0, -1.0])
    extents = np.asarray(extents, dtype=float)
    if np.min(extents) <= 1e-9 * np.max(extents):
        raise DegenerateFit("points: a box needs points that do not all lie in one plane (a "
                            "flat patch has no thickness); tag the whole part, or choose a "
                            "push point", "box", ("push_point",))
    box = _squared_up(box2world[:3, 3], rot, extents)
    return box, _result(_box_signed_distance(pts, box))


def _squared_up(centre, rotation, size) -> Box:
    """The box with its axes renamed and turned (the same box) so that its rotation is the
    nearest to the product frame's: of the 24 proper ways to label a box's axes, the one of
    largest trace. A box lying along the frame then has the identity rotation, whatever order
    the fit found its axes in, and its Euler angles (the editor's fields) are not at the
    gimbal lock a quarter turn gives."""
    from itertools import permutations, product

    rotation = np.asarray(rotation, dtype=float)
    best = None
    for order in permutations(range(3)):
        for signs in product((1.0, -1.0), repeat=3):
            candidate = rotation[:, order] * np.array(signs)
            if np.linalg.det(candidate) > 0.0:
                trace = float(np.trace(candidate))
                if best is None or trace > best[0] + 1e-12:
                    best = (trace, candidate, order)
    _, rot, order = best
    return Box(centre, rot, np.asarray(size, dtype=float)[list(order)])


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
