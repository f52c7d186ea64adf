"""Fits that do not mislead (issue 14): what a designer relies on when tagging a control.

- a cylinder, rod or sphere forced on a flat patch is refused, saying why and what to choose;
- a box on a single face takes the part's thickness behind it, never 0;
- a rounded rim (a band of a torus) is not taken for a sphere;
- a fitted axis points out of the part, towards the person, whichever way the input runs;
- a real bar handle is no sphere.

Expected values are hand calculations on synthetic meshes (a box of known size, a torus of
known radii, a knob on a panel in known poses) or the documented dimensions of the
third-party meshes in ``tests/data/meshes`` (README: Heathkit handle 109.2 x 27.1 x 27.7 mm,
Heathkit knob Ø28.7 x 14.2 mm).
"""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
import trimesh

from workbench.core.fitting import (
    FIT_UNCERTAIN_DEVIATION_DEG,
    SPHERE_MAX_DEVIATION_DEG,
    DegenerateFit,
    fit_box,
    fit_cylinder,
    fit_primitive,
    fit_sphere,
)
from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere

MESHES = Path(__file__).resolve().parents[1] / "data" / "meshes"


def angle_deg(a, b) -> float:
    """Angle between two directions, sign kept (0 = same way, 180 = opposite)."""
    c = float(np.dot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def subdivided_box(extents) -> trimesh.Trimesh:
    """A box with faces small enough for rays and samples to land on many of them."""
    box = trimesh.creation.box(extents=extents)
    v, f = trimesh.remesh.subdivide_to_size(box.vertices, box.faces, max_edge=0.004)
    return trimesh.Trimesh(v, f)


def faces_facing(mesh, direction, cos=0.99) -> np.ndarray:
    return np.flatnonzero(mesh.face_normals @ np.asarray(direction, float) > cos)


# ---------------------------------------------------------------------------------------
# 1. A cylinder or a sphere on a flat patch is refused
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def slab() -> trimesh.Trimesh:
    """A 50 x 30 x 8 mm slab: its top face is a flat 50 x 30 mm patch, 8 mm thick behind."""
    return subdivided_box([0.05, 0.03, 0.008])


@pytest.mark.parametrize("kind", ["cylinder", "rod", "sphere"])
def test_a_curved_kind_on_a_flat_face_is_refused_with_the_reason(slab, kind):
    top = faces_facing(slab, [0, 0, 1])
    with pytest.raises(DegenerateFit) as caught:
        fit_primitive(slab.vertices, slab.faces, top, kind=kind)
    err = caught.value
    assert isinstance(err, ValueError)  # what the tag dialog already shows
    assert err.kind == kind
    assert set(err.alternatives) == {"box", "push_point"}
    text = str(err)
    assert "flat" in text and kind in text and "box or a push point" in text
    assert "50.0 mm" in text  # in millimetres: the face is 50 mm long
    again = pickle.loads(pickle.dumps(err))  # it can come back from a worker process
    assert (str(again), again.kind, again.alternatives) == (text, kind, err.alternatives)


def test_a_nearly_flat_patch_is_refused_too():
    # A 60 x 60 mm patch of a 5 m radius cylinder bows by 60^2 / (8 * 5000) = 0.09 mm: flat to
    # the eye, and any radius from 5 m up fits it as well as 5 m.
    u, z = np.meshgrid(np.linspace(-0.03, 0.03, 40), np.linspace(-0.03, 0.03, 40))
    r = 5.0
    pts = np.column_stack([r * np.sin(u.ravel() / r), r * np.cos(u.ravel() / r) - r, z.ravel()])
    with pytest.raises(DegenerateFit, match="flat"):
        fit_cylinder(pts)
    with pytest.raises(DegenerateFit, match="flat"):
        fit_sphere(pts)


def test_the_flat_face_is_still_a_push_point_and_a_box(slab):
    top = faces_facing(slab, [0, 0, 1])
    prim, res = fit_primitive(slab.vertices, slab.faces, top)
    assert isinstance(prim, PushPoint)
    assert angle_deg(prim.normal, [0, 0, 1]) < 1e-6  # outward, not merely parallel
    assert res.warning == ""
    prim, _ = fit_primitive(slab.vertices, slab.faces, top, kind="push_point")
    assert isinstance(prim, PushPoint)


# ---------------------------------------------------------------------------------------
# 2. A box on a face has the part's thickness, never 0
# ---------------------------------------------------------------------------------------
def test_a_box_on_a_face_takes_the_thickness_behind_it(slab):
    top = faces_facing(slab, [0, 0, 1])
    box, res = fit_primitive(slab.vertices, slab.faces, top, kind="box")
    assert isinstance(box, Box)
    # the slab itself: 50 x 30 mm from the face, 8 mm from the slab behind it
    np.testing.assert_allclose(np.sort(box.size), [0.008, 0.03, 0.05], atol=1e-6)
    np.testing.assert_allclose(box.centre, [0.0, 0.0, 0.0], atol=1e-6)
    assert angle_deg(box.thin_axis, [0, 0, 1]) < 1e-6 or angle_deg(box.thin_axis,
                                                                     [0, 0, -1]) < 1e-6
    assert res.rms_m < 1e-9  # the face lies on the box's top
    assert "8.0 mm" in res.note and "behind" in res.note
    # a side face (50 x 8 mm) gets the 30 mm behind it
    side = faces_facing(slab, [0, 1, 0])
    box, _ = fit_primitive(slab.vertices, slab.faces, side, kind="box")
    np.testing.assert_allclose(np.sort(box.size), [0.008, 0.03, 0.05], atol=1e-6)


def test_a_box_on_a_face_of_a_turned_tab():
    # A 2 mm tab, 20 x 12 mm, in an arbitrary pose; its front face is picked.
    rot = trimesh.transformations.rotation_matrix(0.9, [0.3, -0.7, 0.2])
    rot[:3, 3] = [0.1, -0.2, 0.9]
    tab = subdivided_box([0.02, 0.012, 0.002])
    tab.apply_transform(rot)
    front = faces_facing(tab, rot[:3, 2])
    box, _ = fit_primitive(tab.vertices, tab.faces, front, kind="box")
    np.testing.assert_allclose(np.sort(box.size), [0.002, 0.012, 0.02], atol=1e-6)
    np.testing.assert_allclose(box.centre, rot[:3, 3], atol=1e-6)
    assert box.thickness == pytest.approx(0.002, abs=1e-6)


def test_a_box_on_a_face_with_nothing_behind_is_refused(slab):
    top = faces_facing(slab, [0, 0, 1])
    sheet = slab.submesh([top], append=True)  # an open surface: the face alone
    with pytest.raises(DegenerateFit, match="nothing of the part behind it") as caught:
        fit_primitive(sheet.vertices, sheet.faces, kind="box")
    assert caught.value.kind == "box" and caught.value.alternatives == ("push_point",)
    pts = np.random.default_rng(0).random((50, 3)) * [0.05, 0.03, 0.0]
    with pytest.raises(DegenerateFit, match="plane"):
        fit_box(pts)  # the low-level fit refuses a box of no thickness too


# ---------------------------------------------------------------------------------------
# 3. A rounded rim is no sphere
# ---------------------------------------------------------------------------------------
RING_R = 0.030  # a gear wheel's or thumbwheel's rim: ring radius 30 mm...
TUBE_R = 0.004  # ...rounded with a 4 mm radius


@pytest.fixture(scope="module")
def wheel_rim() -> trimesh.Trimesh:
    return trimesh.creation.torus(major_radius=RING_R, minor_radius=TUBE_R,
                                  major_sections=96, minor_sections=48)


def rim_band(mesh, half_height_deg, arc_deg=360.0) -> np.ndarray:
    """The outer band of the torus within +-half_height_deg of its equator, over an arc."""
    c = mesh.triangles_center
    rho = np.linalg.norm(c[:, :2], axis=1)
    height = np.degrees(np.arctan2(c[:, 2], rho - RING_R))
    around = np.degrees(np.arctan2(c[:, 1], c[:, 0]))
    return np.flatnonzero((np.abs(height) < half_height_deg) & (np.abs(around) < arc_deg / 2))


@pytest.mark.parametrize("half_height_deg", [15.0, 30.0, 45.0, 90.0])
@pytest.mark.parametrize("arc_deg", [360.0, 90.0])
def test_a_rounded_rim_is_a_cylinder_about_its_axis_not_a_sphere(wheel_rim, half_height_deg,
                                                                    arc_deg):
    band = rim_band(wheel_rim, half_height_deg, arc_deg)
    prim, res = fit_primitive(wheel_rim.vertices, wheel_rim.faces, band)
    assert not isinstance(prim, Sphere)
    assert isinstance(prim, Cylinder)
    assert min(angle_deg(prim.axis, [0, 0, 1]), angle_deg(prim.axis, [0, 0, -1])) < 5.0
    # The side points (normals within 25 deg of the equator) lie between R + r cos 25 deg
    # = 33.6 mm and R + r = 34 mm from the axis.
    assert RING_R + TUBE_R * np.cos(np.radians(25.0)) - 2e-4 < prim.radius < RING_R + TUBE_R
    # and the fit says it is uncertain: the band is neither
    assert res.warning.startswith("uncertain")


def test_a_forced_sphere_on_a_rim_says_it_is_no_sphere(wheel_rim):
    band = rim_band(wheel_rim, 30.0)
    prim, res = fit_primitive(wheel_rim.vertices, wheel_rim.faces, band, kind="sphere")
    assert isinstance(prim, Sphere)  # asked for, so given...
    assert "not a sphere" in res.warning and "cylinder" in res.warning  # ...with the reason


@pytest.mark.parametrize(("mesh", "half_angle_deg"), [
    (trimesh.creation.icosphere(subdivisions=4, radius=0.025), 180.0),
    (trimesh.creation.icosphere(subdivisions=4, radius=0.025), 60.0),
    (trimesh.creation.uv_sphere(radius=0.025, count=[12, 12]), 60.0),  # 30 deg facets
])
def test_a_real_sphere_is_still_a_sphere(mesh, half_angle_deg):
    cap = np.flatnonzero(mesh.triangles_center[:, 2] / 0.025
                         > np.cos(np.radians(half_angle_deg)))
    prim, res = fit_primitive(mesh.vertices, mesh.faces, cap)
    assert isinstance(prim, Sphere)
    assert prim.radius == pytest.approx(0.025, abs=5e-4)
    assert res.warning == ""


def test_thresholds_are_the_documented_ones():
    assert SPHERE_MAX_DEVIATION_DEG == 6.0 and FIT_UNCERTAIN_DEVIATION_DEG == 10.0


# ---------------------------------------------------------------------------------------
# 4. Axes point away from the part, towards the person
# ---------------------------------------------------------------------------------------
KNOB_R, KNOB_L = 0.020, 0.025


def knob_on_panel() -> tuple[trimesh.Trimesh, np.ndarray]:
    """One part: a 300 x 10 x 200 mm panel, front face y = 0 facing -y, and a Ø40 x 25 mm knob
    standing out of it off-centre; returns the mesh and the knob's side faces."""
    panel = trimesh.creation.box(extents=[0.3, 0.01, 0.2])
    panel.apply_translation([0.0, 0.005, 0.0])
    knob = trimesh.creation.cylinder(radius=KNOB_R, height=KNOB_L, sections=48)
    pose = trimesh.geometry.align_vectors([0, 0, 1], [0, -1, 0])
    pose[:3, 3] = [0.08, -KNOB_L / 2, 0.05]
    knob.apply_transform(pose)
    part = trimesh.util.concatenate([panel, knob])
    is_knob = np.arange(len(part.faces)) >= len(panel.faces)
    side = np.flatnonzero(is_knob & (np.abs(part.face_normals[:, 1]) < 0.1))
    return part, side


POSES = [(0.0, [0, 0, 1]), (180.0, [0, 0, 1]), (90.0, [1, 0, 0]), (-90.0, [1, 0, 0]),
         (37.0, [0.3, 0.5, 0.8])]


@pytest.mark.parametrize(("turn_deg", "about"), POSES)
@pytest.mark.parametrize("reversed_winding", [False, True])
@pytest.mark.parametrize("kind", [None, "cylinder", "rod"])
def test_a_knob_on_a_panel_points_out_of_the_panel(turn_deg, about, reversed_winding, kind):
    part, side = knob_on_panel()
    pose = trimesh.transformations.rotation_matrix(np.radians(turn_deg), about)
    part.apply_transform(pose)
    out = pose[:3, :3] @ [0.0, -1.0, 0.0]  # out of the panel's front, wherever it faces
    faces = part.faces[:, ::-1] if reversed_winding else part.faces  # an inside-out export
    prim, res = fit_primitive(part.vertices, faces, side, kind=kind)
    assert isinstance(prim, Rod if kind == "rod" else Cylinder)
    assert angle_deg(prim.axis, out) < 0.5
    assert prim.radius == pytest.approx(KNOB_R, abs=3e-4)
    assert "away from the part's body" in res.note


@pytest.mark.parametrize("reversed_winding", [False, True])
def test_a_push_point_on_the_panel_points_out_of_its_face(reversed_winding):
    part, _ = knob_on_panel()
    front = np.flatnonzero((part.face_normals[:, 1] < -0.99)
                           & (np.abs(part.triangles_center[:, 1]) < 1e-9))
    faces = part.faces[:, ::-1] if reversed_winding else part.faces
    prim, res = fit_primitive(part.vertices, faces, front)
    assert isinstance(prim, PushPoint)
    assert angle_deg(prim.normal, [0, -1, 0]) < 1e-6
    assert "face normals" in res.note


@pytest.mark.parametrize("upside_down", [False, True])
def test_a_knob_of_its_own_points_towards_the_person(upside_down):
    # A knob that is its own part says nothing of which end is its front: the person does.
    knob = trimesh.creation.cylinder(radius=KNOB_R, height=KNOB_L, sections=64)
    if upside_down:  # the same knob with its ends swapped: the input runs the other way
        knob.apply_transform(trimesh.transformations.rotation_matrix(np.pi, [1, 0, 0]))
    knob.apply_transform(trimesh.geometry.align_vectors([0, 0, 1], [0, -1, 0]))
    knob.apply_translation([0.1, 0.0, 1.1])
    person = np.array([0.1, -0.45, 1.4])  # in front of it and above, as a manikin's shoulders
    prim, res = fit_primitive(knob.vertices, knob.faces, person_at_m=person)
    assert angle_deg(prim.axis, [0, -1, 0]) < 0.5
    assert "towards the person" in res.note
    # without a position, the product frame's person (towards -y) gives the same
    prim2, _ = fit_primitive(knob.vertices, knob.faces)
    assert angle_deg(prim2.axis, [0, -1, 0]) < 0.5
    # a knob on top of a desk points up at a person above it
    upright = knob.copy()
    upright.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0],
                                                                    point=[0.1, 0.0, 1.1]))
    prim3, _ = fit_primitive(upright.vertices, upright.faces, person_at_m=[0.1, -0.3, 1.6])
    assert angle_deg(prim3.axis, [0, 0, 1]) < 0.5


def test_person_at_m_is_checked():
    knob = trimesh.creation.cylinder(radius=KNOB_R, height=KNOB_L, sections=32)
    for bad in ([0.0, np.nan, 1.0], [1.0, 2.0], "here"):
        with pytest.raises(ValueError, match="person_at_m"):
            fit_primitive(knob.vertices, knob.faces, person_at_m=bad)


# ---------------------------------------------------------------------------------------
# 5. Real third-party parts
# ---------------------------------------------------------------------------------------
def load_mm(name: str) -> trimesh.Trimesh:
    mesh = trimesh.load(MESHES / name, force="mesh")
    mesh.apply_scale(1e-3)  # the STLs are in millimetres
    return mesh


@pytest.fixture(scope="module")
def handle() -> trimesh.Trimesh:
    return load_mm("heathkit_handle.stl")


def test_handle_mesh_is_the_documented_file(handle):
    # 109.2 x 27.1 x 27.7 mm, a bar along x on two legs (tests/data/meshes/README.md)
    np.testing.assert_allclose(handle.extents, [0.1092, 0.0271, 0.0277], atol=1e-4)
    assert handle.is_watertight and len(handle.faces) == 1012


def test_a_bar_handle_is_no_sphere(handle):
    # The old automatic choice called it a sphere of 72 mm, larger than the handle is wide.
    prim, res = fit_primitive(handle.vertices, handle.faces)
    assert not isinstance(prim, Sphere)
    assert isinstance(prim, Cylinder | Box)
    long_axis = prim.axis if isinstance(prim, Cylinder) else prim.long_axis
    assert min(angle_deg(long_axis, [1, 0, 0]), angle_deg(long_axis, [-1, 0, 0])) < 5.0
    assert "sphere" in res.warning  # the sphere it passed over is named: check the fit
    forced, forced_res = fit_primitive(handle.vertices, handle.faces, kind="sphere")
    assert isinstance(forced, Sphere) and "not a sphere" in forced_res.warning


def test_a_real_knob_whole_fits_cleanly():
    knob = load_mm("heathkit_knob_medium_concentric.stl")  # Ø28.7 x 14.2 mm, axis z
    prim, res = fit_primitive(knob.vertices, knob.faces, person_at_m=[0.0, -0.3, 0.4])
    assert prim.kind == "rod" and res.warning == ""
    assert angle_deg(prim.axis, [0, 0, 1]) < 0.5  # towards the person above it
    assert prim.length == pytest.approx(0.0142, abs=3e-4)
    knob.apply_transform(trimesh.transformations.rotation_matrix(np.pi, [1, 0, 0]))
    flipped, _ = fit_primitive(knob.vertices, knob.faces, person_at_m=[0.0, -0.3, 0.4])
    assert angle_deg(flipped.axis, [0, 0, 1]) < 0.5  # the same person, the same side
    assert flipped.radius == pytest.approx(prim.radius, abs=1e-5)


def test_a_knurled_knob_is_a_rod_within_its_knurl():
    knob = load_mm("g1000_inner_knob_std.stl")  # Ø11.9 x 19 mm, fine knurling, axis z
    prim, res = fit_primitive(knob.vertices, knob.faces)
    assert isinstance(prim, Rod) and res.warning == ""
    assert min(angle_deg(prim.axis, [0, 0, 1]), angle_deg(prim.axis, [0, 0, -1])) < 0.5
    assert 0.0050 < prim.radius <= 11.9e-3 / 2  # inside the knurl's tips
    assert prim.length == pytest.approx(0.019, abs=3e-4)
