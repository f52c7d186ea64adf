"""Actors from plain arrays: geometry where it belongs, closed surfaces, real pixels."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from helpers import is_arm_blue, near
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkFiltersCore import vtkFeatureEdges, vtkTriangleFilter

from workbench.core import grasps
from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere
from workbench.render import actors, colours
from workbench.render.snapshot import OffscreenRenderer


def _poly(actor):
    return actor.GetMapper().GetInput()


def _bounds(actor) -> np.ndarray:
    return np.reshape(actor.GetBounds(), (3, 2)).T


def _open_edges(poly) -> int:
    tri = vtkTriangleFilter()
    tri.SetInputData(poly)
    fe = vtkFeatureEdges()
    fe.SetInputConnection(tri.GetOutputPort())
    fe.BoundaryEdgesOn()
    fe.NonManifoldEdgesOn()
    fe.FeatureEdgesOff()
    fe.ManifoldEdgesOff()
    fe.Update()
    return fe.GetOutput().GetNumberOfCells()


def _as_trimesh(poly) -> trimesh.Trimesh:
    v = vtk_to_numpy(poly.GetPoints().GetData())
    f = vtk_to_numpy(poly.GetPolys().GetConnectivityArray()).reshape(-1, 3)
    return trimesh.Trimesh(v, f, process=True)


def test_polydata_from_arrays_copies_and_counts():
    box = trimesh.creation.box(extents=(0.1, 0.2, 0.3))
    v = np.array(box.vertices)
    poly = actors.polydata_from_arrays(v, box.faces)
    v[:] = 0.0  # the polydata holds its own copy
    assert poly.GetNumberOfPoints() == len(box.vertices)
    assert poly.GetNumberOfCells() == len(box.faces)
    assert np.allclose(np.reshape(poly.GetBounds(), (3, 2))[:, 1], [0.05, 0.1, 0.15])


@pytest.mark.parametrize(("vertices", "faces", "match"), [
    (np.zeros((3, 2)), [[0, 1, 2]], "vertices"),
    (np.zeros((3, 3)), [[0, 1, 3]], "faces"),
    (np.zeros((3, 3)), [[0, 1]], "faces"),
])
def test_polydata_from_arrays_refuses_bad_shapes(vertices, faces, match):
    with pytest.raises(ValueError, match=match):
        actors.polydata_from_arrays(vertices, faces)


def test_mesh_actor_keeps_geometry_and_colour():
    box = trimesh.creation.box(extents=(1.0, 0.05, 0.8))
    box.apply_translation((0.0, 0.5, 1.2))
    a = actors.mesh_actor(box.vertices, box.faces)
    assert np.allclose(_bounds(a), box.bounds)
    assert np.allclose(a.GetProperty().GetColor(), colours.PART_RGB)
    # split normals: the flat faces of a box shade flat
    assert _poly(a).GetPointData().GetNormals() is not None


def test_capsule_is_closed_outward_and_spans_its_ends():
    p0, p1 = np.array([0.1, 0.0, 1.4]), np.array([0.2, 0.3, 1.1])
    a = actors.capsule_actor(p0, p1, 0.04)
    poly = _poly(a)
    assert _open_edges(poly) == 0
    mesh = _as_trimesh(poly)
    assert mesh.is_watertight and mesh.volume > 0  # outward winding
    # volume of a capsule: cylinder + sphere (faceted, so a little less)
    length = np.linalg.norm(p1 - p0)
    exact = np.pi * 0.04 ** 2 * length + 4 / 3 * np.pi * 0.04 ** 3
    assert 0.93 * exact < mesh.volume < exact
    b = _bounds(a)
    assert np.all(b[0] <= np.minimum(p0, p1) - 0.039) and np.all(b[1] >= np.maximum(p0, p1)
                                                                 + 0.039)


def test_tapered_capsule_and_zero_length():
    a = actors.capsule_actor([0, 0, 0], [0, 0, 0.3], (0.04, 0.02))
    b = _bounds(a)
    assert np.isclose(b[0, 2], -0.04, atol=1e-3) and np.isclose(b[1, 2], 0.32, atol=1e-3)
    dot = actors.capsule_actor([0, 0, 0], [0, 0, 0], 0.01)  # a sphere, not a crash
    assert _open_edges(_poly(dot)) == 0
    with pytest.raises(ValueError, match="radius"):
        actors.capsule_actor([0, 0, 0], [0, 0, 1], -0.01)


@pytest.mark.parametrize("primitive", [
    Cylinder((0.1, 0.4, 1.2), (0.0, -1.0, 0.0), 0.02, 0.03),
    Rod((0.1, 0.4, 1.2), (1.0, 0.0, 0.0), 0.006, 0.1),
    Sphere((0.1, 0.4, 1.2), 0.025),
    Box((0.1, 0.4, 1.2), np.eye(3), (0.02, 0.06, 0.1)),
])
def test_primitive_actor_covers_the_primitive(primitive):
    a = actors.primitive_actor(primitive)
    b = _bounds(a)
    centre = np.asarray(primitive.centre)
    assert np.allclose(0.5 * (b[0] + b[1]), centre, atol=1e-3)
    if isinstance(primitive, Cylinder | Rod):
        axis = np.abs(np.asarray(primitive.axis))
        half = axis * primitive.length / 2 + (1 - axis) * primitive.radius
        assert np.allclose(b[1] - centre, half, atol=2e-3)
    elif isinstance(primitive, Sphere):
        assert np.allclose(b[1] - centre, primitive.radius, atol=2e-3)
    else:
        assert np.allclose(b[1] - centre, np.asarray(primitive.size) / 2, atol=2e-3)


def test_push_point_arrow_points_into_the_surface():
    p = PushPoint((0.0, 0.45, 1.0), (0.0, -1.0, 0.0))
    b = _bounds(actors.primitive_actor(p))
    # the arrow stands out of the surface along the normal (-y) and ends at the contact
    assert b[0, 1] == pytest.approx(0.45 - actors.PUSH_ARROW_M, abs=2e-3)
    assert b[1, 1] == pytest.approx(0.45, abs=2e-3)


def test_primitive_actor_refuses_other_things():
    with pytest.raises(ValueError, match="primitive"):
        actors.primitive_actor("knob")


def _arm():
    shoulder = np.array([0.18, 0.0, 1.43])
    elbow = np.array([0.25, 0.10, 1.12])
    wrist = np.array([0.22, 0.36, 1.15])
    grasp = np.eye(4)
    grasp[:3, 3] = wrist + np.array([0.0, 0.08, 0.0])
    return shoulder, elbow, wrist, grasp


def test_arm_actors_segments_span_the_joints():
    s, e, w, g = _arm()
    parts = actors.arm_actors(e, w, g, s)
    assert set(parts) == {"upper_arm", "forearm", "hand", "grasp_triad"}
    for name, (a, b) in (("upper_arm", (s, e)), ("forearm", (e, w))):
        bb = _bounds(parts[name])
        assert np.all(bb[0] <= np.minimum(a, b)) and np.all(bb[1] >= np.maximum(a, b)), name
    # the hand reaches from the wrist towards the grasp point
    hb = _bounds(parts["hand"])
    assert np.all(hb[0] <= w + 0.03) and hb[1, 1] > w[1] + 0.05
    assert "grasp_triad" not in actors.arm_actors(e, w, g, s, triad_length_m=0)
    with pytest.raises(ValueError, match="side"):
        actors.arm_actors(e, w, g, s, side="middle")


def test_every_grasp_mode_draws_its_own_hand():
    """Each grasp mode the core knows shapes the drawn hand (the core's FINGER_FLEXION_DEG),
    none falls back to the relaxed hand drawn without a mode."""
    assert set(grasps.FINGER_FLEXION_DEG) == set(grasps.GRASP_MODES)
    s, e, w, g = _arm()

    def hand(mode):
        return _bounds(actors.arm_actors(e, w, g, s, grasp_mode=mode)["hand"])

    relaxed = hand(None)
    for mode in grasps.GRASP_MODES:
        assert not np.allclose(hand(mode), relaxed, rtol=0.0, atol=1e-4), mode


def test_arm_renders_where_it_is():
    """The arm's segments project onto arm-blue pixels (the renderer's own projection)."""
    s, e, w, g = _arm()
    parts = actors.arm_actors(e, w, g, s)
    with OffscreenRenderer((640, 480)) as off:
        for a in parts.values():
            off.renderer.AddActor(a)
        cam = off.renderer.GetActiveCamera()
        cam.SetFocalPoint(*(0.5 * (s + w)))
        cam.SetPosition(*(0.5 * (s + w) + [1.5, -0.6, 0.4]))
        cam.SetViewUp(0, 0, 1)
        off.renderer.ResetCamera()
        rgb = off.image()
        for p in (0.5 * (s + e), 0.5 * (e + w)):
            col, row = off.world_to_pixel(p)
            assert 0 <= col < 640 and 0 <= row < 480
            assert any(is_arm_blue(px) for px in near(rgb, col, row, 2)), (p, near(rgb, col,
                                                                                  row, 0))
        # and the background far from the arm is not blue
        assert not is_arm_blue(rgb[5, 5])


def test_point_marker_is_the_status_colour():
    m = actors.point_marker((0, 0, 1), colours.SEVERITY_RGB["problem"], 0.01, stem_from=(0, 0,
                                                                                         0.95))
    assert np.allclose(m.GetProperty().GetColor(), colours.SEVERITY_RGB["problem"])
    b = _bounds(m)
    assert b[0, 2] <= 0.95 + 1e-3 and b[1, 2] == pytest.approx(1.01, abs=1e-3)


def test_status_colours_are_distinct_and_documented():
    rgb = np.array([colours.SEVERITY_RGB[s] for s in colours.SEVERITY_ORDER])
    # pairwise far apart in RGB and in lightness (greyscale print, colour-vision deficiency)
    for i in range(3):
        for j in range(i + 1, 3):
            assert np.linalg.norm(rgb[i] - rgb[j]) > 0.5
    luma = rgb @ [0.299, 0.587, 0.114]
    assert min(abs(luma[i] - luma[j]) for i in range(3) for j in range(i + 1, 3)) > 0.12
    assert colours.worst_status(["ok", None, "problem", "warning"]) == "problem"
    assert colours.worst_status([]) is None
    assert colours.status_rgb("nonsense") == colours.UNKNOWN_RGB
