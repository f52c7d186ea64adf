"""Small functions that build VTK actors from plain data (numpy arrays and core primitives).

Nothing here knows the model or the layout: :mod:`workbench.render.scene_view` decides what
to draw and calls these. Every position is in the product frame, metres; every colour an RGB
triple in [0, 1] (:mod:`workbench.render.colours`). Each function returns new actors the
caller owns; they hold their own copies of the data (no numpy array must outlive them).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk, numpy_to_vtkIdTypeArray
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkCellArray, vtkPolyData
from vtkmodules.vtkCommonMath import vtkMatrix4x4
from vtkmodules.vtkCommonTransforms import vtkTransform
from vtkmodules.vtkFiltersCore import vtkAppendPolyData, vtkFeatureEdges, vtkPolyDataNormals
from vtkmodules.vtkFiltersGeneral import vtkTransformFilter
from vtkmodules.vtkFiltersSources import (
    vtkArrowSource,
    vtkCubeSource,
    vtkCylinderSource,
    vtkSphereSource,
)
from vtkmodules.vtkRenderingCore import vtkActor, vtkPolyDataMapper

from workbench.core import grasps
from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere
from workbench.core.transforms import check_finite, rot_x
from workbench.render import colours

__all__ = [
    "ARM_RADII_M",
    "arm_actors",
    "capsule_actor",
    "feature_edges",
    "lines_actor",
    "mesh_actor",
    "point_marker",
    "polydata_from_arrays",
    "primitive_actor",
    "reach_envelope_actor",
]

#: Default segment radii (upper arm at the shoulder and the elbow, forearm at the elbow and
#: the wrist), metres: about a 50th-percentile man's arm girths / 2 pi, a little slimmer so
#: that a control behind the arm stays visible.
ARM_RADII_M = (0.042, 0.036, 0.033, 0.024)

#: Finger flexion (MCP, PIP, DIP, degrees) of a hand drawn without a grasp mode: relaxed.
#: Each grasp mode's is the core's (``grasps.FINGER_FLEXION_DEG``).
_RELAXED_FLEXION_DEG = (15.0, 20.0, 10.0)


# ---------------------------------------------------------------------------------------
# numpy <-> VTK
# ---------------------------------------------------------------------------------------
def polydata_from_arrays(vertices, faces, normals=None) -> vtkPolyData:
    """A triangle vtkPolyData from ``(n, 3) float`` vertices and ``(m, 3) int`` faces.

    The arrays are copied (deep), so the polydata does not depend on them afterwards; this
    is the fast path (no Python loop: 1M triangles in about 10 ms).
    """
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"vertices: expected shape (n, 3), got {v.shape}")
    if f.size == 0:
        f = f.reshape(0, 3)
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"faces: expected shape (m, 3), got {f.shape}")
    if f.size and (f.min() < 0 or f.max() >= len(v)):
        raise ValueError(f"faces: indices must lie in [0, {len(v)})")
    points = vtkPoints()
    points.SetData(numpy_to_vtk(v, deep=True))
    cells = vtkCellArray()
    offsets = np.arange(0, 3 * len(f) + 1, 3, dtype=np.int64)
    cells.SetData(numpy_to_vtkIdTypeArray(offsets, deep=True),
                  numpy_to_vtkIdTypeArray(f.reshape(-1), deep=True))
    poly = vtkPolyData()
    poly.SetPoints(points)
    poly.SetPolys(cells)
    if normals is not None:
        n = np.ascontiguousarray(normals, dtype=np.float64)
        if n.shape != v.shape:
            raise ValueError(f"normals: expected shape {v.shape}, got {n.shape}")
        arr = numpy_to_vtk(n, deep=True)
        arr.SetName("Normals")
        poly.GetPointData().SetNormals(arr)
    return poly


def _matrix(t: np.ndarray) -> vtkMatrix4x4:
    m = vtkMatrix4x4()
    for i in range(4):
        for j in range(4):
            m.SetElement(i, j, float(t[i, j]))
    return m


def _transformed(poly: vtkPolyData, t: np.ndarray) -> vtkPolyData:
    """``poly`` moved by the 4x4 ``t`` (normals rotated with it), as new data."""
    transform = vtkTransform()
    transform.SetMatrix(_matrix(t))
    f = vtkTransformFilter()
    f.SetTransform(transform)
    f.SetInputData(poly)
    f.Update()
    out = vtkPolyData()
    out.ShallowCopy(f.GetOutput())
    return out


def _append(polys) -> vtkPolyData:
    app = vtkAppendPolyData()
    for p in polys:
        app.AddInputData(p)
    app.Update()
    out = vtkPolyData()
    out.ShallowCopy(app.GetOutput())
    return out


def _actor(poly: vtkPolyData, color, opacity: float = 1.0, *, ambient: float = 0.15,
           diffuse: float = 0.85, specular: float = 0.15, scalars: bool = False) -> vtkActor:
    mapper = vtkPolyDataMapper()
    mapper.SetInputData(poly)
    if scalars:
        mapper.SetColorModeToDirectScalars()
        mapper.ScalarVisibilityOn()
    else:
        mapper.ScalarVisibilityOff()
    actor = vtkActor()
    actor.SetMapper(mapper)
    prop = actor.GetProperty()
    prop.SetColor(*(float(c) for c in color))
    prop.SetOpacity(float(opacity))
    prop.SetAmbient(ambient)
    prop.SetDiffuse(diffuse)
    prop.SetSpecular(specular)
    prop.SetSpecularPower(20.0)
    return actor


def _frame_with_z(z: np.ndarray) -> np.ndarray:
    """A rotation whose third column is the unit vector ``z``."""
    z = z / np.linalg.norm(z)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _pose(rotation: np.ndarray, origin: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = origin
    return t


# ---------------------------------------------------------------------------------------
# Meshes
# ---------------------------------------------------------------------------------------
def mesh_actor(vertices, faces, color=colours.PART_RGB, opacity: float = 1.0, *,
               feature_angle_deg: float = 35.0) -> vtkActor:
    """A product part from ``(n, 3) float`` vertices (metres) and ``(m, 3) int`` faces.

    Normals are computed with edges sharper than ``feature_angle_deg`` split, so that CAD's
    flat faces render flat and its fillets smooth.
    """
    poly = polydata_from_arrays(vertices, faces)
    normals = vtkPolyDataNormals()
    normals.SetInputData(poly)
    normals.SetFeatureAngle(float(feature_angle_deg))
    normals.SplittingOn()
    normals.ConsistencyOff()  # meshes.load_mesh already gives consistent winding
    normals.AutoOrientNormalsOff()
    normals.ComputeCellNormalsOff()
    normals.Update()
    out = vtkPolyData()
    out.ShallowCopy(normals.GetOutput())
    return _actor(out, color, opacity, ambient=0.2, diffuse=0.8, specular=0.1)


#: Edges sharper than this are drawn as the part's outline.
OUTLINE_ANGLE_DEG = 40.0


def feature_edges(poly: vtkPolyData, angle_deg: float = OUTLINE_ANGLE_DEG) -> vtkPolyData:
    """The outline of a surface: its edges sharper than ``angle_deg`` and its open edges,
    as lines (what a CAD view draws; a flat-lit face otherwise loses its borders)."""
    fe = vtkFeatureEdges()
    fe.SetInputData(poly)
    fe.SetFeatureAngle(float(angle_deg))
    fe.FeatureEdgesOn()
    fe.BoundaryEdgesOn()
    fe.NonManifoldEdgesOn()
    fe.ManifoldEdgesOff()
    fe.ColoringOff()
    fe.Update()
    out = vtkPolyData()
    out.ShallowCopy(fe.GetOutput())
    return out


def lines_actor(poly: vtkPolyData, color, width: float = 1.0) -> vtkActor:
    """Lines drawn unlit in one colour, pulled slightly towards the camera so that they
    win against the surface they lie on."""
    mapper = vtkPolyDataMapper()
    mapper.SetInputData(poly)
    mapper.ScalarVisibilityOff()
    mapper.SetRelativeCoincidentTopologyLineOffsetParameters(-1.0, -4.0)
    actor = vtkActor()
    actor.SetMapper(mapper)
    prop = actor.GetProperty()
    prop.SetColor(*(float(c) for c in color))
    prop.SetLineWidth(float(width))
    prop.LightingOff()
    return actor


# ---------------------------------------------------------------------------------------
# Capsules (arm segments)
# ---------------------------------------------------------------------------------------
def _capsule_arrays(p0: np.ndarray, p1: np.ndarray, r0: float, r1: float,
                    around: int = 28, rings: int = 7):
    """Vertices, faces and normals of a closed (tapered) capsule from ``p0`` to ``p1``.

    Two hemispheres of radii ``r0`` and ``r1`` joined by a straight band; the normals are
    the spheres' (exact for ``r0 == r1``, a fair shading otherwise).
    """
    axis = p1 - p0
    length = float(np.linalg.norm(axis))
    rot = _frame_with_z(axis if length > 1e-12 else np.array([0.0, 0.0, 1.0]))
    # An arm's segments keep their lengths from frame to frame: the capsule is built once in
    # its own frame and only moved (a drag redraws the arm at every mouse move).
    # Lengths to the millimetre (results positions are rounded to 0.1 mm, so a segment's
    # length jitters by that much between postures; a millimetre is not seen).
    v, f, nrm = _capsule_local(round(length, 3), float(r0), float(r1), int(around), int(rings))
    return v @ rot.T + p0, f, nrm @ rot.T


@lru_cache(maxsize=256)
def _capsule_local(length: float, r0: float, r1: float, around: int, rings: int):
    """The capsule of :func:`_capsule_arrays` along +z from the origin (read-only arrays)."""
    theta = np.linspace(0.0, 2.0 * np.pi, around, endpoint=False)
    circle = np.stack([np.cos(theta), np.sin(theta)], 1)
    # Rings from the p0 pole (-z) up to the p1 pole (+z): latitude a in [-90, 90] deg.
    lat_bottom = np.linspace(-np.pi / 2, 0.0, rings + 1)[1:]
    lat_top = np.linspace(0.0, np.pi / 2, rings + 1)[:-1]
    ring_specs = [(0.0, r0, a) for a in lat_bottom] + [(length, r1, a) for a in lat_top]
    verts = [np.array([0.0, 0.0, -r0])]
    norms = [np.array([0.0, 0.0, -1.0])]
    for z0, r, a in ring_specs:
        n = np.column_stack([np.cos(a) * circle, np.full(around, np.sin(a))])
        verts.extend(n * r + [0.0, 0.0, z0])
        norms.extend(n)
    verts.append(np.array([0.0, 0.0, length + r1]))
    norms.append(np.array([0.0, 0.0, 1.0]))
    v = np.array(verts)
    nrm = np.array(norms)
    faces = []
    k = np.arange(around)
    kn = (k + 1) % around
    first = 1
    faces.append(np.column_stack([np.zeros(around, int), first + kn, first + k]))
    for i in range(len(ring_specs) - 1):
        a, b = first + i * around, first + (i + 1) * around
        faces.append(np.column_stack([a + k, a + kn, b + kn]))
        faces.append(np.column_stack([a + k, b + kn, b + k]))
    last = first + (len(ring_specs) - 1) * around
    top = len(v) - 1
    faces.append(np.column_stack([last + k, last + kn, np.full(around, top)]))
    f = np.concatenate(faces)
    for arr in (v, f, nrm):
        arr.setflags(write=False)
    return v, f, nrm


def capsule_actor(p0, p1, radius, color=colours.ARM_RGB, opacity: float = 1.0) -> vtkActor:
    """A capsule from ``p0`` to ``p1`` (metres); ``radius`` a float or ``(r0, r1)`` to taper.

    One closed surface with smooth normals: an arm segment with its joints rounded.
    """
    a = check_finite(p0, "p0", (3,))
    b = check_finite(p1, "p1", (3,))
    r0, r1 = (radius, radius) if np.isscalar(radius) else tuple(radius)
    if not (r0 > 0 and r1 > 0):
        raise ValueError(f"radius: must be > 0, got {radius!r}")
    v, f, n = _capsule_arrays(a, b, float(r0), float(r1))
    return _actor(polydata_from_arrays(v, f, n), color, opacity, specular=0.25)


# ---------------------------------------------------------------------------------------
# Primitives and markers
# ---------------------------------------------------------------------------------------
def _source_output(source) -> vtkPolyData:
    source.Update()
    out = vtkPolyData()
    out.ShallowCopy(source.GetOutput())
    return out


def _axial_poly(centre, axis, radius: float, length: float, resolution: int = 40):
    cyl = vtkCylinderSource()  # along +y, centred at the origin
    cyl.SetRadius(radius)
    cyl.SetHeight(length)
    cyl.SetResolution(resolution)
    cyl.CappingOn()
    rot = _frame_with_z(np.asarray(axis, dtype=float))
    # VTK's cylinder runs along y: map y -> axis (columns x, axis, x cross axis).
    r = np.column_stack([rot[:, 0], rot[:, 2], np.cross(rot[:, 0], rot[:, 2])])
    return _transformed(_source_output(cyl), _pose(r, np.asarray(centre, dtype=float)))


def _sphere_poly(centre, radius: float, resolution: int = 32) -> vtkPolyData:
    s = vtkSphereSource()
    s.SetCenter(*(float(c) for c in centre))
    s.SetRadius(float(radius))
    s.SetThetaResolution(resolution)
    s.SetPhiResolution(max(8, resolution // 2))
    return _source_output(s)


def _box_poly(centre, rotation, size) -> vtkPolyData:
    c = vtkCubeSource()
    c.SetXLength(float(size[0]))
    c.SetYLength(float(size[1]))
    c.SetZLength(float(size[2]))
    return _transformed(_source_output(c), _pose(np.asarray(rotation, dtype=float),
                                                 np.asarray(centre, dtype=float)))


def _arrow_poly(tail, tip, shaft_radius_m: float = 0.0025) -> vtkPolyData:
    """An arrow from ``tail`` to ``tip`` (VTK's arrow runs along +x from 0 to 1)."""
    tail = np.asarray(tail, dtype=float)
    d = np.asarray(tip, dtype=float) - tail
    length = float(np.linalg.norm(d))
    a = vtkArrowSource()
    a.SetTipResolution(24)
    a.SetShaftResolution(24)
    a.SetShaftRadius(shaft_radius_m / length)
    a.SetTipRadius(2.6 * shaft_radius_m / length)
    a.SetTipLength(0.3)
    rot = _frame_with_z(d)
    # local x -> d: columns (d, a perpendicular, their cross), scaled to the length (the
    # radii above were given relative to it)
    r = np.column_stack([rot[:, 2], rot[:, 0], rot[:, 1]])
    return _transformed(_source_output(a), _pose(length * r, tail))


#: How much a primitive is drawn larger than its fitted size, so that it shows over the part's
#: own mesh instead of fighting it for the same pixels.
_PRIMITIVE_INFLATE_M = 0.0008
#: Length of a push point's arrow.
PUSH_ARROW_M = 0.04


def primitive_actor(primitive, color=colours.PRIMITIVE_RGB, opacity: float = 1.0) -> vtkActor:
    """The fitted primitive of a control, drawn over its part.

    Cylinders and rods as capped cylinders along their axis, spheres, boxes along their
    axes, and a push point as an arrow pointing into the surface at the contact (along
    ``-normal``, the push direction) with a small disc on the surface.
    """
    inflate = _PRIMITIVE_INFLATE_M
    if isinstance(primitive, Cylinder | Rod):
        poly = _axial_poly(primitive.centre, primitive.axis, primitive.radius + inflate,
                           primitive.length + 2 * inflate)
    elif isinstance(primitive, Sphere):
        poly = _sphere_poly(primitive.centre, primitive.radius + inflate)
    elif isinstance(primitive, Box):
        poly = _box_poly(primitive.centre, primitive.rotation,
                         np.asarray(primitive.size) + 2 * inflate)
    elif isinstance(primitive, PushPoint):
        p, n = np.asarray(primitive.position), np.asarray(primitive.normal)
        arrow = _arrow_poly(p + (PUSH_ARROW_M + inflate) * n, p + inflate * n)
        disc = _axial_poly(p + 0.5 * inflate * n, n, 0.008, inflate)
        poly = _append([arrow, disc])
    else:
        raise ValueError(f"primitive: expected a Cylinder, Rod, Sphere, Box or PushPoint, got "
                         f"{type(primitive).__name__}")
    return _actor(poly, color, opacity, ambient=0.25, diffuse=0.75, specular=0.3)


#: Facets round a status marker's ball: within 2 % of its radius (0.2 mm for 9 mm) of a
#: sphere. A report's pictures draw 30 of them, and a software renderer's time goes with
#: the triangles (docs/performance.md): 28 made each marker 730 triangles for nothing seen.
MARKER_RESOLUTION = 16


def point_marker(position, status_color, radius_m: float = 0.009, stem_from=None) -> vtkActor:
    """A status marker: a ball at ``position``, on a thin stem from ``stem_from`` if given.

    The ball is lit mostly by ambient light so that its colour stays close to the status
    colour from every side (the status is the message, not the shape).
    """
    p = check_finite(position, "position", (3,))
    polys = [_sphere_poly(p, radius_m, resolution=MARKER_RESOLUTION)]
    if stem_from is not None:
        s = check_finite(stem_from, "stem_from", (3,))
        if np.linalg.norm(p - s) > radius_m:
            v, f, n = _capsule_arrays(s, p, 0.18 * radius_m, 0.18 * radius_m, around=12,
                                      rings=2)
            polys.append(polydata_from_arrays(v, f, n))
    poly = polys[0] if len(polys) == 1 else _append(polys)
    return _actor(poly, status_color, ambient=0.55, diffuse=0.5, specular=0.2)


# ---------------------------------------------------------------------------------------
# The arm
# ---------------------------------------------------------------------------------------
def _hand_frame_guess(wrist: np.ndarray, grasp: np.ndarray, side: str) -> np.ndarray:
    """A hand frame when only the wrist and the grasp frame are known: z distal towards the
    grasp point, x radial along the grasp x-axis made perpendicular to z."""
    z = grasp[:3, 3] - wrist
    z = z / np.linalg.norm(z) if np.linalg.norm(z) > 1e-9 else grasp[:3, 2]
    x = grasp[:3, 0] - np.dot(grasp[:3, 0], z) * z
    if np.linalg.norm(x) < 1e-6:
        x = _frame_with_z(z)[:, 0]
    x /= np.linalg.norm(x)
    return _pose(np.column_stack([x, np.cross(z, x), z]), wrist)


def _hand_poly(hand2world: np.ndarray, side: str, hand_length_m: float, hand_breadth_m: float,
               grasp_mode: str | None, finger_curl_deg: float = 0.0) -> vtkPolyData:
    """A sketch of the hand in its frame (docs/kinematics.md: x radial, z distal, y dorsal for
    the right hand and palmar for the left): the palm as a flat box, the four fingers as one
    broad chain of three boxes flexed towards the palm as the grasp mode holds them, curled
    at the knuckles by ``finger_curl_deg`` more (the posture's choice, ``grasp_choice``: the
    grasp frame turns with the fingers about the knuckle, so the fingers drawn reach the
    control the posture holds).

    The sketch is built once per hand, grasp mode and curl in the hand frame, then moved."""
    local = _hand_local(side, round(float(hand_length_m), 6), round(float(hand_breadth_m), 6),
                        grasp_mode, round(float(finger_curl_deg), 1))
    return _transformed(local, np.asarray(hand2world, dtype=float))


@lru_cache(maxsize=64)
def _hand_local(side: str, hand_length_m: float, hand_breadth_m: float,
                grasp_mode: str | None, finger_curl_deg: float = 0.0) -> vtkPolyData:
    hl, hb = hand_length_m, hand_breadth_m
    palmar = -1.0 if side == "right" else 1.0  # the y direction of the palm's front
    thick = grasps.PALM_THICKNESS_HB * hb
    palm_len = grasps.MIDDLE_MCP_HL * hl
    x0 = grasps.FINGERS_CENTRE_HB * hb
    polys = [_box_poly([x0, 0.0, 0.5 * palm_len], np.eye(3), [0.95 * hb, thick, palm_len])]
    flex = list(grasps.FINGER_FLEXION_DEG.get(grasp_mode or "", _RELAXED_FLEXION_DEG))
    flex[0] += finger_curl_deg  # the curl turns the fingers about the knuckles' line
    lengths = [f * hl for f in grasps.MIDDLE_PHALANGES_HL]
    thickness = [grasps.MIDDLE_PROXIMAL_THICKNESS_HB * hb,
                 grasps.MIDDLE_MIDDLE_THICKNESS_HB * hb, 0.9 * grasps.MIDDLE_MIDDLE_THICKNESS_HB
                 * hb]
    # The finger chain hinges at the MCP line and flexes about the radial axis (x), its
    # distal direction turning towards the palm: Rx(angle) for the right hand, whose palm
    # faces -y, Rx(-angle) for the left.
    origin = np.array([x0, 0.0, palm_len])
    angle = 0.0
    for length, t, f in zip(lengths, thickness, flex, strict=True):
        angle += np.radians(f)
        rot = rot_x(-palmar * angle)
        distal = rot[:, 2]
        polys.append(_box_poly(origin + 0.5 * length * distal, rot,
                               [0.85 * hb, t, 1.02 * length]))
        origin = origin + length * distal
    return _append(polys)


def _triad_poly(frame: np.ndarray, length_m: float) -> vtkPolyData:
    """The frame's axes as coloured arrows (x red, y green, z blue): one triad built at the
    origin per length, moved to the frame."""
    return _transformed(_triad_local(round(float(length_m), 6)), np.asarray(frame, float))


@lru_cache(maxsize=8)
def _triad_local(length_m: float) -> vtkPolyData:
    polys = []
    o = np.zeros(3)
    for axis in range(3):
        tip = o + length_m * np.eye(3)[:, axis]
        p = _arrow_poly(o, tip, shaft_radius_m=0.04 * length_m)
        rgb = np.array(colours.TRIAD_RGB[axis]) * 255.0
        n = p.GetNumberOfPoints()
        arr = numpy_to_vtk(np.tile(rgb.astype(np.uint8), (n, 1)), deep=True)
        arr.SetName("Colors")
        p.GetPointData().SetScalars(arr)
        polys.append(p)
    return _append(polys)


def arm_actors(elbow, wrist, grasp_frame, shoulder, radii=ARM_RADII_M, color=colours.ARM_RGB,
               *, hand_frame=None, side: str = "right", hand_length_m: float = 0.19,
               hand_breadth_m: float = 0.089, grasp_mode: str | None = None,
               triad_length_m: float = 0.045, opacity: float = 1.0,
               finger_curl_deg: float = 0.0) -> dict[str, vtkActor]:
    """The actors of one arm in a posture, in the product frame.

    Parameters
    ----------
    elbow, wrist, shoulder : (3,) float
        Joint centres, metres.
    grasp_frame : (4, 4) float
        The grasp frame (its origin is where the control is held).
    radii : 4 floats
        Upper arm at the shoulder and at the elbow, forearm at the elbow and at the wrist.
    hand_frame : (4, 4) float, optional
        The hand frame (``kinematics.Frames.hand`` mapped to the product frame); guessed from
        the wrist and the grasp frame when not given.
    side : {"right", "left"}
        Which hand: the palm faces -y of the right hand frame and +y of the left's.
    hand_length_m, hand_breadth_m : float
        The manikin's hand.
    grasp_mode : str, optional
        How the fingers are drawn (``grasps.GRASP_MODES``).
    finger_curl_deg : float
        How much more the posture curls the fingers than the mode's shape (its
        ``grasp_choice``; negative: straighter).
    triad_length_m : float
        Length of the grasp frame's axes; 0 for none.

    Returns
    -------
    dict
        ``"upper_arm"``, ``"forearm"``, ``"hand"`` and (unless ``triad_length_m`` is 0)
        ``"grasp_triad"``, each a vtkActor.
    """
    s = check_finite(shoulder, "shoulder", (3,))
    e = check_finite(elbow, "elbow", (3,))
    w = check_finite(wrist, "wrist", (3,))
    g = check_finite(grasp_frame, "grasp_frame", (4, 4))
    if side not in ("right", "left"):
        raise ValueError(f"side: must be 'right' or 'left', got {side!r}")
    if len(radii) != 4:
        raise ValueError(f"radii: expected 4 radii, got {radii!r}")
    h = (_hand_frame_guess(w, g, side) if hand_frame is None
         else check_finite(hand_frame, "hand_frame", (4, 4)))
    hand_rgb = tuple(0.7 * c for c in color) if color != colours.ARM_RGB else colours.HAND_RGB
    actors = {
        "upper_arm": capsule_actor(s, e, (radii[0], radii[1]), color, opacity),
        "forearm": capsule_actor(e, w, (radii[2], radii[3]), color, opacity),
        "hand": _actor(_hand_poly(h, side, hand_length_m, hand_breadth_m, grasp_mode,
                                  finger_curl_deg),
                       hand_rgb, opacity, specular=0.2),
    }
    if triad_length_m > 0:
        actors["grasp_triad"] = _actor(_triad_poly(g, triad_length_m), (1.0, 1.0, 1.0),
                                       ambient=0.4, diffuse=0.6, scalars=True)
    return actors


# ---------------------------------------------------------------------------------------
# The reach envelope
# ---------------------------------------------------------------------------------------
def reach_envelope_actor(envelope, shoulder2world=None, color=colours.ENVELOPE_RGB,
                         opacity: float = 0.15) -> vtkActor:
    """A translucent surface of a :class:`~workbench.core.envelope.ReachEnvelope`.

    ``shoulder2world``: the ``(4, 4)`` shoulder-to-product transform of the arm
    (``ManikinPlacement.shoulder2world(side)``); identity if not given.
    """
    t = np.eye(4) if shoulder2world is None else check_finite(shoulder2world,
                                                                "shoulder2world", (4, 4))
    v = envelope.vertices @ t[:3, :3].T + t[:3, 3]
    poly = polydata_from_arrays(v, envelope.faces)
    normals = vtkPolyDataNormals()
    normals.SetInputData(poly)
    # split where the surface folds in towards the shoulder (the edge of the directions
    # nothing reaches), so that the fold shades as the crease it is
    normals.SplittingOn()
    normals.SetFeatureAngle(50.0)
    normals.ConsistencyOff()
    normals.Update()
    out = vtkPolyData()
    out.ShallowCopy(normals.GetOutput())
    actor = _actor(out, color, opacity, ambient=0.3, diffuse=0.7, specular=0.05)
    actor.GetProperty().BackfaceCullingOn()  # the outer side only: half the clutter
    return actor


def reachable_surface_actor(vertices, faces, inside, color=colours.ENVELOPE_RGB,
                            opacity: float = 0.85) -> vtkActor | None:
    """The faces of a part's mesh within a reach envelope (``inside``: per vertex, all three
    of a face's), drawn over the part in the envelope's colour, a little in front of it
    (coincident-topology offset): what on the product the hand reaches, legible where the
    translucent envelope alone washes the product out. None when no face is within."""
    f = np.asarray(faces)
    keep = np.asarray(inside, dtype=bool)[f].all(axis=1)
    if not keep.any():
        return None
    actor = _actor(polydata_from_arrays(np.asarray(vertices, dtype=float), f[keep]), color,
                   opacity, ambient=0.35, diffuse=0.65)
    mapper = actor.GetMapper()
    mapper.SetRelativeCoincidentTopologyPolygonOffsetParameters(-1.0, -1.0)
    mapper.SetResolveCoincidentTopologyToPolygonOffset()
    return actor


def reach_sphere_actor(centre, radius_m: float, color=colours.ENVELOPE_RGB) -> vtkActor:
    """A light wire sphere of an arm's full reach about its shoulder: what the view shows
    at once while the envelope itself is computed (about a second)."""
    src = vtkSphereSource()
    src.SetCenter(*check_finite(centre, "centre", (3,)))
    src.SetRadius(float(radius_m))
    src.SetThetaResolution(24)
    src.SetPhiResolution(12)
    src.Update()
    actor = _actor(src.GetOutput(), color, 0.5)
    actor.GetProperty().SetRepresentationToWireframe()
    return actor


def clear_caches() -> None:
    """Drop the shapes kept for redrawing postures (capsules, hands, grasp triads).

    They are bounded caches (a few dozen small meshes), kept so that a drag redraws the arm
    at every mouse move without rebuilding them; the render tests' leak check clears them
    before it counts VTK objects, and a long session need never call this.
    """
    for cached in (_capsule_local, _hand_local, _triad_local):
        cached.cache_clear()

