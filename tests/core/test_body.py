"""The whole body: sized from ANSUR II, standing and seated, checked against the product.

Expected sizes are read here from the shipped ANSUR II CSVs with the csv module (no code
shared with ``tools/derive_anthropometry.py`` or ``workbench.core.body``); expected
clearances come from hand calculations on boxes, and from an independent slower path (the
analytic distance of points sampled densely on the part's surface).
"""

from __future__ import annotations

import csv
import dataclasses
from pathlib import Path

import numpy as np
import pytest
import trimesh

from workbench.core import anthropometry as anthro
from workbench.core.analysis import analyze
from workbench.core.body import (
    BodySegment,
    _capsule,
    body_dimensions,
    body_segments,
    floor_height,
    seat,
)
from workbench.core.checks import Settings
from workbench.core.collision import CollisionWorld
from workbench.core.placement import check_placement, check_placements, placed_body
from workbench.core.primitives import PushPoint
from workbench.core.results import cells_near
from workbench.core.results_model import ResultsModel
from workbench.core.scene import (
    InteractionPoint,
    Layout,
    ManikinPlacement,
    MeshRef,
    Part,
    default_manikins,
)

ASSETS = Path(__file__).resolve().parents[2] / "assets" / "anthropometry"
COLUMNS = ("stature", "sittingheight", "chestbreadth", "chestdepth", "buttockkneelength",
           "buttockdepth", "kneeheightsitting", "poplitealheight", "footlength", "headbreadth",
           "hipbreadth", "thighclearance")


@pytest.fixture(scope="module")
def median_man() -> dict[str, float]:
    """ANSUR II men's medians (mm), read with the csv module."""
    with (ASSETS / "ANSUR_II_MALE_Public.csv").open(newline="", encoding="latin-1") as f:
        rows = list(csv.DictReader(f))
    return {c: float(np.median([float(r[c]) for r in rows])) for c in COLUMNS}


def by_name(segments) -> dict[str, BodySegment]:
    return {s.name: s for s in segments}


def extent(s: BodySegment, axis: int) -> tuple[float, float]:
    half = float(s.extent[axis])
    return float(s.centre[axis]) - half, float(s.centre[axis]) + half


def box(size, centre):
    m = trimesh.creation.box(size)
    m.apply_translation(centre)
    return m.vertices, m.faces


def test_the_standing_body_is_the_size_of_the_median_man(median_man):
    """The 50M preset is ANSUR's median man: as tall as his stature, as broad as his chest,
    his feet on the floor and as long as his."""
    mm = {k: v / 1000.0 for k, v in median_man.items()}
    seg = by_name(body_segments(anthro.preset("50M"), "standing"))
    assert extent(seg["head"], 2)[1] == pytest.approx(mm["stature"], abs=1e-6)
    low, high = extent(seg["chest"], 0)
    assert high - low == pytest.approx(mm["chestbreadth"], abs=1e-6)
    low, high = extent(seg["chest"], 1)
    assert high - low == pytest.approx(mm["chestdepth"], abs=1e-6)
    assert extent(seg["head"], 0)[1] - extent(seg["head"], 0)[0] == pytest.approx(
        mm["headbreadth"], abs=1e-6)
    for side in ("right", "left"):
        foot = seg[f"{side} foot"]
        assert extent(foot, 2)[0] == pytest.approx(0.0, abs=1e-9)  # on the floor
        assert extent(foot, 1)[1] - extent(foot, 1)[0] == pytest.approx(mm["footlength"],
                                                                        abs=1e-6)
    # The legs stand under the hips, the right one on the right.
    assert seg["right thigh"].centre[0] > 0.05 and seg["left thigh"].centre[0] < -0.05
    assert extent(seg["pelvis"], 0)[1] - extent(seg["pelvis"], 0)[0] == pytest.approx(
        mm["hipbreadth"], abs=1e-6)


def test_the_seated_body_sits_as_ansur_measures_it(median_man):
    """Seated erect, feet flat: the head's top at the sitting height above the seat, the
    knees' fronts at the buttock-knee length from the back of the buttocks, their tops at
    the sitting knee height above the floor, the feet on the floor a popliteal height below
    the seat."""
    mm = {k: v / 1000.0 for k, v in median_man.items()}
    seg = by_name(body_segments(anthro.preset("50M"), "seated"))
    assert extent(seg["head"], 2)[1] == pytest.approx(mm["sittingheight"], abs=1e-6)
    back_of_buttocks = extent(seg["pelvis"], 1)[0]
    assert back_of_buttocks == pytest.approx(-mm["buttockdepth"] / 2, abs=1e-6)
    for side in ("right", "left"):
        knee = seg[f"{side} knee"]
        assert extent(knee, 1)[1] - back_of_buttocks == pytest.approx(
            mm["buttockkneelength"], abs=1e-6)
        assert extent(knee, 2)[1] + mm["poplitealheight"] == pytest.approx(
            mm["kneeheightsitting"], abs=1e-6)
        assert extent(seg[f"{side} foot"], 2)[0] == pytest.approx(-mm["poplitealheight"],
                                                                  abs=1e-6)
        thigh = seg[f"{side} thigh"]
        assert extent(thigh, 2)[1] == pytest.approx(mm["thighclearance"], abs=1e-6)
        assert -0.015 < extent(thigh, 2)[0] < 0.05  # on (not through) the seat
    pan_centre, pan_size = seat(anthro.preset("50M")).pan
    assert pan_centre[2] + pan_size[2] / 2 == pytest.approx(0.0)  # the seat surface


def test_a_seat_lower_than_the_legs_raises_the_knees_a_higher_one_leaves_the_feet_hanging():
    a = anthro.preset("95M")
    popliteal = body_dimensions(a).popliteal_height_m
    natural = by_name(body_segments(a, "seated"))
    low = by_name(body_segments(a, "seated", floor_below_seat_m=popliteal - 0.05))
    high = by_name(body_segments(a, "seated", floor_below_seat_m=popliteal + 0.10))
    assert low["right knee"].centre[2] == pytest.approx(natural["right knee"].centre[2] + 0.05)
    assert extent(low["right foot"], 2)[0] == pytest.approx(-(popliteal - 0.05), abs=1e-9)
    assert extent(high["right foot"], 2)[0] == pytest.approx(-popliteal, abs=1e-9)  # hangs


def test_a_custom_manikin_scales_from_its_stature_and_a_preset_keeps_its_percentiles():
    tall = body_dimensions(anthro.custom(1.90, "male"))
    short = body_dimensions(anthro.custom(1.60, "male"))
    assert tall.chest_depth_m / short.chest_depth_m == pytest.approx(1.90 / 1.60)
    p50 = body_dimensions(anthro.preset("50M"))
    assert p50.chest_breadth_m != pytest.approx(body_dimensions(
        anthro.custom(anthro.preset("50M").stature_m, "male")).chest_breadth_m, abs=1e-9)


def test_the_swept_sphere_distance_is_that_of_points_on_a_capsule():
    """``signed_distance`` of a capsule against the point-to-segment distance less r."""
    rng = np.random.default_rng(3)
    p0, p1, r = np.array([0.1, 0.2, 0.3]), np.array([0.4, -0.1, 0.9]), 0.05
    seg = _capsule("limb", p0, p1, r)
    pts = rng.uniform(-0.2, 1.0, (500, 3))
    t = np.clip(((pts - p0) @ (p1 - p0)) / ((p1 - p0) @ (p1 - p0)), 0, 1)
    expected = np.linalg.norm(pts - (p0 + t[:, None] * (p1 - p0)), axis=1) - r
    np.testing.assert_allclose(seg.signed_distance(pts), expected, atol=1e-12)


def test_the_body_clearance_is_the_depth_of_a_wall_in_the_chest():
    """A wall whose face stands 30 mm behind the chest's flat front is 30 mm inside it (a
    hand calculation); the same from the slower path: the least analytic distance of points
    sampled on the wall."""
    segs = body_segments(anthro.preset("50M"))
    chest = by_name(segs)["chest"]
    front = extent(chest, 1)[1]
    z = float(chest.centre[2])
    wall = box((0.3, 0.02, 0.1), (0.0, front - 0.03 + 0.01, z))
    world = CollisionWorld({"wall": wall})
    c = world.body_clearance(segs)
    hits = {h.segment: h.depth_m for h in c.hits}
    assert hits["chest"] == pytest.approx(0.03, abs=2e-5)  # fcl's core is 0.02 mm thick
    mesh = trimesh.Trimesh(*wall)
    samples = np.vstack([mesh.vertices, mesh.sample(20000, seed=1)])
    assert -chest.signed_distance(samples).min() == pytest.approx(0.03, abs=1e-3)
    # Moved 7 mm clear of the chest: no hit, the clearance measured.
    clear = CollisionWorld({"wall": box((0.3, 0.02, 0.1), (0.0, front + 0.007 + 0.01, z))})
    c = clear.body_clearance(segs)
    assert not c.hits and c.segment == "chest"
    assert c.min_clearance_m == pytest.approx(0.007, abs=2e-5)


def test_a_body_inside_the_product_is_a_problem_with_its_depth_near_is_a_warning():
    """The issue's case: the 5F standing so close to a writing ledge that it is in her
    chest. Deep: a problem with the depth and the part's name; touching within the
    tolerance or passing near: a warning; clear: ok."""
    a = anthro.preset("5F")
    chest = by_name(body_segments(a))["chest"]
    front, z = extent(chest, 1)[1], float(chest.centre[2])
    names = {"ledge": "Writing ledge"}

    def verdict(gap_m):
        ledge = box((0.6, 0.2, 0.03), (0.0, front + gap_m + 0.1, z))
        m = ManikinPlacement("5F", a)
        return check_placement(m, CollisionWorld({"ledge": ledge}), names=names).findings[0]

    deep = verdict(-0.040)
    assert deep.severity == "problem" and deep.code == "body"
    assert deep.reason.startswith("the chest is 40 mm inside Writing ledge")
    touch = verdict(-0.005)
    assert touch.severity == "warning" and "touches Writing ledge (5 mm)" in touch.reason
    near = verdict(0.006)
    assert near.severity == "warning" and "6 mm from Writing ledge" in near.reason
    assert verdict(0.050).severity == "ok"
    strict = check_placement(ManikinPlacement("5F", a), CollisionWorld(
        {"ledge": box((0.6, 0.2, 0.03), (0.0, front - 0.005 + 0.1, z))}),
        Settings(body_contact_tolerance_mm=2.0)).findings[0]
    assert strict.severity == "problem"


def test_the_seated_feet_find_room_the_knees_do_not():
    """A console base in front of the feet: the lower legs tuck back under the seat and the
    body is clear. A desk through the knees and thighs cannot be avoided: a problem."""
    a = anthro.preset("95M")
    m = ManikinPlacement("95M", a, "seated", position=(0.0, 0.0, 0.45))
    upright = by_name(placed_body(m, 0.0))
    toes = extent(upright["right foot"], 1)[1]
    base = box((1.0, 0.3, 0.12), (0.0, toes - 0.04 + 0.15, 0.06))  # 40 mm over the toes
    check = check_placement(m, CollisionWorld({"base": base}), names={"base": "Base"})
    assert check.status == "ok" and check.shank_tilt_deg < 0
    assert "tucked back" in check.findings[0].reason
    # A shelf over the knees, its underside 20 mm below the 50M's knee tops (553 - 430 mm
    # over the seat), reaching 100 mm back from the knees' centres: 20 mm into the knees,
    # and into the thighs as deep as the slower path finds (their tops rise to the hips).
    m = ManikinPlacement("50M", anthro.preset("50M"), "seated", position=(0.0, 0.0, 0.45))
    seg = by_name(placed_body(m, 0.0))
    knee = seg["right knee"]
    knee_top, front = extent(knee, 2)[1], extent(knee, 1)[1]
    back = float(knee.centre[1]) - 0.1
    shelf = box((1.0, front + 0.05 - back, 0.02), (0.0, 0.5 * (front + 0.05 + back),
                                                   knee_top - 0.02 + 0.01))
    check = check_placement(m, CollisionWorld({"desk": shelf}), names={"desk": "Desk"})
    assert check.status == "problem" and check.shank_tilt_deg == 0.0
    depths = {h.segment: h.depth_m for h in check.clearance.hits}
    assert depths["right knee"] == pytest.approx(0.020, abs=2e-5)
    mesh = trimesh.Trimesh(*shelf)
    samples = np.vstack([mesh.vertices, mesh.sample(40000, seed=2)])
    thigh = -seg["left thigh"].signed_distance(samples).min()
    assert depths["left thigh"] == pytest.approx(thigh, abs=1e-3)
    assert "right lower leg" not in depths
    assert not any(h.through for h in check.clearance.hits)
    reason = check.findings[0].reason
    assert reason.startswith(f"the right thigh is {depths['right thigh'] * 1000:.0f} mm "
                             "inside Desk")
    assert "the right knee is 20 mm inside Desk" in reason


def test_a_seat_higher_than_the_legs_leaves_the_feet_short_of_the_floor():
    """The 5F on a 450 mm seat, barefoot popliteal height from ANSUR, 25 mm for shoes."""
    with (ASSETS / "ANSUR_II_FEMALE_Public.csv").open(newline="", encoding="latin-1") as f:
        popliteal = np.percentile([float(r["poplitealheight"]) for r in csv.DictReader(f)], 5)
    m = ManikinPlacement("5F", anthro.preset("5F"), "seated", position=(0.0, 0.0, 0.45))
    seat_finding = check_placement(m, None).findings[-1]
    assert seat_finding.code == "seat" and seat_finding.severity == "warning"
    assert seat_finding.figures["feet_short_mm"] == pytest.approx(450 - popliteal - 25, abs=0.1)
    tall = ManikinPlacement("95M", anthro.preset("95M"), "seated", position=(0.0, 0.0, 0.45))
    assert check_placement(tall, None).findings[-1].severity == "ok"


def test_the_floor_is_z_zero_unless_a_manikin_stands_or_sits_lower():
    standing = ManikinPlacement("a", anthro.preset("50M"), position=(0, 0, -0.3))
    seated = ManikinPlacement("b", anthro.preset("50M"), "seated", position=(0, 0, 0.45))
    assert floor_height([seated]) == 0.0
    assert floor_height([seated, standing]) == pytest.approx(-0.3)
    checks = check_placements([seated, standing], None)
    assert checks["b"].floor_z == pytest.approx(-0.3)


def test_a_part_through_a_segments_core_is_at_least_its_radius_deep():
    """A slab through the middle of the chest: the depth is not measured but bounded, and
    the reason says so."""
    a = anthro.preset("50M")
    chest = by_name(body_segments(a))["chest"]
    slab = box((0.05, 0.6, 0.02), (0.0, 0.0, float(chest.centre[2])))
    check = check_placement(ManikinPlacement("50M", a), CollisionWorld({"slab": slab}),
                            names={"slab": "Slab"})
    hit = next(h for h in check.clearance.hits if h.segment == "chest")
    assert hit.through and hit.depth_m == pytest.approx(chest.radius)
    assert f"the chest is at least {chest.radius * 1000:.0f} mm inside Slab" in \
        check.findings[0].reason


def test_a_part_moved_at_the_peoples_feet_makes_their_placement_stale():
    """A floor mat by the feet, far from every arm (the control is at shoulder height): no
    arm passes near it, but a body does, so moving it calls for a re-analysis, which judges
    each manikin's placement again for all her cells."""
    mesh = MeshRef("product.glb")
    mat = box((0.6, 0.3, 0.01), (0.0, 0.35, 0.005))
    point = InteractionPoint("button", "Button", PushPoint(position=(0.15, 0.45, 1.35),
                             normal=(0, -1, 0)), "fingertip_push", "right")
    layout = Layout(name="mat", parts=[Part("mat", "Floor mat", mesh)], points=[point],
                    manikins=default_manikins())
    results = analyze(layout, {"mat": mat}).to_dict()
    model = ResultsModel(layout, part_bounds=lambda part: (
        mat[0].min(0) + part.mesh.placement[:3, 3], mat[0].max(0) + part.mesh.placement[:3, 3]))
    model.set_results(results, layout.copy())
    assert not cells_near(results, mat[0].min(0), mat[0].max(0))  # no arm near the mat
    part = layout.part("mat")
    placement = np.array(part.mesh.placement, dtype=float)
    placement[1, 3] -= 0.01
    layout.replace_part(dataclasses.replace(part, mesh=dataclasses.replace(
        part.mesh, placement=placement)))
    assert model.to_recompute()[0] == ("button",)


def test_the_arm_keeps_out_of_its_own_body_but_may_rest_on_it():
    """The person's own trunk, head and thighs joined to the product's world: an arm
    through them (beyond what soft tissue gives) collides, an arm resting on them does not,
    is no clearance warning, and the palm never counts them."""
    from workbench.core.collision import ArmVolumes
    from workbench.core.placement import OWN_BODY_TOLERANCE_M, own_body

    man = ManikinPlacement("50M", anthro.preset("50M"))
    chest = by_name(placed_body(man))["chest"]
    wall = box((0.4, 0.02, 0.4), (0.0, 1.5, 1.2))  # the product, far away
    world = CollisionWorld({"wall": wall}).joined(CollisionWorld(own_body(man)))
    assert world.own_parts == {f"the body's {n}" for n in
                               ("head", "chest", "abdomen", "pelvis", "right thigh",
                                "left thigh")}
    volumes = ArmVolumes.from_anthropometry(man.anthropometry)
    r = volumes.forearm_radius
    front = float(chest.centre[1] + chest.extent[1])
    z = float(chest.centre[2])
    shoulder = man.shoulder2world("right")[:3, 3]
    elbow = np.array([0.15, 0.05, z - 0.25])
    hand = np.eye(3)
    # A forearm across the chest, pressed 10 mm into it (within soft tissue): no collision,
    # no warning; 40 mm into it: a collision with the body's chest.
    for depth, hits in ((0.010, False), (0.040, True)):
        y = front + r - depth
        wrist = np.array([-0.15, y, z])
        elbow_here = np.array([0.15, y, z])
        c = world.arm_clearance(shoulder, elbow_here, wrist, hand, volumes)
        assert c.collides == hits, (depth, c)
        if hits:
            assert "the body's chest" in c.parts_hit
            assert c.hits[0].depth_m == pytest.approx(depth - OWN_BODY_TOLERANCE_M, abs=1e-3)
        else:
            assert c.nearest_part in (None, "wall")  # no warning from her own chest
    # The palm inside the chest is not a collision (the hand works on the body freely).
    inside = np.array([0.0, float(chest.centre[1]), z])
    assert not world.hand_collides(inside, hand, volumes)
    assert not CollisionWorld({"wall": wall}).arm_collides(shoulder, elbow, inside, hand,
                                                           volumes)


@pytest.mark.slow
def test_no_posture_of_the_seated_console_passes_through_the_body():
    """The slower path: every reported posture of the sample console, its upper arm and
    forearm sampled along their axes, against the analytic distance to the trunk and thighs
    (not the meshes the analysis used): none deeper than soft tissue gives."""
    from workbench.core.collision import ArmVolumes
    from workbench.core.placement import OWN_BODY_TOLERANCE_M
    from workbench.io.geometry import load_layout_geometry
    from workbench.io.layout_file import load_layout

    layout = load_layout(Path(__file__).resolve().parents[2] / "layouts"
                         / "seated_console.json")
    result = analyze(layout, load_layout_geometry(layout))
    t = np.linspace(0.0, 1.0, 25)[:, None]
    for cell in result.cells:
        m = layout.manikin(cell.manikin)
        trunk = [s for s in placed_body(m, 0.0) if s.name in
                 ("chest", "abdomen", "pelvis", "right thigh", "left thigh")]
        vol = ArmVolumes.from_anthropometry(m.anthropometry)
        for h in cell.hands:
            for (a, b), radius in (((h.shoulder, h.elbow), vol.upper_arm_radius),
                                   ((h.elbow, h.wrist), vol.forearm_radius)):
                pts = a + t * (b - a)
                if np.linalg.norm(pts[0] - h.shoulder) < 1e-9:
                    pts = pts[4:]  # the shoulder joint itself is where the arm starts
                depth = max(float(-(s.signed_distance(pts) - radius).min()) for s in trunk)
                assert depth <= OWN_BODY_TOLERANCE_M + 0.002, (cell.point, cell.manikin,
                                                               h.hand, depth)
