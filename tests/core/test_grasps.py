"""Tests of the grasp modes: hand-to-grasp transforms and task constraints.

Hand dimensions are the ANSUR II percentiles of ``docs/sources.md`` (5th-percentile woman:
hand length 165 mm, breadth 72 mm; 95th-percentile man: 210 mm, 96 mm), written here so the
tests read nothing outside the repository.
"""

from __future__ import annotations

import numpy as np
import pytest

from workbench.core import grasps
from workbench.core.freedom import Freedom
from workbench.core.grasps import (
    COMPATIBLE_MODES,
    GRASP_MODES,
    GraspConstraint,
    default_mode_for,
    grasp_constraint,
    grasp_size_m,
    hand2grasp,
)
from workbench.core.primitives import PRIMITIVE_KINDS, Box, Cylinder, PushPoint, Rod, Sphere

HAND_5F = (0.165, 0.072)
HAND_50M = (0.193, 0.088)
HAND_95M = (0.210, 0.096)
HANDS = {"5F": HAND_5F, "50M": HAND_50M, "95M": HAND_95M}

#: A size each mode is used with (m): handle radius, pinched half-width, ball radius...
TYPICAL_SIZE = {"cylindrical": 0.015, "pad_to_pad": 0.005, "spherical": 0.02, "hook": 0.01,
                "lateral_pinch": 0.001, "fingertip_push": 0.0}


def origin(mode, size, hand):
    return hand2grasp(mode, size, *hand)[:3, 3]


def x_axis(mode, size=None, hand=HAND_50M):
    return hand2grasp(mode, TYPICAL_SIZE[mode] if size is None else size, *hand)[:3, 0]


@pytest.mark.parametrize("mode", GRASP_MODES)
@pytest.mark.parametrize("hand", HANDS.values(), ids=HANDS.keys())
@pytest.mark.parametrize("size", [0.0, 0.004, 0.015, 0.03])
def test_every_grasp_frame_is_a_proper_rigid_transform(mode, hand, size):
    t = hand2grasp(mode, size, *hand)
    assert t.shape == (4, 4)
    assert np.all(np.isfinite(t))
    rot = t[:3, :3]
    assert np.allclose(rot.T @ rot, np.eye(3), atol=1e-12)
    assert np.isclose(np.linalg.det(rot), 1.0, atol=1e-12)
    assert np.array_equal(t[3], [0.0, 0.0, 0.0, 1.0])


@pytest.mark.parametrize("mode", GRASP_MODES)
@pytest.mark.parametrize("hand", HANDS.values(), ids=HANDS.keys())
def test_grasp_origin_lies_where_the_hand_is(mode, hand):
    """Distal of the wrist and short of the fingertips, within the hand's breadth, on the
    palmar side: a sign or unit slip (mm for m, dorsal for palmar) fails here."""
    hl, hb = hand
    p = origin(mode, TYPICAL_SIZE[mode], hand)
    assert 0.25 * hl < p[2] < hl
    assert abs(p[0]) < 0.5 * hb
    assert -0.5 * hl < p[1] < 0.0


@pytest.mark.parametrize("mode", ["cylindrical", "spherical", "pad_to_pad", "lateral_pinch"])
def test_grasp_distance_grows_with_primitive_size(mode):
    """The paper: a larger cylinder radius puts the grasp frame further from the hand frame."""
    sizes = np.linspace(0.0, 0.04, 9)
    distances = [np.linalg.norm(origin(mode, s, HAND_50M)) for s in sizes]
    assert np.all(np.diff(distances) > 0.0)


def test_cylindrical_grip_geometry():
    hl, hb = HAND_50M
    small, large = origin("cylindrical", 0.01, HAND_50M), origin("cylindrical", 0.03, HAND_50M)
    # The cylinder axis moves palmar by exactly the change in radius; it stays at the grip
    # axis along the hand (ANSUR's forearm-centre-of-grip length).
    assert np.allclose(large - small, [0.0, -0.02, 0.0])
    assert np.isclose(small[2], grasps.GRIP_AXIS_HL * hl)
    assert np.isclose(small[1], -(0.5 * grasps.PALM_THICKNESS_HB * hb + 0.01))
    # x along the cylinder axis: the hand's radial direction leaning distally by the power
    # grip's obliquity (about y, the dorsal axis); y stays the hand's.
    rot = hand2grasp("cylindrical", 0.015, *HAND_50M)[:3, :3]
    tilt = np.radians(grasps.POWER_GRIP_OBLIQUITY_DEG)
    assert np.allclose(rot[:, 0], [np.cos(tilt), 0.0, np.sin(tilt)])
    assert np.allclose(rot[:, 1], [0.0, 1.0, 0.0])


@pytest.mark.parametrize("mode", GRASP_MODES)
@pytest.mark.parametrize("size", [0.0, 0.01])
def test_a_95th_percentile_man_has_larger_offsets_than_a_5th_percentile_woman(mode, size):
    big = origin(mode, size, HAND_95M)
    small = origin(mode, size, HAND_5F)
    assert np.linalg.norm(big) > np.linalg.norm(small)
    assert big[2] > small[2]  # further along the hand, not just sideways


def test_grasp_x_axes_point_where_the_modes_say():
    cyl = x_axis("cylindrical")  # along the handle: radial, thumb end leaning distally
    assert cyl[0] > 0.9 and cyl[2] > 0.2 and abs(cyl[1]) < 1e-12
    assert np.allclose(x_axis("hook"), [1.0, 0.0, 0.0])  # along the bar
    assert np.allclose(x_axis("spherical"), [0.0, -1.0, 0.0])  # approach: out of the palm
    assert np.allclose(x_axis("lateral_pinch"), [-1.0, 0.0, 0.0])  # thumb onto index side
    pinch = x_axis("pad_to_pad")  # thumb pad to index pad: distal and dorsal, in the index plane
    assert abs(pinch[0]) < 1e-12 and pinch[2] > 0.8
    push = x_axis("fingertip_push")  # into the button: distal and palmar
    assert abs(push[0]) < 1e-12 and push[1] < -0.5 and push[2] > 0.5


def test_pad_to_pad_thumb_stays_and_the_index_opens():
    closed = hand2grasp("pad_to_pad", 0.0, *HAND_50M)
    open_ = hand2grasp("pad_to_pad", 0.008, *HAND_50M)
    # The grasp origin is midway between the pads: half the width from the thumb's pad,
    # along the pinch direction; the direction itself does not change.
    assert np.allclose(open_[:3, 3] - closed[:3, 3], 0.008 * closed[:3, 0])
    assert np.allclose(open_[:3, :3], closed[:3, :3])


def test_lateral_pinch_moves_the_thumb_radially():
    thin = origin("lateral_pinch", 0.001, HAND_50M)
    thick = origin("lateral_pinch", 0.004, HAND_50M)
    assert np.allclose(thick - thin, [0.003, 0.0, 0.0])


def test_knob_pinch_meets_at_the_thumb_tip():
    """The pads meet where the thumb's tip can be: Pheasant's thumb-tip reach is the grip
    reach plus 0.2 hand length, and ANSUR II puts the grip axis 0.32 HL from the wrist
    crease, so 0.52 HL (within 0.05 HL); the index curled to meet it, the pinch direction
    leans distal and palmar (the curled index's pad faces back at the thumb)."""
    hl, _ = HAND_50M
    z = origin("pad_to_pad", 0.0, HAND_50M)[2]
    assert z / hl == pytest.approx(0.32 + 0.2, abs=0.05)
    x = x_axis("pad_to_pad")
    assert x[2] > 0.5 and x[1] < -0.3


def test_fingertip_push_is_at_the_index_tip():
    hl, hb = HAND_50M
    p = origin("fingertip_push", 0.0, HAND_50M)
    assert p[0] == pytest.approx(grasps.INDEX_MCP_HB * hb)  # on the index ray
    assert 0.7 * hl < p[2] < 0.95 * hl  # a slightly flexed index is shorter than 0.95 HL
    # The size of a button does not move the fingertip.
    assert np.allclose(hand2grasp("fingertip_push", 0.01, *HAND_50M),
                       hand2grasp("fingertip_push", 0.0, *HAND_50M))


def test_hook_bar_sits_at_the_middle_phalanges():
    hl, _ = HAND_50M
    p = origin("hook", 0.01, HAND_50M)
    mcp = grasps.MIDDLE_MCP_HL * hl
    pip = mcp + grasps.MIDDLE_PHALANGES_HL[0] * hl
    assert mcp < p[2] < pip  # proximal of the PIP crease, distal of the knuckles
    assert p[1] < -0.01  # palmar of the proximal phalanges


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("grip", 0.01, *HAND_50M), r"^mode: must be one of"),
        (("cylindrical", -0.01, *HAND_50M), r"^primitive_size_m: must be >= 0"),
        (("cylindrical", float("nan"), *HAND_50M), r"^primitive_size_m: must be finite"),
        (("cylindrical", 15.0, *HAND_50M), r"^primitive_size_m: .*metres"),
        (("cylindrical", 0.01, 193.0, 0.088), r"^hand_length_m: .*metres, not millimetres"),
        (("cylindrical", 0.01, 0.193, None), r"^hand_breadth_m: must be a number"),
        (("cylindrical", 0.01, 0.193, 0.0), r"^hand_breadth_m: "),
    ],
)
def test_hand2grasp_validates_its_input(args, message):
    with pytest.raises(ValueError, match=message):
        hand2grasp(*args)


# ---------------------------------------------------------------------------------------
# Task constraints
# ---------------------------------------------------------------------------------------
KNOB = Cylinder([0.1, 0.3, 0.2], [0.0, -1.0, 0.0], 0.015, 0.02)
ROD = Rod([0.0, 0.4, 0.1], [0.0, 0.0, 1.0], 0.004, 0.03)
BALL = Sphere([0.2, 0.35, 0.0], 0.02)
TAB = Box([0.0, 0.3, 0.0], np.eye(3), [0.003, 0.015, 0.02])
LEVER = Box([0.0, 0.3, 0.0], np.eye(3), [0.02, 0.12, 0.025])
BUTTON = PushPoint([0.05, 0.45, -0.1], [0.0, -1.0, 0.0])


def test_cylindrical_grip_constrains_axis_and_leaves_spin_free():
    c = grasp_constraint(KNOB)
    assert np.array_equal(c.position, KNOB.centre)
    assert np.allclose(c.axis, KNOB.axis)
    assert c.perpendicular_to is None


def test_pad_to_pad_on_a_rod_constrains_x_perpendicular_to_it():
    c = grasp_constraint(ROD)
    assert default_mode_for(ROD) == "pad_to_pad"
    assert np.allclose(c.position, ROD.centre)
    assert c.axis is None
    assert np.allclose(c.perpendicular_to, ROD.axis)
    # A small knob pinched between thumb and index: the same constraint.
    assert np.allclose(grasp_constraint(KNOB, "pad_to_pad").perpendicular_to, KNOB.axis)


def test_sphere_constrains_the_point_only():
    c = grasp_constraint(BALL)
    assert np.allclose(c.position, BALL.centre)
    assert c.axis is None and c.perpendicular_to is None


def test_push_point_pushes_into_the_surface():
    c = grasp_constraint(BUTTON)
    assert np.allclose(c.position, BUTTON.position)
    assert np.allclose(c.axis, [0.0, 1.0, 0.0])  # -normal


def test_boxes_pinched_through_their_thickness_or_gripped_along_their_length():
    assert default_mode_for(TAB) == "lateral_pinch"
    assert np.allclose(grasp_constraint(TAB).axis, [1.0, 0.0, 0.0])
    assert default_mode_for(LEVER) == "cylindrical"
    assert np.allclose(grasp_constraint(LEVER).axis, [0.0, 1.0, 0.0])
    assert grasp_size_m(TAB) == pytest.approx(0.0015)
    assert grasp_size_m(LEVER) == pytest.approx((0.02 + 0.025) / 4)


def test_grasp_size_per_primitive():
    assert grasp_size_m(KNOB) == KNOB.radius
    assert grasp_size_m(ROD) == ROD.radius
    assert grasp_size_m(BALL) == BALL.radius
    assert grasp_size_m(BUTTON) == 0.0


def test_incompatible_mode_is_refused():
    with pytest.raises(ValueError, match=r"^mode: 'fingertip_push' does not suit a cylinder"):
        grasp_constraint(KNOB, "fingertip_push")
    with pytest.raises(ValueError, match=r"^mode: must be one of"):
        grasp_constraint(KNOB, "power")


def test_every_kind_has_modes_and_its_default_first():
    assert set(COMPATIBLE_MODES) == set(PRIMITIVE_KINDS)
    for prim in (KNOB, ROD, BALL, TAB, LEVER, BUTTON):
        assert prim.default_grasp_mode in COMPATIBLE_MODES[prim.kind]
        for mode in COMPATIBLE_MODES[prim.kind]:
            assert mode in GRASP_MODES
            grasp_constraint(prim, mode)  # every listed mode is usable
            hand2grasp(mode, grasp_size_m(prim, mode), *HAND_50M)


def test_grasp_constraint_validates():
    with pytest.raises(ValueError, match=r"not both"):
        GraspConstraint([0, 0, 0], axis=[1, 0, 0], perpendicular_to=[0, 1, 0])
    with pytest.raises(ValueError, match=r"axis"):
        GraspConstraint([0, 0, 0], axis=[0, 0, 0])
    assert np.allclose(GraspConstraint([0, 0, 0], axis=[0, 0, 3]).axis, [0, 0, 1])


def test_constraint_fills_the_engines_target():
    posture = pytest.importorskip("workbench.core.posture")
    for prim in (KNOB, ROD, BALL, BUTTON):
        c = grasp_constraint(prim)
        target = posture.Target(position=c.position, axis=c.axis,
                                perpendicular_to=c.perpendicular_to)
        assert np.allclose(target.position, c.position)


def test_a_tagged_knob_is_proposed_as_a_pinch_and_a_handle_as_a_power_grip():
    from workbench.core.grasps import POWER_GRIP_MIN_LENGTH_M, suggested_mode
    from workbench.core.primitives import Cylinder, Rod, Sphere

    knob = Cylinder((0, 0, 0), (0, -1, 0), 0.02, 0.025)
    handle = Cylinder((0, 0, 0), (0, 0, 1), 0.015, 0.12)
    assert suggested_mode(knob) == "pad_to_pad"
    assert suggested_mode(handle) == "cylindrical"
    edge = Cylinder((0, 0, 0), (0, 0, 1), 0.02, POWER_GRIP_MIN_LENGTH_M)
    assert suggested_mode(edge) == "cylindrical"
    assert suggested_mode(Rod((0, 0, 0), (0, 0, 1), 0.004, 0.03)) == "pad_to_pad"
    assert suggested_mode(Sphere((0, 0, 0), 0.02)) == "spherical"


def test_a_grasps_freedom_in_words():
    """What a search over a grasp's freedom covered, in the grasp's own terms (the table's
    figures, degrees and millimetres)."""
    knob = grasp_constraint(Cylinder((0, 0, 0), (0, -1, 0), 0.02, 0.025), "pad_to_pad")
    words = knob.freedom.describe()
    assert "from any side" in words and "from either end" not in words  # its free face
    assert "rolled up to 60 deg either way" in words and "tilted up to 15 deg" in words
    assert "90 deg straighter to 15 deg more curled" in words
    handle = grasp_constraint(Cylinder((0, 0, 0), (1, 0, 0), 0.015, 0.3), "cylindrical")
    words = handle.freedom.describe()
    assert "either way round" in words and "any roll" in words
    # (0.3 - 0.089) / 2 of slide either way, the default hand breadth 89 mm.
    assert "up to 106 mm along it" in words
    assert Freedom().describe() == ""
