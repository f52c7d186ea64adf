"""decimate(): the collision copy of a large part keeps its name, colour and shape.

The shape is checked on real CAD (the G1000 knob and the operation panel of
``tests/data/meshes``, see its README) by an independent distance computation: points
sampled on each surface, their closest points on the other surface, by a
point-triangle distance written here (Ericson's). The collision answers (the arm's
clearance from ``CollisionWorld``) of the decimated panel must match the full panel's
within the same tolerance. No triangle counts but the upper bound are asserted: the
triangles are the decimator's business.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from mesh_measures import surface_points

from workbench.core.collision import ArmVolumes, CollisionWorld
from workbench.io import _loader_runner, meshes
from workbench.io.meshes import MeshError, MeshPart, decimate, load_mesh

DATA = Path(__file__).resolve().parents[1] / "data" / "meshes"
G1000_STL = DATA / "g1000_inner_knob_std.stl"  # 16,834 triangles, Ø11.9 x 19 mm
PANEL_GLB = DATA / "operation_panel.glb"  # 8 parts, 0.4 x 0.068 x 0.25 m

#: The stated tolerance (docs/performance.md, "A big product"): a decimated copy's surface
#: within 2 mm of the full one, and so the arm's clearance to it.
TOLERANCE_M = 2e-3
RED = (0.8, 0.1, 0.1, 1.0)


def closest_on_triangles(p, a, b, c):
    """The closest point to each ``p`` on the triangle ``(a, b, c)`` (rows paired), by the
    Voronoi regions of Ericson, *Real-Time Collision Detection*, 5.1.5."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(1), (ac * ap).sum(1)
    bp, cp = p - b, p - c
    d3, d4 = (ab * bp).sum(1), (ac * bp).sum(1)
    d5, d6 = (ab * cp).sum(1), (ac * cp).sum(1)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v, w = vb / denom, vc / denom
        out = a + ab * v[:, None] + ac * w[:, None]  # inside the face
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    regions = [
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * t_ab[:, None]),
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * t_ac[:, None]),
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + (c - b) * t_bc[:, None]),
        ((d6 >= 0) & (d5 <= d6), c),
        ((d3 >= 0) & (d4 <= d3), b),
        ((d1 <= 0) & (d2 <= 0), a),
    ]
    for mask, point in regions:  # the vertices last: they win where regions meet
        out[mask] = point[mask]
    return out


def distance_to_surface(points, vertices, faces):
    """Exact distance from each point to a triangle surface: the triangle of the nearest
    centroid bounds it; only triangles whose centroid lies within that bound plus the
    largest centroid-to-corner distance are then measured. The surface is first cut into
    triangles no longer than 1/40 of its size (the same surface), so that few are."""
    import trimesh
    from scipy.spatial import cKDTree

    vertices = np.asarray(vertices)
    size = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    vertices, faces = trimesh.remesh.subdivide_to_size(vertices, faces, max_edge=size / 40)
    tri = vertices[faces]
    centroids = tri.mean(axis=1)
    reach = float(np.linalg.norm(tri - centroids[:, None], axis=2).max())
    tree = cKDTree(centroids)
    _, nearest = tree.query(points)
    t = tri[nearest]
    bound = np.linalg.norm(points - closest_on_triangles(points, t[:, 0], t[:, 1], t[:, 2]),
                           axis=1)
    out = np.empty(len(points))
    for i, (p, r) in enumerate(zip(points, bound, strict=True)):
        idx = np.asarray(tree.query_ball_point(p, r + reach), dtype=np.int64)
        t = tri[idx]
        q = np.repeat(p[None], len(idx), axis=0)
        out[i] = np.linalg.norm(q - closest_on_triangles(q, t[:, 0], t[:, 1], t[:, 2]),
                                axis=1).min()
    return out


def deviation_m(a: MeshPart, b: MeshPart, n: int = 1500, seed: int = 7) -> float:
    """The larger one-sided maximum distance between samples of each surface and the other
    surface (a sampled Hausdorff distance), computed here, not by the decimator or fcl."""
    rng = np.random.default_rng(seed)
    worst = 0.0
    for src, dst in ((a, b), (b, a)):
        points = surface_points(src.vertices, src.faces, n, rng)
        worst = max(worst, float(distance_to_surface(points, dst.vertices, dst.faces).max()))
    return worst


def test_the_distance_helper_against_known_distances():
    """The unit square as two triangles: points above it, beside an edge, beyond a corner."""
    vertices = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    points = np.array([[0.5, 0.5, 2.0], [0.2, -3.0, 4.0], [2.0, 2.0, 1.0], [0.3, 0.6, 0.0]])
    expected = [2.0, 5.0, np.sqrt(3.0), 0.0]
    np.testing.assert_allclose(distance_to_surface(points, vertices, faces), expected,
                               atol=1e-12)


@pytest.fixture(scope="module")
def knob() -> MeshPart:
    part = load_mesh(G1000_STL).parts[0]
    return MeshPart(part.name, part.vertices, part.faces, RED)


@pytest.fixture(scope="module")
def panel() -> MeshPart:
    return load_mesh(PANEL_GLB).combined()


def test_the_copy_has_at_most_the_target_faces_and_keeps_name_and_colour(knob):
    small = decimate(knob, 4000)
    assert len(small.faces) <= 4000
    assert small.name == knob.name == "g1000_inner_knob_std"
    np.testing.assert_array_equal(small.colour, RED)
    assert small.faces.min() >= 0 and small.faces.max() < len(small.vertices)
    assert decimate(small, 4000) is small


def test_the_copy_keeps_the_knobs_shape_within_the_tolerance(knob):
    small = decimate(knob, 4000)
    assert deviation_m(knob, small) <= TOLERANCE_M
    np.testing.assert_allclose(small.bounds, knob.bounds, atol=TOLERANCE_M)


def test_the_arms_clearance_to_the_decimated_panel_matches_the_full_panel(panel):
    """Arm postures near the panel's controls (the wrist within about 40 mm of a point on
    the surface): every clearance on a copy with a third of the faces within the
    tolerance of the full panel's, and the same postures collide."""
    from scipy.spatial.transform import Rotation

    small = decimate(panel, len(panel.faces) // 3)
    assert len(small.faces) <= len(panel.faces) // 3
    assert deviation_m(panel, small) <= TOLERANCE_M
    full_world = CollisionWorld({"panel": (panel.vertices, panel.faces)})
    small_world = CollisionWorld({"panel": (small.vertices, small.faces)})
    volumes = ArmVolumes(upper_arm_radius=0.05, forearm_radius=0.04, hand_breadth=0.085,
                         hand_thickness=0.03, palm_length=0.1)
    rng = np.random.default_rng(11)
    near = 0
    for point in surface_points(panel.vertices, panel.faces, 120, rng):
        wrist = point + rng.normal(scale=0.02, size=3)
        back = rng.normal(size=3)
        back /= np.linalg.norm(back)
        elbow, shoulder = wrist + 0.15 * back, wrist + 0.3 * back
        hand = Rotation.random(random_state=rng).as_matrix()
        full = full_world.arm_clearance(shoulder, elbow, wrist, hand, volumes)
        got = small_world.arm_clearance(shoulder, elbow, wrist, hand, volumes)
        assert abs(got.min_clearance_m - full.min_clearance_m) <= TOLERANCE_M
        if full.min_clearance_m > TOLERANCE_M:
            assert not got.collides
        near += full.min_clearance_m < 0.1
    assert near > 60  # the postures do test the surface, not empty space


def test_a_missing_decimator_is_named(knob, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a, **k: None if name == "fast_simplification"
                        else real(name, *a, **k))
    with pytest.raises(MeshError, match=r"g1000_inner_knob_std.*pip install fast-simplification"):
        decimate(knob, 4000)


def _simplify_child(monkeypatch, script: str) -> None:
    """Run ``script`` (given the job file) in place of the worker's fast-simplification job;
    every other job (pymeshlab's finishing pass) runs as usual."""
    real = _loader_runner._worker_argv

    def argv(job_file):
        with open(job_file, encoding="utf-8") as f:
            op = json.load(f)["op"]
        return [sys.executable, "-c", script, job_file] if op == "simplify" else real(job_file)

    monkeypatch.setattr(_loader_runner, "_worker_argv", argv)


def test_a_crashing_decimator_costs_an_error_naming_the_part(knob, monkeypatch):
    _simplify_child(monkeypatch, "import os\nos.abort()\n")
    with pytest.raises(MeshError, match=r"part 'g1000_inner_knob_std'.*crashed \(SIGABRT\)"):
        decimate(knob, 4000)


def test_a_hanging_decimator_is_stopped(knob, monkeypatch):
    _simplify_child(monkeypatch, "import time\ntime.sleep(120)\n")
    with pytest.raises(MeshError, match=r"g1000_inner_knob_std.*did not finish within 0.5 s"):
        decimate(knob, 4000, timeout_s=0.5)


def test_pymeshlab_finishes_where_fast_simplification_stops_short(knob, monkeypatch):
    """A decimator that gives the mesh back unreduced (as fast-simplification does where
    its angle test blocks every collapse): pymeshlab still reaches the target."""
    copy = ("import json, sys\n"
            "import numpy as np\n"
            "job = json.load(open(sys.argv[1]))\n"
            "data = np.load(job['in'])\n"
            "with open(job['out'], 'wb') as f:\n"
            "    np.savez(f, labels=np.array(['x']), vertices_0=data['vertices'],\n"
            "             faces_0=data['faces'])\n")
    _simplify_child(monkeypatch, copy)
    small = decimate(knob, 4000)
    assert len(small.faces) <= 4000
    assert small.name == knob.name
    assert deviation_m(knob, small) <= TOLERANCE_M


# --------------------------------------------------------------------------------------
# The read's merge of duplicate vertices, sped up for big STLs: the same result.


def _merge_by_dict(vertices, faces, tol):
    """The merge written the slow, obvious way: a dict from snapped position to the index
    of its first vertex."""
    index: dict[tuple, int] = {}
    group = np.empty(len(vertices), dtype=np.int64)
    for i, key in enumerate(map(tuple, np.round(vertices / tol).astype(np.int64).tolist())):
        group[i] = index.setdefault(key, len(index))
    first = np.empty(len(index), dtype=np.int64)
    first[group[::-1]] = np.arange(len(vertices))[::-1]  # the lowest index of each group
    return vertices[first], group[faces]


@pytest.mark.parametrize("probes", [None, 0])
def test_the_hashed_merge_gives_the_exact_merge(monkeypatch, probes):
    """An STL's triangle soup (every vertex repeated by its facets) merges to the same
    vertices and faces as the obvious dict; with no probes allowed (as a file crafted to
    collide in the hash table would force) the sorted grouping takes over, same result."""
    from workbench.io import _mesh_clean as clean

    if probes is not None:
        monkeypatch.setattr(clean.kernels, "MAX_PROBES_PER_ROW", probes)
        rows = np.round(load_mesh(G1000_STL).parts[0].vertices / 1e-9).astype(np.int64)
        assert not clean.kernels.group_rows(rows.view(np.uint64), clean.kernels.SALT, 0)[2]
    part = load_mesh(G1000_STL).parts[0]
    soup = part.vertices[part.faces].reshape(-1, 3)
    faces = np.arange(len(soup)).reshape(-1, 3)
    vertices, merged_faces, n_merged = clean.merge_duplicate_vertices(soup, faces)
    expected_vertices, expected_faces = _merge_by_dict(soup, faces, clean.MERGE_TOLERANCE_M)
    np.testing.assert_array_equal(vertices, expected_vertices)
    np.testing.assert_array_equal(merged_faces, expected_faces)
    np.testing.assert_array_equal(vertices, part.vertices)  # the file's own merged order
    assert n_merged == len(soup) - len(part.vertices)


# --------------------------------------------------------------------------------------
# Vertex clustering, decimate's first pass: bounded by the cube's diagonal.


def test_clustering_keeps_a_boxs_faces_flat_and_its_corners_sharp():
    """A 20 x 30 x 10 mm box cut into 49,152 triangles, clustered in 1 mm cubes: far fewer
    faces, every vertex still on the box's surface (the planes' quadric puts a flat cube's
    point on its plane, an edge cube's on the edge) and the 8 corners kept, all within
    0.1 um (a ten-thousandth of a cube: the pull towards the mean)."""
    import trimesh

    from workbench.io import _mesh_clean as clean

    box = trimesh.creation.box(extents=(0.02, 0.03, 0.01))
    vertices, faces = box.vertices, box.faces
    for _ in range(6):
        vertices, faces = trimesh.remesh.subdivide(vertices, faces)
    assert len(faces) == 12 * 4**6
    points, kept = clean.cluster_vertices(vertices, faces, 1e-3)
    assert 0 < len(kept) < len(faces) / 4
    half = np.array([0.01, 0.015, 0.005])
    outside = np.abs(points) - half  # <= 0 inside; the surface is where the largest is 0
    np.testing.assert_allclose(outside.max(axis=1), 0.0, atol=1e-7)
    corners = np.array(np.meshgrid(*[[-h, h] for h in half])).reshape(3, -1).T
    assert all(np.linalg.norm(points - c, axis=1).min() < 1e-7 for c in corners)


def test_clustering_moves_the_surface_less_than_the_cubes_diagonal(knob, panel):
    """The bound decimate relies on, measured by the independent distance on real CAD."""
    from workbench.io import _mesh_clean as clean

    for part in (knob, panel):
        points, kept = clean.cluster_vertices(part.vertices, part.faces, meshes.CLUSTER_CELL_M)
        assert len(kept) < len(part.faces)
        copy = MeshPart(part.name, points, kept)
        assert deviation_m(part, copy) < meshes.CLUSTER_CELL_M * np.sqrt(3.0)
    assert meshes.CLUSTER_CELL_M * np.sqrt(3.0) <= TOLERANCE_M / 2


def test_the_quick_collision_copy_clusters_only_a_big_part(knob):
    """What a drag before the first analysis checks against: a small part as it is, a big
    one clustered in this process, within the cube's diagonal of it."""
    from workbench.io.geometry import quick_collision_copy

    same = quick_collision_copy(knob.vertices, knob.faces, collision_faces=len(knob.faces))
    assert same[0] is knob.vertices and same[1] is knob.faces
    vertices, faces = quick_collision_copy(knob.vertices, knob.faces, collision_faces=1000)
    assert len(faces) < len(knob.faces)
    copy = MeshPart(knob.name, vertices, faces)
    assert deviation_m(knob, copy) < meshes.CLUSTER_CELL_M * np.sqrt(3.0)
