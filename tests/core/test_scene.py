"""The scene model: validated immutable items, an evented layout, manikin frames."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from workbench.core import anthropometry as anthro
from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere
from workbench.core.scene import (
    PLACEMENT_ATOL,
    HandGrasp,
    InteractionPoint,
    Layout,
    ManikinPlacement,
    MeshRef,
    Part,
    Task,
    default_manikins,
)


def knob(centre=(0.0, 0.4, 1.0)):
    return Cylinder(centre, (0.0, -1.0, 0.0), 0.015, 0.02)


def make_layout() -> Layout:
    ref = MeshRef("../assets/panel.glb", units="m")
    return Layout(
        "Panel", "a test panel",
        parts=[Part("body", "Body", ref, "body"), Part("knob", "Knob", ref, "knob")],
        points=[
            InteractionPoint("turn", "Turn", knob(), "cylindrical", "right", "knob",
                             Task("turn", angle_deg=90.0)),
            InteractionPoint("press", "Press", PushPoint((0.1, 0.38, 1.1), (0, -1, 0)),
                             "fingertip_push", part="body", task=Task("push", distance_m=0.004)),
        ],
        manikins=default_manikins(),
    )


# ---------------------------------------------------------------------------------------
# Items
# ---------------------------------------------------------------------------------------
def test_items_are_frozen_and_their_arrays_read_only():
    m = ManikinPlacement("m", anthro.preset("50M"), position=[1, 2, 3])
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.heading_deg = 10.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        m.position[0] = 5.0
    ref = MeshRef("a.stl")
    with pytest.raises(ValueError, match="read-only"):
        ref.placement[0, 3] = 1.0


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: InteractionPoint("p", "P", Sphere((0, 0, 0), 0.02), "cylindrical"), "grasp_mode"),
        (lambda: InteractionPoint("p", "P", PushPoint((0, 0, 0), (0, 0, 1)), "pad_to_pad"),
         "grasp_mode"),
        (lambda: InteractionPoint("p", "P", knob(), "karate_chop"), "grasp_mode"),
        (lambda: InteractionPoint("p", "P", knob(), "cylindrical", hand="third"), "hand"),
        (lambda: InteractionPoint(" p", "P", knob(), "cylindrical"), "id"),
        (lambda: InteractionPoint("", "P", knob(), "cylindrical"), "id"),
        (lambda: InteractionPoint("p", "P", "a knob", "cylindrical"), "primitive"),
        (lambda: InteractionPoint("p", "P", knob(), "cylindrical", hand="right",
                                  left=HandGrasp(knob(), "cylindrical")), "left"),
        (lambda: HandGrasp(Sphere((0, 0, 0), 0.02), "hook"), "grasp_mode"),
        (lambda: Task("twist"), "kind"),
        (lambda: Task("push", angle_deg=30.0), "angle_deg"),
        (lambda: Task("turn", distance_m=0.01), "distance_m"),
        (lambda: Task("turn", angle_deg=0.0), "angle_deg"),
        (lambda: Task("pull", distance_m=-0.01), "distance_m"),
        (lambda: Task("push", direction=(0, 0, 0)), "direction"),
        (lambda: Task("turn", angle_deg=float("nan")), "angle_deg"),
        (lambda: MeshRef("a.stl", units="furlong"), "units"),
        (lambda: MeshRef("dir\\a.stl"), "path"),
        (lambda: MeshRef(""), "path"),
        (lambda: MeshRef("a.stl", sha256="abc"), "sha256"),
        (lambda: MeshRef("a.stl", placement=np.diag([2.0, 2, 2, 1])), "placement"),
        (lambda: MeshRef("a.stl", placement=np.diag([-1.0, 1, 1, 1])), "placement"),
        (lambda: MeshRef("a.stl", placement=np.eye(3)), "placement"),
        (lambda: Part("p", "P", "a.stl"), "mesh"),
        (lambda: Part("p", "P", MeshRef("a.stl"), node=""), "node"),
        (lambda: ManikinPlacement("m", "50M"), "anthropometry"),
        (lambda: ManikinPlacement("m", anthro.preset("5F"), posture="lying"), "posture"),
        (lambda: ManikinPlacement("m", anthro.preset("5F"), position=[0, 0]), "position"),
        (lambda: ManikinPlacement("m", anthro.preset("5F"), position=[0, "a", 0]),
         r"position\[1\]"),
        (lambda: ManikinPlacement("m", anthro.preset("5F"), heading_deg=math.inf),
         "heading_deg"),
    ],
)
def test_bad_fields_raise_a_value_error_naming_the_field(make, field):
    with pytest.raises(ValueError, match=f"^{field}"):
        make()


def test_every_compatible_mode_is_accepted_and_a_left_grasp_needs_both_hands():
    for prim in (knob(), Rod((0, 0, 0), (1, 0, 0), 0.005, 0.05), Sphere((0, 0, 0), 0.02),
                 Box((0, 0, 0), np.eye(3), (0.1, 0.02, 0.01)), PushPoint((0, 0, 0), (0, 0, 1))):
        from workbench.core.grasps import COMPATIBLE_MODES

        for mode in COMPATIBLE_MODES[prim.kind]:
            assert InteractionPoint("p", "", prim, mode).grasp_mode == mode
    bottle = HandGrasp(Cylinder((0, 0.3, 0.9), (0, 0, 1), 0.04, 0.2), "cylindrical")
    cap = InteractionPoint("cap", "Open the bottle", knob(), "cylindrical", hand="both",
                           task=Task("turn", angle_deg=-180.0), left=bottle)
    assert cap.grasp("left") == bottle
    assert cap.grasp("right") == HandGrasp(cap.primitive, "cylindrical")
    wheel = InteractionPoint("wheel", "Wheel", knob(), "cylindrical", hand="both")
    assert wheel.grasp("left") == wheel.grasp("right")
    with pytest.raises(ValueError, match="right hand only"):
        InteractionPoint("p", "", knob(), "cylindrical", hand="right").grasp("left")


def test_task_direction_is_normalised_and_unit_input_kept_exactly():
    assert Task("push", direction=(0, 0, -2)).direction.tolist() == [0.0, 0.0, -1.0]
    d = np.array([0.6, 0.8, 0.0])
    assert np.array_equal(Task("pull", direction=d).direction, d)


def test_equality_is_by_value_with_a_matching_hash():
    a = InteractionPoint("p", "P", knob(), "cylindrical", task=Task("turn", angle_deg=90.0))
    b = InteractionPoint("p", "P", knob(), "cylindrical", task=Task("turn", angle_deg=90.0))
    assert a == b and hash(a) == hash(b)
    assert a != dataclasses.replace(a, task=Task("turn", angle_deg=45.0))
    assert ManikinPlacement("m", anthro.preset("5F"), position=[0, 1, 0]) != ManikinPlacement(
        "m", anthro.preset("5F"), position=[0, 1, 1e-9])


def test_mesh_placements_compare_within_the_documented_tolerance():
    t = np.eye(4)
    t[:3, 3] = (0.1, 0.2, 0.3)
    near, far = t.copy(), t.copy()
    near[0, 3] += PLACEMENT_ATOL / 2
    far[0, 3] += PLACEMENT_ATOL * 10
    ref = MeshRef("a.stl", "m", None, t)
    assert ref == MeshRef("a.stl", "m", None, near)
    assert hash(ref) == hash(MeshRef("a.stl", "m", None, near))
    assert ref != MeshRef("a.stl", "m", None, far)
    assert MeshRef("a.stl", sha256="AB" * 32).sha256 == "ab" * 32


# ---------------------------------------------------------------------------------------
# The evented layout
# ---------------------------------------------------------------------------------------
def record(layout: Layout) -> list[tuple[str, tuple]]:
    seen: list[tuple[str, tuple]] = []
    layout.events.all.connect(lambda info: seen.append((info.signal.name, info.args)))
    return seen


def test_edits_emit_one_signal_each_with_the_id():
    layout = make_layout()
    seen = record(layout)
    layout.name = "Panel 2"
    layout.name = "Panel 2"  # no change, no signal
    layout.description = "d"
    layout.add_point(InteractionPoint("new", "New", knob((0, 0.4, 1.2)), "hook"))
    layout.replace_point(dataclasses.replace(layout.point("new"), label="Renamed"))
    layout.remove_point("new")
    layout.add_part(Part("lid", "Lid", MeshRef("lid.stl")))
    layout.replace_part(Part("lid", "Lid 2", MeshRef("lid.stl")))
    layout.remove_part("lid")
    extra = ManikinPlacement("tall", anthro.custom(1.95, "male"))
    layout.add_manikin(extra)
    layout.replace_manikin(dataclasses.replace(extra, heading_deg=90.0))
    layout.remove_manikin("tall")
    assert seen == [
        ("name", ("Panel 2",)), ("description", ("d",)),
        ("point_added", ("new",)), ("point_changed", ("new",)), ("point_removed", ("new",)),
        ("part_added", ("lid",)), ("part_changed", ("lid",)), ("part_removed", ("lid",)),
        ("manikin_added", ("tall",)), ("manikin_changed", ("tall",)),
        ("manikin_removed", ("tall",)),
    ]
    assert layout.point_ids == ("turn", "press") and layout.part_ids == ("body", "knob")


def test_the_signal_comes_after_the_change():
    layout = make_layout()
    seen = []
    layout.events.point_changed.connect(lambda pid: seen.append(layout.point(pid).label))
    layout.replace_point(dataclasses.replace(layout.point("turn"), label="After"))
    assert seen == ["After"]


def test_ids_are_unique_and_missing_ids_are_key_errors():
    layout = make_layout()
    before = layout.copy()
    seen = record(layout)
    with pytest.raises(ValueError, match="'turn' already exists"):
        layout.add_point(InteractionPoint("turn", "Again", knob(), "cylindrical"))
    with pytest.raises(ValueError, match="'body' already exists"):
        layout.add_part(Part("body", "Body", MeshRef("x.stl")))
    with pytest.raises(ValueError, match="'5F' already exists"):
        layout.add_manikin(ManikinPlacement("5F", anthro.preset("5F")))
    with pytest.raises(KeyError, match="no point with id 'nope'"):
        layout.point("nope")
    with pytest.raises(KeyError, match="nope"):
        layout.replace_point(InteractionPoint("nope", "", knob(), "cylindrical"))
    with pytest.raises(KeyError):
        layout.remove_manikin("nope")
    with pytest.raises(ValueError, match=r"parts\[1\].id: duplicate id 'a'"):
        Layout(parts=[Part("a", "A", MeshRef("a.stl")), Part("a", "B", MeshRef("b.stl"))])
    assert layout == before and seen == []  # refused edits change nothing and emit nothing


def test_references_to_parts_are_kept_valid():
    layout = make_layout()
    with pytest.raises(ValueError, match="no part with id 'lid'"):
        layout.add_point(InteractionPoint("p", "", knob(), "cylindrical", part="lid"))
    with pytest.raises(ValueError, match="no part with id 'lid'"):
        layout.replace_point(dataclasses.replace(layout.point("turn"), part="lid"))
    with pytest.raises(ValueError, match=r"carries point.*turn"):
        layout.remove_part("knob")
    with pytest.raises(ValueError, match=r"points\[0\].part: no part with id 'x'"):
        Layout(points=[InteractionPoint("p", "", knob(), "cylindrical", part="x")])
    layout.remove_point("turn")
    assert layout.remove_part("knob").id == "knob"


def test_undo_records_are_old_and_new_items():
    """An undo stack needs only what the edit methods return and the item's index."""
    layout = make_layout()
    original = layout.copy()
    old = layout.replace_point(dataclasses.replace(layout.point("turn"), grasp_mode="hook"))
    index = layout.point_ids.index("press")
    removed = layout.remove_point("press")
    assert layout != original
    layout.add_point(removed, index)  # undo the removal ...
    layout.replace_point(old)  # ... and the change
    assert layout == original


def test_copy_is_equal_and_independent():
    layout = make_layout()
    layout.warnings = ("w",)
    twin = layout.copy()
    assert twin == layout and twin.warnings == ("w",) and twin.events is not layout.events
    seen = record(layout)
    twin.remove_point("turn")
    assert twin != layout and "turn" in layout.point_ids and seen == []
    assert isinstance(layout.parts, tuple)  # reading cannot edit behind the events
    with pytest.raises(TypeError):
        hash(layout)


# ---------------------------------------------------------------------------------------
# Manikins in the product frame
# ---------------------------------------------------------------------------------------
def test_default_manikins_are_the_design_family():
    family = default_manikins("seated", (0.0, -0.3, 0.45), 10.0)
    assert [m.id for m in family] == ["5F", "50M", "95M"]
    assert all(m.posture == "seated" and m.heading_deg == 10.0 for m in family)
    assert family[0].anthropometry == anthro.preset("5F")
    assert family[2].position.tolist() == [0.0, -0.3, 0.45]


def test_shoulders_at_heading_zero_sit_above_the_position():
    m = ManikinPlacement("m", anthro.preset("50M"), position=(0.2, -0.5, 0.0))
    centres = anthro.shoulder_centres_m(m.anthropometry, "standing")
    right, left = m.shoulder2world("right"), m.shoulder2world("left")
    assert np.allclose(right[:3, 3], centres[0] + (0.2, -0.5, 0.0))
    assert np.allclose(left[:3, 3], centres[1] + (0.2, -0.5, 0.0))
    assert np.allclose(right[:3, :3], np.eye(3)) and right[0, 3] > left[0, 3]
    seated = dataclasses.replace(m, posture="seated")
    assert seated.shoulder2world("right")[2, 3] < right[2, 3]


def test_heading_turns_the_body_counter_clockwise_seen_from_above():
    m = ManikinPlacement("m", anthro.preset("5F"), heading_deg=90.0)
    rot = m.shoulder2world("right")[:3, :3]
    assert np.allclose(rot @ [0, 1, 0], [-1, 0, 0])  # facing -x
    assert m.shoulder2world("right")[1, 3] > 0 > m.shoulder2world("left")[1, 3]


def test_world_to_shoulder_inverts_shoulder_to_world():
    m = ManikinPlacement("m", anthro.preset("95M"), "seated", (0.3, -0.2, 0.5), 37.0)
    rng = np.random.default_rng(1)
    pts = rng.uniform(-1, 1, (5, 3))
    for side in ("right", "left"):
        s2w = m.shoulder2world(side)
        local = m.world_to_shoulder(side, pts)
        assert np.allclose(local @ s2w[:3, :3].T + s2w[:3, 3], pts)
        assert np.allclose(m.world2shoulder(side) @ s2w, np.eye(4))
        v = m.world_to_shoulder(side, [0.0, 1.0, 0.0], vectors=True)
        assert np.allclose(v, [math.sin(math.radians(37)), math.cos(math.radians(37)), 0])
        assert np.allclose(m.world_to_shoulder(side, s2w[:3, 3]), 0.0)
    with pytest.raises(ValueError, match="side"):
        m.shoulder2world("middle")
    with pytest.raises(ValueError, match="values"):
        m.world_to_shoulder("right", [1.0, 2.0])


def test_the_scene_model_loads_neither_qt_nor_vtk():
    code = "import sys, workbench.core.scene\nprint(' '.join(sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600, check=True).stdout
    loaded = {m.split(".")[0] for m in out.split()}
    assert not {"PySide6", "vtk", "vtkmodules", "pyvista"} & loaded


def test_huge_directions_normalise_without_overflow():
    """np.linalg.norm of (1e308, 1e308, 0) overflows; the unit vector must not become 0."""
    assert np.allclose(Task("push", direction=(1e308, 1e308, 0)).direction,
                       [2**-0.5, 2**-0.5, 0])


def test_the_controls_are_the_parts_a_hand_operates_or_holds():
    """What an arm may never rest on (``CollisionWorld.with_controls``): every part a point's
    hand operates, and in a two-handed task the object the other hand holds."""
    bottle = HandGrasp(Cylinder((0, 0.3, 0.9), (0, 0, 1), 0.04, 0.2), "cylindrical",
                       part="bottle")
    layout = Layout(name="rig", parts=[Part(p, p.title(), MeshRef("x.stl"))
                                       for p in ("desk", "knob", "cap", "bottle")],
                    points=[InteractionPoint("k", "Knob", knob(), "pad_to_pad", part="knob"),
                            InteractionPoint("c", "Cap", knob(), "cylindrical", hand="both",
                                             part="cap", left=bottle),
                            InteractionPoint("free", "On nothing", knob(), "pad_to_pad")])
    assert layout.control_part_ids == {"knob", "cap", "bottle"}  # not the desk
