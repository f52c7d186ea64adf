"""Arm clearance against product meshes with python-fcl: real BVH distance queries."""

import numpy as np
import pytest
import trimesh

from workbench.core.anthropometry import preset
from workbench.core.collision import ArmVolumes, CollisionWorld


def box(size, centre):
    m = trimesh.creation.box(size)
    m.apply_translation(centre)
    return m.vertices, m.faces


VOL = ArmVolumes(upper_arm_radius=0.04, forearm_radius=0.035, hand_breadth=0.09,
                 hand_thickness=0.025, palm_length=0.11)
SHOULDER = np.array([0.0, 0.0, 0.0])
ELBOW = np.array([0.0, 0.0, -0.30])
WRIST = np.array([0.0, 0.28, -0.30])  # forearm straight ahead, horizontal
# The hand frame's axes as columns: x (radial) up, y along +x, z (distal) straight ahead.
HAND = np.column_stack([(0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)])


def test_clearance_is_the_surface_distance():
    # A wall whose face is 10 cm beside the arm's axes: the nearest volume is the upper arm
    # (radius 4 cm, the forearm's is 3.5 cm), 6 cm from it.
    world = CollisionWorld({"wall": box((0.02, 1.0, 1.0), (0.11, 0.2, -0.3))})
    c = world.arm_clearance(SHOULDER, ELBOW, WRIST, HAND, VOL, far_m=0.5)
    assert not c.collides
    assert c.min_clearance_m == pytest.approx(0.10 - 0.04, abs=1e-6)
    assert (c.nearest_part, c.segment) == ("wall", "upper arm")
    # Beyond the bound nothing is measured: "clear by more than 50 mm".
    c = world.arm_clearance(SHOULDER, ELBOW, WRIST, HAND, VOL, far_m=0.05)
    assert c.min_clearance_m == 0.05 and c.nearest_part is None


def test_intrusion_depth_of_a_capsule():
    # A slab whose face is 1 cm from the forearm's axis: the forearm intrudes 2.5 cm.
    world = CollisionWorld({"slab": box((0.2, 0.1, 0.2), (0.0, 0.15, -0.30 - 0.01 - 0.1))})
    c = world.arm_clearance(SHOULDER, ELBOW, WRIST, np.eye(3), VOL)
    assert c.collides and c.parts_hit == ("slab",)
    forearm = next(h for h in c.hits if h.segment == "forearm")
    assert forearm.depth_m == pytest.approx(0.035 - 0.01, abs=1e-4)
    assert c.min_clearance_m == pytest.approx(-0.025, abs=1e-4)


def test_the_grasped_part_is_not_an_obstacle_for_the_hand():
    knob = box((0.06, 0.06, 0.06), WRIST + np.array([0.0, 0.08, 0.0]))
    world = CollisionWorld({"knob": knob})
    assert world.arm_clearance(SHOULDER, ELBOW, WRIST, HAND, VOL).collides
    c = world.arm_clearance(SHOULDER, ELBOW, WRIST, HAND, VOL, grasped_part="knob")
    assert not c.collides


def test_far_parts_are_not_queried_and_empty_world():
    world = CollisionWorld({"far": box((0.1, 0.1, 0.1), (5.0, 5.0, 5.0))})
    c = world.arm_clearance(SHOULDER, ELBOW, WRIST, HAND, VOL, far_m=0.5)
    assert c.min_clearance_m == 0.5 and c.nearest_part is None
    assert not CollisionWorld({}).arm_clearance(SHOULDER, ELBOW, WRIST, HAND, VOL).collides


def test_volumes_from_anthropometry_grow_with_the_manikin():
    small, large = (ArmVolumes.from_anthropometry(preset(n)) for n in ("5F", "95M"))
    assert small.upper_arm_radius < large.upper_arm_radius
    # Girth as a cylinder: the 50M flexed biceps (357 mm) is a 57 mm radius.
    assert ArmVolumes.from_anthropometry(preset("50M")).upper_arm_radius == pytest.approx(
        0.357 / (2 * np.pi), rel=1e-3)


def test_the_palm_ends_at_the_knuckles():
    """The palm box is the hand's rigid part, wrist crease to the MCP joints (Buchholz et al.
    1992: 0.446 hand length for the middle finger, 86 mm of the 50M's 193 mm hand): a hand
    pointing at a wall with its knuckles 5 mm short of it is clear (the fingers, curled or
    straight, are not checked), 5 mm into it is not."""
    vol = ArmVolumes.from_anthropometry(preset("50M"))
    assert vol.palm_length == pytest.approx(0.446 * 0.193, abs=0.002)
    for gap, hits in ((0.005, False), (-0.005, True)):
        face = WRIST[1] + vol.palm_length + gap  # the wall's near face, ahead of the hand
        world = CollisionWorld({"wall": box((1.0, 0.02, 1.0), (0.0, face + 0.01, -0.30))})
        assert world.hand_collides(WRIST, HAND, vol) is hits


def test_the_fast_tests_name_the_first_segment_and_part_in_the_way():
    """What the collision-free search counts when it says what stopped it: a wall just
    ahead of the knuckles is met by the palm alone (the forearm and upper arm are clear of
    it); a slab under the forearm by the forearm. Leaving the palm out (the search has
    tested it already) finds nothing in the first case."""
    vol = ArmVolumes.from_anthropometry(preset("50M"))
    face = WRIST[1] + vol.palm_length - 0.005  # 5 mm into the palm's end
    ahead = CollisionWorld({"wall": box((1.0, 0.02, 1.0), (0.0, face + 0.01, -0.30))})
    assert ahead.hand_hit(WRIST, HAND, vol) == "wall"
    assert ahead.arm_hit(SHOULDER, ELBOW, WRIST, HAND, vol) == ("hand", "wall")
    assert ahead.arm_hit(SHOULDER, ELBOW, WRIST, HAND, vol, palm=False) is None
    assert ahead.arm_collides(SHOULDER, ELBOW, WRIST, HAND, vol)
    under = CollisionWorld({"slab": box((0.2, 0.1, 0.2), (0.0, 0.15, -0.30 - 0.01 - 0.1))})
    assert under.hand_hit(WRIST, HAND, vol) is None
    assert under.arm_hit(SHOULDER, ELBOW, WRIST, HAND, vol, palm=False) == ("forearm", "slab")
    # The grasped part is not in the palm's way.
    assert ahead.hand_hit(WRIST, HAND, vol, grasped_part="wall") is None


# -- an arm resting on what is under it -------------------------------------------------------
#: A desk under the forearm (which runs from y 0 to 0.28 m at z -0.30, radius 35 mm), 4 mm
#: below it, from y 0.06 to 0.20 m: clear of the upper arm's round end at the elbow and of
#: the palm (from y 0.28 on).
DESK_GAP = 0.004
DESK = box((0.3, 0.14, 0.02), (0.0, 0.13, -0.30 - 0.035 - DESK_GAP - 0.01))
#: The desk's near top edge (y 0.06, z -0.339) from the upper arm's end sphere (the elbow,
#: radius 40 mm), by hand: sqrt(0.06^2 + 0.039^2) - 0.04.
UPPER_ARM_TO_EDGE = float(np.hypot(0.06, 0.035 + DESK_GAP) - 0.04)


def test_a_forearm_over_a_desk_may_rest_on_it_with_no_clearance_warning():
    """A forearm 4 mm over a desk is where it may rest, not a near miss: the least clearance
    is what else is near (the desk's edge to the upper arm, 32 mm), the desk is named as
    what the forearm may rest on."""
    world = CollisionWorld({"desk": DESK}).with_controls(())
    c = world.arm_clearance(SHOULDER, ELBOW, WRIST, HAND, VOL)
    assert not c.collides
    assert c.min_clearance_m == pytest.approx(UPPER_ARM_TO_EDGE, abs=1e-4)
    assert c.segment == "upper arm"
    (rest,) = c.resting
    assert (rest.segment, rest.part) == ("forearm", "desk")
    assert rest.gap_m == pytest.approx(DESK_GAP, abs=1e-4)
    assert c.to_dict()["resting"] == [{"segment": "forearm", "part": "desk", "gap_mm": 4.0}]


def test_an_arm_never_rests_on_a_control_a_wall_a_shelf_or_an_unknown_world():
    def least(parts, controls=()):
        world = CollisionWorld(parts)
        world = world if controls is None else world.with_controls(controls)
        c = world.arm_clearance(SHOULDER, ELBOW, WRIST, HAND, VOL)
        assert not c.collides and not c.resting
        return c.min_clearance_m, c.segment

    four = pytest.approx(DESK_GAP, abs=1e-4)
    assert least({"desk": DESK}, controls={"desk"}) == (four, "forearm")  # may move it
    assert least({"desk": DESK}, controls=None) == (four, "forearm")  # controls not known
    beside = box((0.02, 0.14, 0.2), (0.035 + DESK_GAP + 0.01, 0.13, -0.30))
    assert least({"wall": beside}) == (four, "forearm")
    above = box((0.3, 0.14, 0.02), (0.0, 0.13, -0.30 + 0.035 + DESK_GAP + 0.01))
    assert least({"shelf": above}) == (four, "forearm")


def test_an_arm_into_a_desk_still_hits_it():
    into = box((0.3, 0.14, 0.02), (0.0, 0.13, -0.30 - 0.035 + 0.01 - 0.01))  # 10 mm into it
    c = CollisionWorld({"desk": into}).with_controls(()).arm_clearance(
        SHOULDER, ELBOW, WRIST, HAND, VOL)
    assert c.collides and c.parts_hit == ("desk",)
    forearm = next(h for h in c.hits if h.segment == "forearm")
    assert forearm.depth_m == pytest.approx(0.01, abs=1e-4)
