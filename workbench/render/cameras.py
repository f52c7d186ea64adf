"""Camera placement: the standard views, tight framing, and the view of an arm's posture.

Directions are in the product frame (x to the person's right, y away from the person, z up;
``docs/kinematics.md``): "front" looks at the product as the person at it sees it (from -y),
"top" from above with the person at the bottom of the picture, "side" from the person's
right, "iso" from the front right above.
"""

from __future__ import annotations

import numpy as np
from vtkmodules.vtkCommonCore import vtkIdList, vtkPoints
from vtkmodules.vtkCommonDataModel import vtkStaticCellLocator
from vtkmodules.vtkRenderingCore import vtkRenderer

from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere

__all__ = [
    "CLOSEUP_MARGIN_HAND_LENGTHS",
    "STANDARD_VIEWS",
    "Occluders",
    "choose_posture_direction",
    "closeup_points",
    "fit_camera",
    "fit_closeup",
    "primitive_extent_points",
    "set_view",
    "visible_points",
]

#: Camera direction (from the focal point towards the camera) and view-up, per view.
STANDARD_VIEWS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "front": ((0.0, -1.0, 0.0), (0.0, 0.0, 1.0)),
    "back": ((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)),
    "top": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    "side": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "right": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "left": ((-1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
    "iso": ((0.45, -1.0, 0.55), (0.0, 0.0, 1.0)),
}

#: The margin left around the framed bounds, as a fraction of the picture.
FIT_MARGIN = 0.06


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _aspect(renderer: vtkRenderer) -> float:
    """Width / height of the renderer's viewport (4:3 when it is in no window yet)."""
    window = renderer.GetRenderWindow()
    if window is None:
        return 4.0 / 3.0
    w, h = window.GetSize()
    vx0, vy0, vx1, vy1 = renderer.GetViewport()
    w, h = w * (vx1 - vx0), h * (vy1 - vy0)
    return float(w / h) if w > 0 and h > 0 else 4.0 / 3.0


def _bounds_corners(bounds) -> np.ndarray:
    b = np.asarray(bounds, dtype=float)
    if b.shape == (6,):  # VTK's (xmin, xmax, ymin, ymax, zmin, zmax)
        b = b.reshape(3, 2).T
    if b.shape == (3,):
        b = np.stack([b - 0.05, b + 0.05])
    if b.shape != (2, 3):
        raise ValueError(f"bounds: expected (2, 3) min/max corners, got shape {b.shape}")
    lo, hi = b
    return np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                     for z in (lo[2], hi[2])])


def _valid_bounds(bounds) -> bool:
    b = np.asarray(bounds, dtype=float).reshape(-1)
    return b.size == 6 and bool(np.all(np.isfinite(b))) and b[0] <= b[1] and b[2] <= b[3] \
        and b[4] <= b[5]


def visible_points(renderer: vtkRenderer, max_points: int = 60_000) -> np.ndarray | None:
    """``(k, 3)`` points of the visible actors' geometry (evenly thinned to about
    ``max_points``), in world coordinates; ``None`` when nothing is visible."""
    from vtkmodules.util.numpy_support import vtk_to_numpy

    chunks = []
    props = renderer.GetViewProps()
    for i in range(props.GetNumberOfItems()):
        actor = props.GetItemAsObject(i)
        if not actor.GetVisibility() or not hasattr(actor, "GetMapper"):
            continue
        mapper = actor.GetMapper()
        data = mapper.GetInput() if mapper is not None else None
        if data is None or data.GetNumberOfPoints() == 0:
            continue
        pts = vtk_to_numpy(data.GetPoints().GetData())
        m = np.array([[actor.GetMatrix().GetElement(r, c) for c in range(4)]
                      for r in range(4)])
        chunks.append((pts, m))
    if not chunks:
        return None
    total = sum(len(p) for p, _ in chunks)
    stride = max(1, total // max_points)
    out = [p[::stride] @ m[:3, :3].T + m[:3, 3] for p, m in chunks]
    return np.concatenate(out)


def fit_camera(renderer: vtkRenderer, direction, view_up, bounds, *,
               margin: float = FIT_MARGIN, aspect: float | None = None) -> None:
    """Point the camera along ``-direction`` at ``bounds`` and back off just far enough.

    ``bounds``: ``(2, 3)`` min/max corners (or VTK's 6-tuple), or ``(k, 3)`` points to frame
    (``k != 2``). The distance is the least at which every corner (or point) is inside the
    perspective frustum, with ``margin`` around; VTK's own ``ResetCamera`` fits the bounding
    *sphere* and leaves a third of the picture empty.
    """
    arr = np.asarray(bounds, dtype=float)
    corners = arr if arr.ndim == 2 and arr.shape[1] == 3 and len(arr) != 2 \
        else _bounds_corners(bounds)
    d = _unit(direction)
    up = np.asarray(view_up, dtype=float)
    up = up - np.dot(up, d) * d
    if np.linalg.norm(up) < 1e-6:  # looking along the up vector: take y up instead
        up = np.array([0.0, 1.0, 0.0]) - d[1] * d
    up = _unit(up)
    right = np.cross(up, d)  # camera x (d points back towards the camera)
    centre = 0.5 * (corners.min(axis=0) + corners.max(axis=0))
    rel = corners - centre
    x, y, z = rel @ right, rel @ up, rel @ d
    # centre the projected box, then back off
    cx, cy = 0.5 * (x.max() + x.min()), 0.5 * (y.max() + y.min())
    centre = centre + cx * right + cy * up
    x, y = x - cx, y - cy
    camera = renderer.GetActiveCamera()
    camera.ParallelProjectionOff()
    angle = np.radians(camera.GetViewAngle())
    tan_v = np.tan(0.5 * angle) * (1.0 - 2.0 * margin)
    tan_h = tan_v * (aspect if aspect is not None else _aspect(renderer))
    dist = float(np.max(np.maximum(z + np.abs(x) / tan_h, z + np.abs(y) / tan_v)))
    dist = max(dist, 1e-3, float(np.max(z)) * 1.05)
    camera.SetFocalPoint(*centre)
    camera.SetPosition(*(centre + dist * d))
    camera.SetViewUp(*up)
    renderer.ResetCameraClippingRange()


def set_view(renderer: vtkRenderer, name: str, *, focus=None, aspect: float | None = None) -> None:
    """One of :data:`STANDARD_VIEWS` or ``"fit"`` (the current direction, reframed).

    ``focus``: bounds ``(2, 3)`` or a point ``(3,)`` to frame instead of everything visible.
    """
    if focus is not None:
        bounds = focus
    else:
        bounds = visible_points(renderer)  # the geometry, tighter than its bounding box
        if bounds is None or len(bounds) < 3:
            vis = renderer.ComputeVisiblePropBounds()
            if not _valid_bounds(vis):
                renderer.ResetCamera()
                return
            bounds = vis
    if name == "fit":
        camera = renderer.GetActiveCamera()
        direction = np.subtract(camera.GetPosition(), camera.GetFocalPoint())
        if np.linalg.norm(direction) < 1e-12:
            direction, up = STANDARD_VIEWS["iso"]
        else:
            up = camera.GetViewUp()
    elif name in STANDARD_VIEWS:
        direction, up = STANDARD_VIEWS[name]
    else:
        raise ValueError(f"view: must be one of {', '.join([*STANDARD_VIEWS, 'fit'])}, "
                         f"got {name!r}")
    fit_camera(renderer, direction, up, bounds, aspect=aspect)


def _fibonacci_directions(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (3.0 - 5.0 ** 0.5) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)


class Occluders:
    """What can hide a point from a camera: ``vtkPolyData`` occluders joined under one cell
    locator. Build it once for several choices of a camera (a report's two pictures of a
    cell cast against the same parts and body) and pass it as their ``occluders``."""

    def __init__(self, polys) -> None:
        from vtkmodules.vtkFiltersCore import vtkAppendPolyData

        polys = [p for p in polys if p is not None and p.GetNumberOfCells() > 0]
        self.locator = None
        if polys:
            app = vtkAppendPolyData()
            for p in polys:
                app.AddInputData(p)
            app.Update()
            self._data = app.GetOutput()
            self.locator = vtkStaticCellLocator()
            self.locator.SetDataSet(self._data)
            self.locator.BuildLocator()


def _locator(occluders):
    """The cell locator of ``occluders`` (an :class:`Occluders` or a sequence of
    ``vtkPolyData``), or None when there are none."""
    if not isinstance(occluders, Occluders):
        occluders = Occluders(occluders)
    return occluders.locator


def choose_posture_direction(shoulder, elbow, wrist, grasp, *, forward, lateral,
                             occluders=(), n_candidates: int = 160) -> np.ndarray:
    """The direction (focal point -> camera) from which an arm's posture reads best.

    Candidates over the sphere are scored on four things, weighted:

    - **face-on** to the arm's plane (shoulder, elbow, wrist): an arm seen edge-on shows
      neither its elbow angle nor its swivel (weight 0.8);
    - **unhidden**: the fraction of the arm's joints, segment midpoints and the grasp point
      not behind a product part or the body, by ray casts against ``occluders``
      (``vtkPolyData``: the parts other than the control's own, the body sketch; or their
      :class:`Occluders`) (weight 1.5);
    - **from above** (elevation up to 45 deg, weight 0.4) and **from the person's side** of
      the product (``-forward``, weight 0.5), which is where a designer expects to stand;
      directions from behind the product are not considered;
    - **outside the body**: from the arm's own side (``lateral``, weight 0.5), so that the
      torso is not in front of the arm, and most of all from both at once (a three-quarter
      view over the working shoulder, weight 0.4).

    Returns
    -------
    (3,) float
        A unit vector.
    """
    s, e, w, g = (np.asarray(p, dtype=float) for p in (shoulder, elbow, wrist, grasp))
    forward, lateral = _unit(forward), _unit(lateral)
    normal = np.cross(e - s, w - s)
    if np.linalg.norm(normal) < 1e-9:  # a straight arm: its plane is free; take the vertical
        normal = np.cross(w - s, [0.0, 0.0, 1.0])
        if np.linalg.norm(normal) < 1e-9:
            normal = lateral
    normal = _unit(normal)
    cand = _fibonacci_directions(n_candidates)
    # Never from below the floor's side or from behind the product (where the person is not).
    cand = cand[(cand[:, 2] > -0.35) & (cand @ forward < 0.35)]
    face_on = np.abs(cand @ normal)
    elevation = np.clip(cand[:, 2], 0.0, np.sin(np.radians(45.0))) / np.sin(np.radians(45.0))
    person_side = np.clip(-(cand @ forward), 0.0, 1.0)
    outside = np.clip(cand @ lateral, 0.0, 1.0)
    score = (0.8 * face_on + 0.4 * elevation + 0.5 * person_side + 0.5 * outside
             + 0.4 * np.minimum(person_side, outside))
    samples = np.array([s, e, w, g, 0.5 * (s + e), 0.5 * (e + w), 0.5 * (w + g)])
    loc = _locator(occluders)
    if loc is not None:
        centre = samples.mean(axis=0)
        reach = 4.0 * float(np.max(np.linalg.norm(samples - centre, axis=1))) + 0.5
        # Only the most promising candidates are ray cast (cheapest first).
        order = np.argsort(-score)[:48]
        ids = vtkIdList()
        pts = vtkPoints()
        for k in order:
            cam = centre + reach * cand[k]
            hidden = 0
            for p in samples:
                # stop a little short of the sample: the grasp point lies on the control
                end = p + 0.01 * _unit(cam - p)
                if loc.IntersectWithLine(cam, end, 1e-6, pts, ids) and ids.GetNumberOfIds():
                    hidden += 1
            score[k] += 1.5 * (1.0 - hidden / len(samples))
        rest = np.setdiff1d(np.arange(len(cand)), order)
        score[rest] -= 10.0
    else:
        score += 1.5
    return cand[int(np.argmax(score))]


# -- the close-up of a hand on its control --------------------------------------------------
#: How much room a close-up leaves round the hand and the control, as a fraction of the
#: manikin's hand length (ENGINEERING ESTIMATE, docs/sources.md: enough to show the fingers'
#: tips and the control's neighbourhood, little enough that a 13 mm knob still reads).
CLOSEUP_MARGIN_HAND_LENGTHS = 0.25

#: A close-up looks at the control from in front of it: its direction makes at least this
#: cosine with the person's backward direction (a camera level with the panel's face looks
#: along it, and one close above the product through its top).
CLOSEUP_MIN_FRONT = 0.15

#: The half-size given to a push point (a contact without a size) in a close-up's framing.
PUSH_POINT_HALF_M = 0.01


def primitive_extent_points(primitive) -> np.ndarray:
    """``(k, 3)`` points (metres, product frame) spanning a control's fitted primitive: a
    cylinder's or rod's rims, a box's corners, a sphere's poles, a push point's contact
    widened by :data:`PUSH_POINT_HALF_M`: what a close-up frames of the control."""
    if isinstance(primitive, Cylinder | Rod):
        c, a = np.asarray(primitive.centre, float), _unit(primitive.axis)
        u = np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0])
        u = _unit(u)
        v = np.cross(a, u)
        ring = [np.cos(t) * u + np.sin(t) * v for t in np.linspace(0, 2 * np.pi, 8,
                                                                   endpoint=False)]
        return np.array([c + s * 0.5 * primitive.length * a + primitive.radius * r
                         for s in (-1.0, 1.0) for r in ring])
    if isinstance(primitive, Box):
        c, rot = np.asarray(primitive.centre, float), np.asarray(primitive.rotation, float)
        half = 0.5 * np.asarray(primitive.size, float)
        return np.array([c + rot @ (half * np.array([sx, sy, sz])) for sx in (-1, 1)
                         for sy in (-1, 1) for sz in (-1, 1)])
    if isinstance(primitive, Sphere):
        c, r = np.asarray(primitive.centre, float), float(primitive.radius)
        return np.concatenate([c + r * np.eye(3), c - r * np.eye(3)])
    if isinstance(primitive, PushPoint):
        p, h = np.asarray(primitive.position, float), PUSH_POINT_HALF_M
        return np.concatenate([p + h * np.eye(3), p - h * np.eye(3)])
    raise ValueError(f"primitive: unknown type {type(primitive).__name__}")


def closeup_points(controls, hands, hand_length_m: float) -> np.ndarray:
    """``(k, 3)`` points a close-up of a grasp frames: the controls' extents
    (:func:`primitive_extent_points`), and for each hand ``(wrist, grasp)`` its wrist, its
    grasp point and its fingers' reach (one hand length from the wrist through the grasp
    point), all in metres."""
    pts = [primitive_extent_points(p) for p in controls]
    for wrist, grasp in hands:
        w, g = np.asarray(wrist, float), np.asarray(grasp, float)
        d = g - w
        tip = w + hand_length_m * d / np.linalg.norm(d) if np.linalg.norm(d) > 1e-9 else g
        pts.append(np.array([w, g, tip]))
    if not pts:
        raise ValueError("a close-up needs a control or a hand to frame")
    return np.concatenate(pts)


def fit_closeup(renderer: vtkRenderer, direction, points, room_m: float, *,
                aspect: float | None = None) -> None:
    """Look along ``-direction`` (z up) at ``points`` from as near as leaves ``room_m``
    round each of them in the picture: a close-up of a hand on its control."""
    d = _unit(direction)
    up = np.array([0.0, 0.0, 1.0]) - d[2] * d
    if np.linalg.norm(up) < 1e-6:
        up = np.array([0.0, 1.0, 0.0]) - d[1] * d
    up = _unit(up)
    right = np.cross(up, d)
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    padded = np.concatenate([pts] + [pts + room_m * s * axis for axis in (right, up)
                                     for s in (-1.0, 1.0)])
    fit_camera(renderer, d, up, padded, margin=0.02, aspect=aspect)


def _segment_distance(p0, p1, q0, q1) -> np.ndarray:
    """The least distances between the segments ``p0[i] p1[i]`` (``(n, 3)`` each) and the
    segment ``q0 q1`` (``(3,)`` each) (Ericson, Real-Time Collision Detection, 5.1.9):
    whether a line of sight passes through an arm's capsule."""
    d1 = p1 - p0
    d2 = np.asarray(q1, float) - np.asarray(q0, float)
    r = p0 - np.asarray(q0, float)
    a = np.einsum("ij,ij->i", d1, d1)
    e = float(d2 @ d2)
    f = r @ d2
    c = np.einsum("ij,ij->i", d1, r)
    b = d1 @ d2
    denom = a * e - b * b
    s = np.where(denom > 1e-12, np.clip((b * f - c * e) / np.where(denom > 1e-12, denom, 1.0),
                                        0.0, 1.0), 0.0)
    t = (b * s + f) / e if e > 1e-12 else np.zeros_like(s)
    s = np.where(t < 0.0, np.clip(-c / np.maximum(a, 1e-12), 0.0, 1.0),
                 np.where(t > 1.0, np.clip((b - c) / np.maximum(a, 1e-12), 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    diff = p0 + d1 * s[:, None] - (np.asarray(q0, float) + np.outer(t, d2))
    return np.linalg.norm(diff, axis=1)


def closeup_samples(hand_frames, hand_length_m: float, hand_breadth_m: float) -> np.ndarray:
    """``(k, 3)`` points of each hand (``(4, 4)`` hand frames: x radial, z distal, origin at
    the wrist) that a close-up must not hide: the palm, the fingers' middle and their radial
    and ulnar edges."""
    pts = []
    for f in hand_frames:
        f = np.asarray(f, dtype=float)
        w, x, z = f[:3, 3], f[:3, 0], f[:3, 2]
        pts += [w + 0.3 * hand_length_m * z, w + 0.75 * hand_length_m * z,
                w + 0.6 * hand_length_m * z + 0.4 * hand_breadth_m * x,
                w + 0.6 * hand_length_m * z - 0.4 * hand_breadth_m * x]
    return np.array(pts)


def choose_closeup_direction(hand_frames, frame_points, *, forward, room_m: float,
                             hand_length_m: float, hand_breadth_m: float, prefer=None,
                             arm_segments=(), occluders=(), n_candidates: int = 160
                             ) -> np.ndarray:
    """The direction (focal point -> camera) of a close-up of a hand on its control.

    Candidates over the sphere (not from behind the product, nor from below) are scored:

    - **side-on to the grip**: along the hand's radial axis (x), the palm and the curled
      fingers are seen in profile round the control (weight 1.0);
    - **unhidden**: the share of the hand's points (:func:`closeup_samples`) and, counting
      half as much, of ``frame_points`` (the control's outline) not behind a
      product part, the body (``occluders``: ``vtkPolyData`` or :class:`Occluders`) or
      the arm's own segments
      (``arm_segments``: ``(p0, p1, radius)``), ray cast from where the close-up's camera
      will stand (weight 2.0);
    - **from the person's side** (``-forward``, weight 0.4), **from above** (weight 0.2)
      and **near** ``prefer`` (the whole view's direction, so that both pictures of a cell
      look from one side; weight 0.3).

    Returns
    -------
    (3,) float
        A unit vector.
    """
    frames = [np.asarray(f, dtype=float) for f in hand_frames]
    forward = _unit(forward)
    cand = _fibonacci_directions(n_candidates)
    # From the person's side of the control only: a close camera level with the product's
    # face or behind it looks along (or through) the panel the control is on.
    cand = cand[(cand[:, 2] > -0.35) & (cand @ forward < -CLOSEUP_MIN_FRONT)]
    side_on = (np.max([np.abs(cand @ f[:3, 0]) for f in frames], axis=0) if frames
               else np.zeros(len(cand)))
    person_side = np.clip(-(cand @ forward), 0.0, 1.0)
    above = np.clip(cand[:, 2], 0.0, 0.7) / 0.7
    near = np.clip(cand @ _unit(prefer), 0.0, 1.0) if prefer is not None else 0.0
    score = 1.0 * side_on + 0.4 * person_side + 0.2 * above + 0.3 * near
    hand = closeup_samples(frames, hand_length_m, hand_breadth_m)
    if len(hand) == 0:
        return cand[int(np.argmax(score))]
    control = np.asarray(frame_points, dtype=float).reshape(-1, 3)
    pts = np.concatenate([control, hand])
    # the hand counts twice as much as the control's outline
    samples = np.concatenate([hand, control])
    weights = np.concatenate([np.full(len(hand), 2.0), np.ones(len(control))])
    weights /= weights.sum()
    centre = 0.5 * (pts.min(axis=0) + pts.max(axis=0))
    radius = float(np.max(np.linalg.norm(pts - centre, axis=1))) + room_m
    distance = radius / np.tan(np.radians(15.0))  # VTK's 30 deg view angle
    loc = _locator(occluders)
    order = np.argsort(-score)[:48]
    ids, hit_pts = vtkIdList(), vtkPoints()
    # The lines of sight of every candidate camera to every sample (stopping just short of
    # it), and which of them an arm's own segment crosses, all at once.
    cams = centre + distance * cand[order]  # (k, 3)
    towards = cams[:, None, :] - samples[None]  # (k, m, 3)
    all_ends = samples[None] + 0.005 * towards / np.linalg.norm(towards, axis=2)[..., None]
    from_cams = np.repeat(cams, len(samples), axis=0)
    shadowed = np.zeros(len(order) * len(samples), dtype=bool)
    for p0, p1, r in arm_segments:
        shadowed |= _segment_distance(from_cams, all_ends.reshape(-1, 3),
                                      np.asarray(p0, float), np.asarray(p1, float)) < r
    shadowed = shadowed.reshape(len(order), len(samples))
    for j, k in enumerate(order):
        cam, ends, hidden = cams[j], all_ends[j], shadowed[j].copy()
        if loc is not None:
            for i, end in enumerate(ends):
                if not hidden[i] and loc.IntersectWithLine(cam, end, 1e-6, hit_pts, ids) \
                        and ids.GetNumberOfIds():
                    hidden[i] = True
        score[k] += 2.0 * (1.0 - float(weights @ hidden))
    rest = np.setdiff1d(np.arange(len(cand)), order)
    score[rest] -= 10.0
    return cand[int(np.argmax(score))]
