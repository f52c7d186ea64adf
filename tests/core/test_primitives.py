"""Tests of the control primitives and of fitting them to meshes.

Fits are checked against meshes whose true parameters are known (trimesh cylinders and
spheres in awkward poses, sampled whole, as a 90 deg patch, and with noise) and against a
real CAD knob (``tests/data/meshes/heathkit_knob_medium_concentric.stl``, CC BY 4.0), whose
grip radius is measured here independently of the fitting code.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from workbench.core.fitting import (
    FitResult,
    fit_box,
    fit_cylinder,
    fit_plane,
    fit_primitive,
    fit_sphere,
)
from workbench.core.primitives import (
    PRIMITIVE_KINDS,
    ROD_MAX_RADIUS_M,
    Box,
    Cylinder,
    PushPoint,
    Rod,
    Sphere,
    primitive_from_dict,
    suggest_kind,
)

MESHES = Path(__file__).resolve().parents[1] / "data" / "meshes"
KNOB = MESHES / "heathkit_knob_medium_concentric.stl"

AXIS = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
CENTRE = np.array([0.10, -0.20, 0.35])
RADIUS = 0.020
LENGTH = 0.080

AXIS_TOL_DEG = 0.5
RADIUS_TOL_M = 1e-4


def angle_deg(a, b) -> float:
    """Angle between two axes, sign ignored (an axis has none)."""
    c = abs(float(np.dot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return float(np.degrees(np.arccos(min(1.0, c))))


def pose(axis, centre) -> np.ndarray:
    t = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], axis)
    t[:3, 3] = centre
    return t


@pytest.fixture(scope="module")
def cylinder_mesh() -> trimesh.Trimesh:
    # 256 facets: a facet's mid-point lies r (1 - cos(pi/256)) = 1.5 um inside the circle.
    return trimesh.creation.cylinder(radius=RADIUS, height=LENGTH, sections=256,
                                     transform=pose(AXIS, CENTRE))


def side_faces(mesh, sector_deg: float | None = None) -> np.ndarray:
    """Faces of the cylinder's side, optionally only those within a sector of it."""
    side = np.abs(mesh.face_normals @ AXIS) < 1e-6
    if sector_deg is not None:
        t = pose(AXIS, CENTRE)
        local = (mesh.triangles_center - CENTRE) @ t[:3, :3]
        ang = np.degrees(np.arctan2(local[:, 1], local[:, 0]))
        side &= (ang > 10.0) & (ang < 10.0 + sector_deg)
    return np.flatnonzero(side)


def sample(mesh, faces, n, seed):
    patch = mesh.submesh([faces], append=True)
    pts, idx = trimesh.sample.sample_surface(patch, n, seed=seed)
    return np.asarray(pts), np.asarray(patch.face_normals[idx])


# ---------------------------------------------------------------------------------------
# Cylinder fits
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("sector_deg", "noise_m", "with_normals"),
    [
        (None, 0.0, True),
        (None, 0.0, False),
        (None, 1e-4, True),
        (90.0, 0.0, True),
        (90.0, 0.0, False),
        (90.0, 1e-4, True),
        (90.0, 1e-4, False),
    ],
)
def test_fit_cylinder_recovers_axis_and_radius(cylinder_mesh, sector_deg, noise_m,
                                               with_normals):
    pts, nrm = sample(cylinder_mesh, side_faces(cylinder_mesh, sector_deg), 3000, seed=7)
    pts = pts + np.random.default_rng(11).normal(0.0, noise_m, pts.shape)
    cyl, res = fit_cylinder(pts, nrm if with_normals else None)
    assert isinstance(cyl, Cylinder)
    assert angle_deg(cyl.axis, AXIS) < AXIS_TOL_DEG
    assert abs(cyl.radius - RADIUS) < RADIUS_TOL_M
    # The axis passes through the true axis.
    off = cyl.centre - CENTRE
    assert np.linalg.norm(off - (off @ AXIS) * AXIS) < 2e-4
    assert res.n_points == len(pts)
    assert res.rms_m < max(3e-6, 1.5 * noise_m)
    if sector_deg is None:
        assert abs(cyl.length - LENGTH) < 1e-3
        assert np.linalg.norm(cyl.centre - CENTRE) < 1e-3


def test_fit_cylinder_residual_reports_misfit():
    # Points on an ellipse are not on any circular cylinder: the result must say so.
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    z = np.repeat(np.linspace(0.0, 0.05, 10), 40)
    pts = np.column_stack([0.03 * np.cos(t), 0.02 * np.sin(t), z])
    _, res = fit_cylinder(pts)
    assert res.rms_m > 1e-3  # even the best (tilted) circular cylinder misses by over 1 mm
    assert res.max_m > 2.0 * res.rms_m


@pytest.mark.parametrize("sector_deg", [None, 90.0])
def test_fit_primitive_finds_the_cylinder(cylinder_mesh, sector_deg):
    faces = None if sector_deg is None else side_faces(cylinder_mesh, sector_deg)
    prim, res = fit_primitive(cylinder_mesh.vertices, cylinder_mesh.faces, faces)
    assert isinstance(prim, Cylinder)  # 20 mm radius: gripped, not a rod
    assert angle_deg(prim.axis, AXIS) < AXIS_TOL_DEG
    assert abs(prim.radius - RADIUS) < RADIUS_TOL_M
    if sector_deg is None:
        assert abs(prim.length - LENGTH) < 1e-3  # caps give the length
    assert isinstance(res, FitResult) and res.rms_m < 1e-5


def test_fit_primitive_makes_a_thin_cylinder_a_rod():
    mesh = trimesh.creation.cylinder(radius=0.004, height=0.03, sections=128)
    prim, _ = fit_primitive(mesh.vertices, mesh.faces)
    assert isinstance(prim, Rod)
    assert abs(prim.radius - 0.004) < RADIUS_TOL_M
    assert prim.default_grasp_mode == "pad_to_pad"


# ---------------------------------------------------------------------------------------
# Spheres and planes
# ---------------------------------------------------------------------------------------
SPHERE_CENTRE = np.array([0.05, 0.10, -0.02])
SPHERE_RADIUS = 0.025


@pytest.fixture(scope="module")
def sphere_mesh() -> trimesh.Trimesh:
    mesh = trimesh.creation.icosphere(subdivisions=5, radius=SPHERE_RADIUS)
    mesh.apply_translation(SPHERE_CENTRE)
    return mesh


def cap_faces(mesh, half_angle_deg):
    d = np.array([0.0, 0.6, 0.8])
    cos = (mesh.triangles_center - SPHERE_CENTRE) @ d / SPHERE_RADIUS
    return np.flatnonzero(cos > np.cos(np.radians(half_angle_deg)))


@pytest.mark.parametrize(("half_angle_deg", "noise_m"), [(180.0, 0.0), (45.0, 0.0),
                                                          (45.0, 5e-5), (180.0, 1e-4)])
def test_fit_sphere_recovers_centre_and_radius(sphere_mesh, half_angle_deg, noise_m):
    faces = cap_faces(sphere_mesh, half_angle_deg)
    pts, _ = sample(sphere_mesh, faces, 3000, seed=3)
    pts = pts + np.random.default_rng(5).normal(0.0, noise_m, pts.shape)
    sph, res = fit_sphere(pts)
    # Icosphere facets sit up to ~5 um inside the true sphere.
    assert abs(sph.radius - SPHERE_RADIUS) < RADIUS_TOL_M
    assert np.linalg.norm(sph.centre - SPHERE_CENTRE) < RADIUS_TOL_M
    assert res.rms_m < max(1e-5, 1.5 * noise_m)


@pytest.mark.parametrize("half_angle_deg", [180.0, 60.0])
def test_fit_primitive_finds_the_sphere(sphere_mesh, half_angle_deg):
    faces = None if half_angle_deg >= 180 else cap_faces(sphere_mesh, half_angle_deg)
    prim, _ = fit_primitive(sphere_mesh.vertices, sphere_mesh.faces, faces)
    assert isinstance(prim, Sphere)
    assert abs(prim.radius - SPHERE_RADIUS) < RADIUS_TOL_M
    assert np.linalg.norm(prim.centre - SPHERE_CENTRE) < RADIUS_TOL_M


def test_fit_sphere_refuses_coplanar_points():
    pts = np.random.default_rng(0).random((50, 3)) * [1.0, 1.0, 0.0]
    with pytest.raises(ValueError, match=r"points: .*plane"):
        fit_sphere(pts)


@pytest.fixture(scope="module")
def button_mesh():
    """A 20 x 20 x 2 mm button cap in an arbitrary pose."""
    rot = trimesh.transformations.rotation_matrix(0.7, [0.2, 0.9, -0.4])
    rot[:3, 3] = [0.2, 0.0, 0.1]
    mesh = trimesh.creation.box(extents=[0.02, 0.02, 0.002])
    mesh.apply_transform(rot)
    return mesh, rot


def test_plane_patch_gives_a_push_point(button_mesh):
    mesh, rot = button_mesh
    outward = rot[:3, 2]
    top = np.flatnonzero(mesh.face_normals @ outward > 0.99)
    prim, res = fit_primitive(mesh.vertices, mesh.faces, top)
    assert isinstance(prim, PushPoint)
    assert angle_deg(prim.normal, outward) < 0.1
    assert prim.normal @ outward > 0  # outward, not merely parallel
    top_centre = rot[:3, 3] + 0.001 * outward
    assert np.linalg.norm(prim.position - top_centre) < 5e-4
    assert res.rms_m < 1e-9
    # The bottom face's push point faces the other way: the sign comes from the normals.
    bottom = np.flatnonzero(mesh.face_normals @ outward < -0.99)
    prim_b, _ = fit_primitive(mesh.vertices, mesh.faces, bottom)
    assert prim_b.normal @ outward < -0.999


def test_fit_plane_orients_normal_by_the_surface_normals():
    rng = np.random.default_rng(2)
    pts = np.column_stack([rng.random(100), rng.random(100), 0.3 + 1e-6 * rng.random(100)])
    down = np.tile([0.0, 0.0, -1.0], (100, 1))
    prim, res = fit_plane(pts, down)
    assert prim.normal[2] < -0.999999
    assert res.max_m < 1e-6
    assert fit_plane(pts)[0].normal[2] > 0.999999  # no normals: the canonical sign


def test_fit_box_encloses_a_lever(button_mesh):
    rng = np.random.default_rng(4)
    rot = trimesh.transformations.random_rotation_matrix(rng.random(3))
    rot[:3, 3] = [0.0, 0.3, 0.2]
    mesh = trimesh.creation.box(extents=[0.01, 0.03, 0.09])
    mesh.apply_transform(rot)
    box, res = fit_box(mesh.vertices)
    assert np.allclose(np.sort(box.size), [0.01, 0.03, 0.09], atol=1e-6)
    assert np.allclose(box.centre, rot[:3, 3], atol=1e-6)
    assert angle_deg(box.long_axis, rot[:3, 2]) < 0.1
    assert angle_deg(box.thin_axis, rot[:3, 0]) < 0.1
    assert res.max_m < 1e-6
    prim, _ = fit_primitive(mesh.vertices, mesh.faces)
    assert isinstance(prim, Box)


# ---------------------------------------------------------------------------------------
# A real knob
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def knob():
    mesh = trimesh.load(KNOB, force="mesh")
    mesh.apply_scale(1e-3)  # the STL is in millimetres
    return mesh


def test_knob_mesh_is_the_documented_file(knob):
    # Ø28.7 x 14.2 mm (tests/data/meshes/README.md): the skirt sets the diameter.
    assert np.allclose(knob.extents, [0.0287, 0.0287, 0.0142], atol=1e-4)


def grip_surface_radius(mesh) -> float:
    """Area-weighted radius of the knob body's outward side faces about the z axis: measured
    from the mesh alone, without the fitting code."""
    c = mesh.triangles_center
    n = mesh.face_normals
    radial = c[:, :2] - mesh.bounds.mean(axis=0)[:2]
    rho = np.linalg.norm(radial, axis=1)
    outward = np.einsum("ij,ij->i", radial, n[:, :2]) > 0.95 * rho
    body = outward & (np.abs(n[:, 2]) < 0.2) & (c[:, 2] > 0.0025) & (c[:, 2] < 0.014)
    return float(np.average(rho[body], weights=mesh.area_faces[body]))


def test_fit_primitive_on_a_real_knob(knob):
    prim, res = fit_primitive(knob.vertices, knob.faces)
    # The knob is held by its fluted body (Ø about 21 mm), not by the thin skirt at its base:
    # a cylinder of that radius, which the Rod rule (< 12 mm) makes a pinched rod.
    assert prim.kind in ("cylinder", "rod")
    assert angle_deg(prim.axis, [0.0, 0.0, 1.0]) < AXIS_TOL_DEG
    assert np.linalg.norm(prim.centre[:2] - knob.bounds.mean(axis=0)[:2]) < 2e-4
    body = grip_surface_radius(knob)
    assert 0.0100 < body < 0.0108
    assert abs(prim.radius - body) < 3e-4  # within the flutes' depth
    assert abs(prim.length - 0.0142) < 3e-4
    assert res.rms_m < 4e-4 and res.n_points > 500
    forced, _ = fit_primitive(knob.vertices, knob.faces, kind="cylinder")
    assert isinstance(forced, Cylinder)
    assert abs(forced.radius - prim.radius) < 1e-9


def test_fit_of_the_knob_skirt_gives_its_diameter(knob):
    n = knob.face_normals
    c = knob.triangles_center
    skirt = np.flatnonzero((np.abs(n[:, 2]) < 0.1) & (c[:, 2] < 0.0012)
                           & (np.linalg.norm(c[:, :2], axis=1) > 0.014))
    prim, res = fit_primitive(knob.vertices, knob.faces, skirt)
    assert prim.kind == "cylinder"
    assert abs(2.0 * prim.radius - 0.0287) < 2 * RADIUS_TOL_M
    assert angle_deg(prim.axis, [0.0, 0.0, 1.0]) < AXIS_TOL_DEG
    assert res.rms_m < 2e-5


def test_knob_top_face_is_a_push_point(knob):
    n = knob.face_normals
    top = np.flatnonzero((n[:, 2] > 0.99) & (knob.triangles_center[:, 2] > 0.0141))
    prim, _ = fit_primitive(knob.vertices, knob.faces, top)
    assert isinstance(prim, PushPoint)
    assert prim.normal[2] > 0.9999
    assert abs(prim.position[2] - 0.0142) < 1e-6


# ---------------------------------------------------------------------------------------
# Construction, validation, files
# ---------------------------------------------------------------------------------------
def examples():
    return [
        Cylinder([0.1, 0.2, 0.3], [0.0, 0.0, 2.0], 0.015, 0.02),
        Rod([0.0, 0.0, 0.0], [1.0, 1.0, 0.0], 0.004, 0.03),
        Sphere([0.0, 0.4, 0.1], 0.02),
        Box([0.0, 0.1, 0.0], trimesh.transformations.rotation_matrix(0.3, [0, 1, 0])[:3, :3],
            [0.01, 0.02, 0.08]),
        PushPoint([0.0, 0.5, 0.9], [0.0, -3.0, 0.0]),
    ]


def test_axes_are_normalised_and_arrays_read_only():
    cyl = Cylinder([0, 0, 0], [0, 0, 2.0], 0.01, 0.02)
    assert np.allclose(cyl.axis, [0, 0, 1])
    with pytest.raises(ValueError):
        cyl.axis[0] = 1.0  # read-only: a frozen primitive stays frozen
    with pytest.raises(dataclasses.FrozenInstanceError):
        cyl.radius = 0.02


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Cylinder([0, 0, 0], [0, 0, 1], -0.01, 0.02), r"^radius: must be > 0, got -0.01$"),
        (lambda: Cylinder([0, 0, 0], [0, 0, 1], 0.01, 0.0), r"^length: must be > 0"),
        (lambda: Cylinder([0, 0, 0], [0, 0, 0], 0.01, 0.02), r"^axis: must be a non-zero"),
        (lambda: Cylinder([0, float("nan"), 0], [0, 0, 1], 0.01, 0.02), r"^centre\[1\]: .*finite"),
        (lambda: Cylinder([0, 0], [0, 0, 1], 0.01, 0.02), r"^centre: expected 3 numbers"),
        (lambda: Rod([0, 0, 0], [0, 0, 1], "thin", 0.02), r"^radius: must be a number"),
        (lambda: Rod([0, 0, 0], [0, 0, 1], float("inf"), 0.02), r"^radius: must be finite"),
        (lambda: Sphere([0, 0, 0], True), r"^radius: must be a number"),
        (lambda: Box([0, 0, 0], np.diag([1.0, 1.0, -1.0]), [1, 1, 1]), r"^rotation: .*reflection"),
        (lambda: Box([0, 0, 0], np.ones((3, 3)), [1, 1, 1]), r"^rotation: must be orthonormal"),
        (lambda: Box([0, 0, 0], np.eye(3), [0.01, 0.02, -0.01]), r"^size\[2\]: must be > 0"),
        (lambda: PushPoint([0, 0, 0], [0, 0, 0]), r"^normal: must be a non-zero"),
        (lambda: PushPoint("here", [0, 0, 1]), r"^position: expected 3 numbers"),
    ],
)
def test_validation_errors_name_the_field(make, message):
    with pytest.raises(ValueError, match=message):
        make()


@pytest.mark.parametrize("prim", examples(), ids=lambda p: p.kind)
def test_to_dict_round_trips_through_json(prim):
    d = json.loads(json.dumps(prim.to_dict()))
    assert d["kind"] == prim.kind
    back = primitive_from_dict(d)
    assert type(back) is type(prim)
    assert back == prim
    assert hash(back) == hash(prim)


def test_kinds_are_the_documented_strings():
    assert PRIMITIVE_KINDS == ("cylinder", "rod", "sphere", "box", "push_point")
    assert [p.kind for p in examples()] == list(PRIMITIVE_KINDS)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        ({"kind": "cylinder", "centre": [0, 0, 0], "axis": [0, 0, 1], "radius": -0.01,
          "length": 0.02}, r"^primitive\.radius: must be > 0, got -0.01$"),
        ({"kind": "cylinder", "centre": [0, 0, 0], "axis": [0, 0, 1], "radius": 0.01},
         r"^primitive\.length: missing"),
        ({"kind": "sphere", "centre": [0, "a", 0], "radius": 0.01},
         r"^primitive\.centre\[1\]: must be a number"),
        ({"kind": "sphere", "centre": [0, 0, 0], "radius": 0.01, "colour": "red"},
         r"^primitive\.colour: unknown field"),
        ({"kind": "knob", "centre": [0, 0, 0]}, r"^primitive\.kind: must be one of"),
        ({"centre": [0, 0, 0]}, r"^primitive\.kind: must be one of"),
        ({"kind": "box", "centre": [0, 0, 0], "rotation": [[1, 0], [0, 1]], "size": [1, 1, 1]},
         r"^primitive\.rotation: expected a 3x3"),
        ([1, 2, 3], r"^primitive: expected a mapping"),
    ],
)
def test_from_dict_errors_name_the_field_path(data, message):
    with pytest.raises(ValueError, match=message):
        primitive_from_dict(data)


def test_from_dict_path_prefix():
    with pytest.raises(ValueError, match=r"^layout\.parts\[2\]\.primitive\.radius"):
        primitive_from_dict({"kind": "sphere", "centre": [0, 0, 0], "radius": 0},
                            path="layout.parts[2].primitive")


@pytest.mark.parametrize("prim", examples(), ids=lambda p: p.kind)
def test_transformed_moves_rigidly_and_back(prim):
    t = trimesh.transformations.rotation_matrix(1.1, [0.3, -0.2, 0.9], point=[0.1, 0.0, 0.2])
    t[:3, 3] += [0.05, -0.02, 0.3]
    moved = prim.transformed(t)
    assert type(moved) is type(prim)
    back = moved.transformed(np.linalg.inv(t))
    for name, value in prim.to_dict().items():
        if name != "kind":
            assert np.allclose(back.to_dict()[name], value, atol=1e-12), name


def test_transformed_moves_centre_and_turns_axis():
    cyl = Cylinder([0.1, 0.0, 0.0], [1.0, 0.0, 0.0], 0.01, 0.02)
    t = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 0, 1])
    t[:3, 3] = [0.0, 0.0, 0.5]
    moved = cyl.transformed(t)
    assert np.allclose(moved.centre, [0.0, 0.1, 0.5])
    assert np.allclose(moved.axis, [0.0, 1.0, 0.0])
    assert moved.radius == cyl.radius


def test_transformed_refuses_a_scaling_transform():
    with pytest.raises(ValueError, match=r"transform: rotation part must be a proper rotation"):
        Sphere([0, 0, 0], 0.01).transformed(np.diag([1e-3, 1e-3, 1e-3, 1.0]))


def test_suggest_kind_and_default_modes():
    assert suggest_kind(Cylinder([0, 0, 0], [0, 0, 1], 0.008, 0.05)) == "rod"
    assert suggest_kind(Rod([0, 0, 0], [0, 0, 1], 0.02, 0.05)) == "cylinder"
    assert suggest_kind(Cylinder([0, 0, 0], [0, 0, 1], ROD_MAX_RADIUS_M, 0.05)) == "cylinder"
    assert suggest_kind(Sphere([0, 0, 0], 0.001)) == "sphere"
    modes = {p.kind: p.default_grasp_mode for p in examples()}
    assert modes == {"cylinder": "cylindrical", "rod": "pad_to_pad", "sphere": "spherical",
                     "box": "cylindrical", "push_point": "fingertip_push"}
    tab = Box([0, 0, 0], np.eye(3), [0.002, 0.015, 0.02])
    assert tab.default_grasp_mode == "lateral_pinch"
    assert tab.thickness == 0.002


def test_fit_primitive_validates_its_input(cylinder_mesh):
    v, f = cylinder_mesh.vertices, cylinder_mesh.faces
    with pytest.raises(ValueError, match=r"^kind: must be one of"):
        fit_primitive(v, f, kind="knob")
    with pytest.raises(ValueError, match=r"^face_ids: face indices must be in"):
        fit_primitive(v, f, [len(f)])
    with pytest.raises(ValueError, match=r"^face_ids: expected a non-empty"):
        fit_primitive(v, f, [])
    with pytest.raises(ValueError, match=r"^faces: vertex indices"):
        fit_primitive(v[:3], f)
    with pytest.raises(ValueError, match=r"^vertices: expected shape"):
        fit_primitive(v[:, :2], f)
    with pytest.raises(ValueError, match=r"^points: need at least"):
        fit_cylinder(np.zeros((3, 3)))
    with pytest.raises(ValueError, match=r"^normals: expected 10 normals"):
        fit_cylinder(np.random.default_rng(0).random((10, 3)), np.ones((9, 3)))
