"""Picking a part or a smooth patch of it, on real trimesh meshes, and fitting the patch."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from workbench.core import patches
from workbench.core.fitting import fit_primitive
from workbench.core.patches import (
    CONTROL_MAX_DIAGONAL_M,
    PICK_SCOPES,
    default_scope,
    face_adjacency,
    grow_patch,
    pick_faces,
)
from workbench.core.primitives import Cylinder

RADIUS_M = 0.02
HEIGHT_M = 0.025
AXIS = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])


@pytest.fixture
def knob() -> trimesh.Trimesh:
    """A knob: a 40 mm cylinder, 25 mm long, 48 facets, tilted and moved off the origin."""
    m = trimesh.creation.cylinder(radius=RADIUS_M, height=HEIGHT_M, sections=48)
    r = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], AXIS)
    r[:3, 3] = (0.1, 0.4, 1.2)
    m.apply_transform(r)
    return m


def _area(mesh, faces) -> float:
    v = mesh.vertices[mesh.faces[faces]]
    return float(0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]),
                                      axis=1).sum())


def _side_and_caps(mesh):
    along = mesh.face_normals @ AXIS
    return (np.flatnonzero(np.abs(along) < 0.1), np.flatnonzero(along > 0.9),
            np.flatnonzero(along < -0.9))


def test_adjacency_pairs_share_an_edge(knob):
    pairs = face_adjacency(knob.faces)
    assert pairs.shape[1] == 2 and len(pairs) == 3 * len(knob.faces) // 2  # closed mesh
    for a, b in pairs[:20]:
        assert len(set(knob.faces[a]) & set(knob.faces[b])) == 2


def test_side_face_grows_over_the_side_only(knob):
    side, top, bottom = _side_and_caps(knob)
    # The side is the 48-sided prism's mantle, whatever triangles trimesh cut it into.
    mantle = 48 * 2 * RADIUS_M * np.sin(np.pi / 48) * HEIGHT_M
    assert _area(knob, side) == pytest.approx(mantle, rel=1e-9)
    assert len(top) and len(bottom)
    got = grow_patch(knob.vertices, knob.faces, int(side[7]))
    np.testing.assert_array_equal(got, side)
    assert got.dtype.kind == "i" and np.all(np.diff(got) > 0)


def test_cap_face_grows_over_its_cap_only(knob):
    _, top, bottom = _side_and_caps(knob)
    np.testing.assert_array_equal(grow_patch(knob.vertices, knob.faces, int(top[3])), top)
    np.testing.assert_array_equal(grow_patch(knob.vertices, knob.faces, int(bottom[0])),
                                  bottom)


def test_a_looser_bend_takes_the_whole_knob(knob):
    got = grow_patch(knob.vertices, knob.faces, 0, max_bend_deg=95.0)
    np.testing.assert_array_equal(got, np.arange(len(knob.faces)))


def test_box_faces_are_their_own_patches():
    extents = np.array([0.3, 0.2, 0.1])
    box = trimesh.creation.box(extents=extents)
    for seed in range(len(box.faces)):
        got = grow_patch(box.vertices, box.faces, seed)
        n = box.face_normals[got]
        assert np.allclose(n, n[0])
        # exactly the seed's side: its rectangle's area, whatever its triangulation
        side = np.flatnonzero(np.abs(n[0]) > 0.5)[0]
        assert _area(box, got) == pytest.approx(np.prod(np.delete(extents, side)), rel=1e-9)


def test_radius_limits_the_patch():
    plate = trimesh.creation.box(extents=(1.0, 1.0, 0.01))
    plate = trimesh.remesh.subdivide_to_size(plate.vertices, plate.faces, max_edge=0.05)
    vertices, faces = plate[0], plate[1]
    normals = patches.face_normals(vertices, faces)
    top = np.flatnonzero(normals[:, 2] > 0.9)
    centroids = vertices[faces].mean(axis=1)
    seed = int(top[np.argmin(np.linalg.norm(centroids[top, :2], axis=1))])
    whole = grow_patch(vertices, faces, seed)
    np.testing.assert_array_equal(whole, top)
    near = grow_patch(vertices, faces, seed, max_radius_m=0.15)
    assert 0 < len(near) < len(whole) and set(near) <= set(whole)
    assert np.all(np.linalg.norm(centroids[near] - centroids[seed], axis=1) <= 0.15)
    # every top face within 0.1 m is reached (connected through faces within the radius)
    inner = top[np.linalg.norm(centroids[top] - centroids[seed], axis=1) <= 0.1]
    assert set(inner) <= set(near)


def test_bad_inputs_name_the_argument(knob):
    v, f = knob.vertices, knob.faces
    cases = [
        ((v, f, len(f)), "seed_face"),
        ((v, f, -1), "seed_face"),
        ((v, f, 1.5), "seed_face"),
        ((v[:, :2], f, 0), "vertices"),
        ((v, f[:, :2], 0), "faces"),
        ((v, f + len(v), 0), "faces"),
        ((v, f.astype(float), 0), "faces"),
        ((np.full_like(v, np.nan), f, 0), "vertices"),
    ]
    for args, name in cases:
        with pytest.raises(ValueError, match=name):
            grow_patch(*args)
    for bend in (0.0, -5.0, 200.0, "x"):
        with pytest.raises(ValueError, match="max_bend_deg"):
            grow_patch(v, f, 0, max_bend_deg=bend)
    with pytest.raises(ValueError, match="max_radius_m"):
        grow_patch(v, f, 0, max_radius_m=0.0)
    with pytest.raises(ValueError, match="scope"):
        pick_faces(v, f, 0, "body")
    with pytest.raises(ValueError, match="seed_face"):
        pick_faces(v, f, len(f), "part")
    with pytest.raises(ValueError, match="vertices"):
        default_scope(np.zeros((0, 3)))


def test_pick_scopes(knob):
    assert PICK_SCOPES == ("part", "patch")
    side, _, _ = _side_and_caps(knob)
    np.testing.assert_array_equal(pick_faces(knob.vertices, knob.faces, int(side[0]), "part"),
                                  np.arange(len(knob.faces)))
    np.testing.assert_array_equal(pick_faces(knob.vertices, knob.faces, int(side[0]),
                                             "patch"), side)


def test_default_scope_by_size(knob):
    assert CONTROL_MAX_DIAGONAL_M == 0.25
    assert default_scope(knob.vertices) == "part"
    cabinet = trimesh.creation.box(extents=(0.8, 0.4, 1.6))
    assert default_scope(cabinet.vertices) == "patch"


def test_side_patch_fits_the_knob_cylinder(knob):
    side, _, _ = _side_and_caps(knob)
    ids = pick_faces(knob.vertices, knob.faces, int(side[5]), "patch")
    cyl, fit = fit_primitive(knob.vertices, knob.faces, ids)
    assert isinstance(cyl, Cylinder)
    assert cyl.radius == pytest.approx(RADIUS_M, abs=3e-4)  # 48 facets: within 0.2 mm
    assert abs(float(np.dot(cyl.axis, AXIS))) == pytest.approx(1.0, abs=1e-5)
    np.testing.assert_allclose(cyl.centre, (0.1, 0.4, 1.2), atol=3e-4)
    assert cyl.length == pytest.approx(HEIGHT_M, abs=5e-4)
    assert fit.rms_m < 2e-4


def test_a_push_point_fitted_to_a_large_face_goes_where_it_was_clicked():
    from workbench.core.patches import anchored
    from workbench.core.primitives import Cylinder, PushPoint

    plane = PushPoint((0.0, 0.0, 1.0), (0.0, -1.0, 0.0))  # a cabinet front, centroid
    click = (0.3, 0.002, 0.8)  # on the face, a little off it
    p = anchored(plane, click)
    np.testing.assert_allclose(p.position, (0.3, 0.0, 0.8), atol=1e-12)
    np.testing.assert_allclose(p.normal, plane.normal)
    cyl = Cylinder((0, 0, 0), (0, 0, 1), 0.02, 0.1)
    assert anchored(cyl, click) is cyl
    with pytest.raises(ValueError, match="anchor_m"):
        anchored(plane, (0.0, np.nan, 0.0))
