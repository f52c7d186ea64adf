"""The natural posture moves smoothly with the control: a property of the engine with the
hand's freedom, checked along lines through the workspace.

Moving a control by 1 mm may change no joint by more than 2.5 deg, except where the posture
changes branch (two ways of holding it about as natural, or a limit ending one), and there
the result must say so (``Solution.note``, from the runner-up's cost). Lines run in front of
the 50th-percentile man's right shoulder, for the grasps a designer tags most: a button, a
bar and a handle in a power grip, a knob pinched facing the person and on a desk.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np
import pytest

from workbench.core import grasps
from workbench.core.arm import Arm
from workbench.core.posture import Target, solve_many
from workbench.core.primitives import Cylinder, PushPoint

STEP_M = 0.001
#: A joint's change no person could see in a posture (an ENGINEERING CHOICE, below the 2-5
#: deg a motion-capture estimate of an arm joint is uncertain by). On the pinched knob's
#: line two minima of the cost 2.7 deg apart round the knob, the same hold, cross with a
#: 2.1 deg step; a flip between two ways of holding moves a joint by tens of degrees.
MAX_JUMP_DEG = 2.5


def _targets(make, mode, a, b, hand=(0.193, 0.089)):
    n = round(float(np.linalg.norm(np.subtract(b, a))) / STEP_M) + 1
    points = np.linspace(a, b, n)
    out = []
    for p in points:
        c = grasps.grasp_constraint(make(p), mode, hand_length_m=hand[0], hand_breadth_m=hand[1])
        out.append(Target(c.position, rotation=c.rotation, freedom=c.freedom))
    return points, out


#: (name, grasp mode, primitive size, primitive at a point, line start, line end): shoulder
#: frame of the right arm (x to the right, y forward, z up), metres.
LINES = [
    ("button ahead, down from chest to below the elbow", "fingertip_push", 0.0,
     lambda p: PushPoint(p, (0.0, -1.0, 0.0)), (-0.017, 0.40, -0.05), (-0.017, 0.40, -0.45)),
    ("button at elbow height, across the body", "fingertip_push", 0.0,
     lambda p: PushPoint(p, (0.0, -1.0, 0.0)), (-0.30, 0.40, -0.30), (0.30, 0.40, -0.30)),
    ("bar across, from chest height down", "cylindrical", 0.015,
     lambda p: Cylinder(p, (1.0, 0.0, 0.0), 0.015, 0.12), (0.0, 0.40, 0.0), (0.0, 0.40, -0.45)),
    ("vertical handle, across the body", "cylindrical", 0.015,
     lambda p: Cylinder(p, (0.0, 0.0, 1.0), 0.015, 0.12), (-0.30, 0.40, -0.20),
     (0.30, 0.40, -0.20)),
    ("knob facing the person, down", "pad_to_pad", 0.015,
     lambda p: Cylinder(p, (0.0, -1.0, 0.0), 0.015, 0.02), (0.0, 0.45, 0.10),
     (0.0, 0.45, -0.40)),
    # A 2 mm scan of a knob 40 cm ahead at elbow height found its grasp flickering between
    # sides (pronation 58 and 28 deg, the verdict ok, warning, ok, warning) where the search
    # missed the most natural side's basin.
    ("knob facing the person, across at elbow height", "pad_to_pad", 0.02,
     lambda p: Cylinder(p, (0.0, -1.0, 0.0), 0.02, 0.025), (-0.20, 0.40, -0.2825),
     (-0.16, 0.40, -0.2825)),
    ("knob on a desk, outwards", "pad_to_pad", 0.02,
     lambda p: Cylinder(p, (0.0, 0.0, 1.0), 0.02, 0.02), (0.05, 0.20, -0.35),
     (0.05, 0.55, -0.35)),
]


@pytest.mark.parametrize("line", LINES, ids=[line[0] for line in LINES])
def test_a_millimetre_moves_no_joint_visibly_unless_the_result_says_so(line):
    name, mode, size, make, a, b = line
    arm = Arm.preset("50M", grasp_mode=mode, grasp_size_m=size)
    _, targets = _targets(make, mode, a, b)
    batch = solve_many(arm, targets)
    assert batch.converged.all(), name
    dq = np.abs((np.diff(batch.q, axis=0) + 180.0) % 360.0 - 180.0).max(axis=1)
    for i in np.flatnonzero(dq > MAX_JUMP_DEG):
        assert batch[i].note or batch[i + 1].note, (
            f"{name}: a jump of {dq[i]:.1f} deg between {targets[i].position} and "
            f"{targets[i + 1].position} with no note")


def test_the_issues_one_millimetre_example_no_longer_flips():
    """Issue 10: a fingertip push on a key 40 cm ahead at elbow height flipped between
    pronation +57 deg (z = -0.374 m) and -80 deg at its limit (z = -0.375 m)."""
    arm = Arm.preset("50M", grasp_mode="fingertip_push", grasp_size_m=0.0)
    _, targets = _targets(lambda p: PushPoint(p, (0.0, -1.0, 0.0)), "fingertip_push",
                          (-0.017, 0.4, -0.374), (-0.017, 0.4, -0.375))
    a, b = solve_many(arm, targets)
    assert a.converged and b.converged
    assert np.max(np.abs(a.q - b.q)) < MAX_JUMP_DEG
    assert not a.joints_at_limit and not b.joints_at_limit


def test_a_knobs_verdict_does_not_flicker_as_it_moves_across():
    """The designer's view of the same scan: the knob moved 2 mm at a time across the 50M's
    right shoulder line keeps one verdict, or changes it once (here it said ok, warning,
    ok, warning, ok within 14 mm, the grasp flipping sides)."""
    from workbench.core.analysis import analyze
    from workbench.core.scene import InteractionPoint, Layout, default_manikins

    xs = np.arange(0.0, 0.0301, 0.002)
    points = [InteractionPoint(f"k{i}", f"Knob {i}", Cylinder((x, 0.40, 1.10), (0.0, -1.0, 0.0),
                                                              0.02, 0.025), "pad_to_pad", "right")
              for i, x in enumerate(xs)]
    layout = Layout(name="knob scan", parts=[], points=points,
                    manikins=[m for m in default_manikins() if m.id == "50M"])
    result = analyze(layout, None)
    status = {c.point: c.status for c in result.cells}
    seen = [status[p.id] for p in points]
    changes = sum(a != b for a, b in pairwise(seen))
    assert changes <= 1, f"the verdict changes {changes} times over 30 mm: {seen}"
    q = np.array([next(c for c in result.cells if c.point == p.id).hands[0].solution.q
                  for p in points])
    assert np.abs(np.diff(q, axis=0)).max() < 10.0


def _knob_on_a_panel(x: float, z: float):
    """Third-party CAD: the Heathkit knob (28.7 x 14.2 mm) on a panel 450 mm ahead, its
    centre at (x, z); the parts and the pinched point, as test_motion's rig has them."""
    import math
    from pathlib import Path

    import trimesh

    from workbench.core.scene import InteractionPoint

    mesh = Path(__file__).resolve().parents[1] / "data" / "meshes" / \
        "heathkit_knob_medium_concentric.stl"
    knob = trimesh.load(mesh, force="mesh")
    knob.apply_scale(1e-3)  # millimetres; its axis is +z, its base at z = 0
    knob.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0]))
    knob.apply_translation((x, 0.45, z))  # the base on the panel, the face at -y
    panel = trimesh.creation.box((0.6, 0.03, 0.6))
    panel.apply_translation((0.10, 0.465, 1.20))
    point = InteractionPoint("knob", "Knob", Cylinder(
        centre=(x, 0.4429, z), axis=(0, -1, 0), radius=0.01435, length=0.0142),
        "pad_to_pad", "right", part="knob")
    return {"knob": (knob.vertices, knob.faces), "panel": (panel.vertices, panel.faces)}, point


@pytest.mark.parametrize("height_m", [1.1, 1.2])
def test_a_knob_on_a_panel_keeps_its_grasp_as_it_moves_along_the_panel(height_m):
    """Where the natural posture would put the hand into the panel, the posture shown is the
    most natural one clear of it; moved 4 mm along the panel, the knob moves that posture by
    a few degrees, as a person's hand follows it, not 30 deg round the knob at once (the
    collision-free search's grid is 30 deg apart round a knob: a pick between its points,
    before). The 95M at 1.1 and 1.2 m, 450 mm ahead, x from 60 to 140 mm: no joint changes
    by more than 20 deg between neighbours, and the verdict is ok throughout (a knob at
    chest height well within reach, the hand clear of the panel)."""
    from workbench.core.analysis import analyze
    from workbench.core.scene import Layout, MeshRef, Part, default_manikins

    postures, verdicts = [], []
    for x in np.arange(0.060, 0.1401, 0.004):
        parts, point = _knob_on_a_panel(float(x), height_m)
        layout = Layout(name="knob on a panel", points=[point],
                        parts=[Part(p, p.title(), MeshRef("product.glb")) for p in parts],
                        manikins=[m for m in default_manikins() if m.id == "95M"])
        (cell,) = analyze(layout, parts).cells
        postures.append(cell.hands[0].solution.q)
        verdicts.append((round(float(x) * 1000), cell.status, cell.reason))
    q = np.array(postures)
    jumps = np.max(np.abs((np.diff(q, axis=0) + 180.0) % 360.0 - 180.0), axis=1)
    assert jumps.max() <= 20.0, np.round(jumps, 1)
    assert all(status == "ok" for _, status, _ in verdicts), verdicts
