"""Live dragging: moving a part in the collision world, moving a control, and LiveCell,
whose every update must equal the full analysis of the moved layout."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from workbench.core.analysis import analyze
from workbench.core.collision import ArmVolumes, CollisionWorld
from workbench.core.live import LiveCell
from workbench.core.primitives import Cylinder, PushPoint, Rod
from workbench.core.scene import (
    HandGrasp,
    InteractionPoint,
    Layout,
    MeshRef,
    Part,
    Task,
    moved_control,
    moved_point,
)
from workbench.io.geometry import load_layout_geometry
from workbench.io.layout_file import load_layout

PANEL = Path(__file__).resolve().parents[2] / "layouts" / "operation_panel.json"


def box(size, centre):
    m = trimesh.creation.box(size)
    m.apply_translation(centre)
    return np.asarray(m.vertices), np.asarray(m.faces)


def translation(t):
    out = np.eye(4)
    out[:3, 3] = t
    return out


# ---------------------------------------------------------------------------------------
# CollisionWorld.move_part / add_or_replace_part
# ---------------------------------------------------------------------------------------
VOLUMES = ArmVolumes(upper_arm_radius=0.04, forearm_radius=0.03, hand_breadth=0.08,
                     hand_thickness=0.03, palm_length=0.1)
# An arm reaching straight forward along +y at 1.3 m: shoulder, elbow, wrist.
ARM = (np.array([0.0, 0.0, 1.3]), np.array([0.0, 0.3, 1.3]), np.array([0.0, 0.55, 1.3]))
HAND = np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])  # z (distal) along +y


def test_move_part_takes_collisions_with_it():
    world = CollisionWorld({"block": box((0.1, 0.1, 0.1), (0.0, 0.3, 1.3))})
    assert world.arm_collides(*ARM, HAND, VOLUMES)
    assert world.arm_clearance(*ARM, HAND, VOLUMES).collides
    world.move_part("block", translation([0.15, 0.0, 0.0]))  # out of the arm's way
    assert not world.arm_collides(*ARM, HAND, VOLUMES)
    c = world.arm_clearance(*ARM, HAND, VOLUMES)
    assert not c.collides
    # 150 mm to the side: half the block and the upper arm's radius in between.
    assert c.min_clearance_m == pytest.approx(0.15 - 0.05 - 0.04, abs=2e-3)
    assert c.nearest_part == "block"
    world.move_part("block", np.eye(4))  # not cumulative: the identity puts it back
    assert world.arm_collides(*ARM, HAND, VOLUMES)


def test_move_part_equals_a_world_of_moved_vertices():
    v, f = box((0.1, 0.2, 0.1), (0.2, 0.3, 1.2))
    rot = trimesh.transformations.rotation_matrix(0.4, [0, 0, 1], point=[0.2, 0.3, 1.2])
    t = translation([-0.1, 0.05, 0.1]) @ rot
    moved = CollisionWorld({"b": (v, f)})
    moved.move_part("b", t)
    fresh = CollisionWorld({"b": (v @ t[:3, :3].T + t[:3, 3], f)})
    assert np.allclose(moved._lo, fresh._lo, atol=1e-12)
    assert np.allclose(moved._hi, fresh._hi, atol=1e-12)
    assert np.array_equal(moved.part_transform("b"), t)
    for dz in (-0.1, 0.0, 0.05, 0.1):
        arm = [p + np.array([0.1, 0.0, dz]) for p in ARM]
        a = moved.arm_clearance(*arm, HAND, VOLUMES)
        b = fresh.arm_clearance(*arm, HAND, VOLUMES)
        assert a.parts_hit == b.parts_hit
        assert a.min_clearance_m == pytest.approx(b.min_clearance_m, abs=1e-7)


def test_pure_translation_moves_the_box_exactly():
    v, f = box((0.1, 0.1, 0.1), (0.0, 0.3, 1.3))
    world = CollisionWorld({"b": (v, f)})
    shift = np.array([0.123, -0.01, 0.2])
    world.move_part("b", translation(shift))
    assert np.array_equal(world._lo[0], (v + shift).min(0))
    assert np.array_equal(world._hi[0], (v + shift).max(0))


def test_move_part_validates():
    world = CollisionWorld({"b": box((0.1, 0.1, 0.1), (0, 0, 0))})
    with pytest.raises(KeyError):
        world.move_part("nope", np.eye(4))
    for bad in (np.eye(3), np.diag([2.0, 1, 1, 1]), np.diag([-1.0, 1, 1, 1]),
                np.full((4, 4), np.nan)):
        with pytest.raises(ValueError, match="transform"):
            world.move_part("b", bad)


def test_add_or_replace_part():
    world = CollisionWorld({"a": box((0.1, 0.1, 0.1), (1.0, 0, 0))})
    assert not world.arm_collides(*ARM, HAND, VOLUMES)
    world.add_or_replace_part("block", *box((0.1, 0.1, 0.1), (0.0, 0.3, 1.3)))
    assert world.part_ids == ("a", "block")
    assert world.arm_collides(*ARM, HAND, VOLUMES)
    world.move_part("block", translation([0.5, 0, 0]))
    world.add_or_replace_part("block", *box((0.1, 0.1, 0.1), (0.0, 0.3, 1.3)))  # rebuilt
    assert np.array_equal(world.part_transform("block"), np.eye(4))
    assert world.arm_collides(*ARM, HAND, VOLUMES)
    world.add_or_replace_part("block", np.zeros((0, 3)), np.zeros((0, 3), int))  # removed
    assert world.part_ids == ("a",)
    assert not world.arm_collides(*ARM, HAND, VOLUMES)


# ---------------------------------------------------------------------------------------
# moved_control / moved_point
# ---------------------------------------------------------------------------------------
def small_layout():
    mesh = MeshRef("product.glb", placement=translation([0.0, 0.5, 0.0]))
    cap = InteractionPoint("cap", "Cap", Cylinder((0.1, 0.4, 1.1), (0, 0, 1), 0.02, 0.02),
                           "pad_to_pad", "both", part="bottle",
                           left=HandGrasp(Cylinder((0.1, 0.4, 1.0), (0, 0, 1), 0.04, 0.1),
                                          "cylindrical"))
    button = InteractionPoint("button", "Button", PushPoint((0.0, 0.45, 1.2), (0, -1, 0)),
                              "fingertip_push", "right", part="panel")
    free = InteractionPoint("free", "Free", PushPoint((0.0, 0.45, 1.0), (0, -1, 0)),
                            "fingertip_push", "right")
    return Layout("t", parts=[Part("bottle", "Bottle", mesh), Part("panel", "Panel", mesh)],
                  points=[cap, button, free])


def test_moved_control_moves_the_part_and_its_points():
    layout = small_layout()
    t = [0.01, -0.02, 0.03]
    part, points = moved_control(layout, "bottle", t)
    assert part.id == "bottle" and part.mesh.path == "product.glb"
    assert np.allclose(part.mesh.placement[:3, 3], [0.01, 0.48, 0.03])
    assert np.array_equal(part.mesh.placement[:3, :3], np.eye(3))
    assert [p.id for p in points] == ["cap"]
    cap = points[0]
    assert np.allclose(cap.primitive.centre, [0.11, 0.38, 1.13])
    assert np.allclose(cap.left.primitive.centre, [0.11, 0.38, 1.03])  # the left grasp too
    assert cap.left.grasp_mode == "cylindrical" and cap.grasp_mode == "pad_to_pad"
    assert layout.point("cap").primitive.centre[2] == 1.1  # the layout is not changed
    part, points = moved_control(layout, "panel", t)
    assert [p.id for p in points] == ["button"]
    assert np.allclose(points[0].primitive.position, [0.01, 0.43, 1.23])


def test_a_turned_part_turns_its_points_their_tasks_and_a_levers_pivot():
    """The panel turned 90 deg about z through (0, 0.5, 0) and lifted 0.1 m: a lever on it
    (a rod pulled through 30 deg about a pivot below its grip, about the x axis) comes out
    where a hand calculation puts it: x -> y, y -> -x about the centre of turning."""
    turn = np.array([[0.0, -1.0, 0.0, 0.5], [1.0, 0.0, 0.0, 0.5], [0.0, 0.0, 1.0, 0.1],
                     [0.0, 0.0, 0.0, 1.0]])  # p -> R (p - c) + c + (0, 0, 0.1), c = (0, .5, 0)
    lever = InteractionPoint("lever", "Lever", Rod((0.2, 0.4, 1.0), (1, 0, 0), 0.012, 0.1),
                             "cylindrical", "right", part="panel",
                             task=Task("turn", angle_deg=30.0, direction=(1, 0, 0),
                                       pivot=(0.2, 0.45, 0.8)))
    layout = small_layout()
    layout.add_point(lever)
    part, points = moved_control(layout, "panel", turn)
    np.testing.assert_allclose(part.mesh.placement, turn @ translation([0.0, 0.5, 0.0]))
    moved = next(p for p in points if p.id == "lever")
    np.testing.assert_allclose(moved.primitive.centre, [0.1, 0.7, 1.1], atol=1e-12)
    np.testing.assert_allclose(moved.primitive.axis, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(moved.task.direction, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(moved.task.pivot, [0.05, 0.7, 0.9], atol=1e-12)
    assert moved.task.angle_deg == 30.0
    # A translation moves the pivot too (it used to stay behind).
    shifted = moved_point(lever, [0.0, 0.0, 0.05])
    np.testing.assert_allclose(shifted.task.pivot, [0.2, 0.45, 0.85])
    with pytest.raises(ValueError, match="translation_m"):
        moved_control(layout, "panel", np.diag([1.0, 1.0, -1.0, 1.0]))  # a mirror


def test_moved_point_and_validation():
    layout = small_layout()
    p = moved_point(layout.point("free"), (0.0, 0.0, -0.1))
    assert np.allclose(p.primitive.position, [0.0, 0.45, 0.9]) and p.part is None
    assert np.array_equal(moved_point(p, [0, 0, 0]).primitive.position, p.primitive.position)
    for bad in ([0, 0], [0, 0, np.nan], [0, 0, np.inf], "abc", None, [0, 0, "x"]):
        with pytest.raises(ValueError, match="translation_m"):
            moved_point(p, bad)
        with pytest.raises(ValueError, match="translation_m"):
            moved_control(layout, "panel", bad)
    with pytest.raises(KeyError):
        moved_control(layout, "nope", [0, 0, 0])
    with pytest.raises(ValueError, match="point"):
        moved_point("free", [0, 0, 0])


# ---------------------------------------------------------------------------------------
# LiveCell against the full analysis of the moved layout (the sample panel)
# ---------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def panel():
    layout = load_layout(PANEL)
    return layout, load_layout_geometry(layout)


def moved_layout(layout, part_id, t):
    new = layout.copy()
    part, points = moved_control(layout, part_id, t)
    new.replace_part(part)
    for p in points:
        new.replace_point(p)
    return new


def full_cell(layout, point_id, manikin_id, t, collisions=True):
    moved = moved_layout(layout, layout.point(point_id).part, t)
    geometry = load_layout_geometry(moved) if collisions else None
    return analyze(moved, geometry, points=[point_id]).to_dict()["cells"][
        moved.manikin_ids.index(manikin_id)], moved


# In reach; a little higher; into the guard (a collision resolved); above the head (out of
# reach); low by the ledge (the hand hits it); 5 cm into the cabinet (the forearm hits it);
# 10 cm lower (the clear posture passes close to the panel: a clearance warning).
TRANSLATIONS = ([0.0, 0.0, 0.0], [0.0, 0.0, 0.05], [0.3, 0.0, 0.3], [0.0, 0.0, 0.7],
                [-0.3, 0.0, -0.4], [0.0, 0.05, 0.0], [0.0, 0.0, -0.1])


def test_live_cell_equals_the_full_analysis(panel):
    layout, geometry = panel
    live = LiveCell(layout, "knob_speed", "50M", geometry)
    seen = set()
    for t in TRANSLATIONS:
        cell = live.update(t).to_dict()
        ref, moved = full_cell(layout, "knob_speed", "50M", t)
        assert cell == ref, t
        assert live.point == moved.point("knob_speed")
        assert live.part == moved.part("knob_speed")
        findings = cell["hands"][0]["findings"]
        seen |= {(f["code"], f["severity"]) for f in findings}
        if t == [0.0, 0.0, 0.7]:
            assert cell["status"] == "problem" and "out of reach" in cell["reason"]
    assert ("reach", "problem") in seen and ("collision", "problem") in seen
    assert ("collision", "warning") in seen


def test_live_cell_either_hand_and_without_collisions(panel):
    layout, _ = panel
    live = LiveCell(layout, "knob_high", "5F", None)
    for t in ([0.0, 0.0, 0.0], [0.0, 0.0, -0.5], [-0.4, 0.0, -0.3]):
        ref, _ = full_cell(layout, "knob_high", "5F", t, collisions=False)
        assert live.update(t).to_dict() == ref


def test_live_cell_shared_world_is_put_back(panel):
    layout, geometry = panel
    world = CollisionWorld(geometry)
    with LiveCell(layout, "knob_guarded", "95M", world) as live:
        for t in ([0.0, 0.0, 0.0], [0.05, 0.0, 0.1], [0.0, 0.0, -0.2]):
            ref, _ = full_cell(layout, "knob_guarded", "95M", t)
            assert live.update(t).to_dict() == ref
        assert not np.array_equal(world.part_transform("knob_guarded"), np.eye(4))
        part, points = live.moved()
        assert part.id == "knob_guarded" and [p.id for p in points] == ["knob_guarded"]
        assert np.allclose(live.translation_m, [0.0, 0.0, -0.2])
    assert np.array_equal(world.part_transform("knob_guarded"), np.eye(4))
    # The world is usable by a full analysis again, as if never moved.
    assert analyze(layout, world=world, points=["knob_guarded"]).to_dict()["cells"] == \
        analyze(layout, geometry, points=["knob_guarded"]).to_dict()["cells"]


def test_live_cell_budget_says_so(panel):
    layout, geometry = panel
    live = LiveCell(layout, "knob_speed", "50M", geometry, max_checks=0)
    # into the cabinet: colliding, still reached
    cell = live.update([0.0, 0.1, 0.0]).to_dict()
    collision = next(f for f in cell["hands"][0]["findings"] if f["code"] == "collision")
    assert collision["severity"] == "problem"
    assert "live drag's search budget" in collision["reason"]
    exact = LiveCell(layout, "knob_speed", "50M", geometry).update([0.0, 0.1, 0.0])
    exact = exact.to_dict()
    assert "live drag" not in exact["reason"]


def test_live_cell_validates(panel):
    layout, _ = panel
    with pytest.raises(KeyError):
        LiveCell(layout, "nope", "50M")
    with pytest.raises(KeyError):
        LiveCell(layout, "knob_speed", "99X")
    with pytest.raises(ValueError, match="max_checks"):
        LiveCell(layout, "knob_speed", "50M", max_checks=-1)
    live = LiveCell(layout, "knob_speed", "50M")
    with pytest.raises(ValueError, match="translation_m"):
        live.update([0.0, np.nan, 0.0])


def test_live_cell_can_move_the_point_alone(panel):
    """A grasp point slid over a part that stays (a panel, not a knob): only the point
    moves, and the cell is the full analysis of the layout with just the point moved."""
    layout, geometry = panel
    live = LiveCell(layout, "knob_speed", "50M", geometry, move_part=False)
    t = [0.0, 0.0, 0.05]
    cell = live.update(t).to_dict()
    part, points = live.moved()
    assert part is None and [p.id for p in points] == ["knob_speed"]
    assert live.part == layout.part("knob_speed")
    moved = layout.copy()
    moved.replace_point(points[0])
    ref = analyze(moved, geometry, points=["knob_speed"]).to_dict()["cells"][
        moved.manikin_ids.index("50M")]
    assert cell == ref


def test_cells_near_a_part_are_those_whose_arms_pass_it(panel):
    from workbench.core.results import cells_near

    layout, geometry = panel
    results = analyze(layout, geometry).to_dict()
    every = {(c["point"], c["manikin"]) for c in results["cells"]}
    v = geometry["knob_speed"][0]
    near = set(cells_near(results, v.min(0), v.max(0)))
    assert {("knob_speed", m) for m in layout.manikin_ids} <= near  # its own arms
    assert near < every, "an arm far from the knob cannot feel it move"
    # far away from everything: only the colliding cells (their search could go anywhere)
    far = set(cells_near(results, [5.0, 5.0, 5.0], [5.1, 5.1, 5.1]))
    colliding = {(c["point"], c["manikin"]) for c in results["cells"]
                 if any(f["code"] == "collision" and f["severity"] == "problem"
                        for h in c["hands"] + c.get("alternatives", [])
                        for f in h["findings"])}
    assert far == colliding
