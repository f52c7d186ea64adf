"""A task as a motion (issue 13): the path the control follows, the arm solved along it as a
person moves, and the verdict of its worst step."""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
from pathlib import Path

import numpy as np
import pytest
import trimesh

from workbench.core.analysis import analyze
from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.checks import SEVERITIES, Settings, joint_limit_findings, worst
from workbench.core.kinematics import forward_many
from workbench.core.motion import JUMP_DEG
from workbench.core.primitives import Box, Cylinder, PushPoint
from workbench.core.results import AnalysisResult
from workbench.core.scene import InteractionPoint, Layout, MeshRef, Part, Task, default_manikins
from workbench.core.task_path import STEP_DEG, task_path
from workbench.io.results_file import check_results

MESH = MeshRef("product.glb")
MESHES = Path(__file__).resolve().parents[1] / "data" / "meshes"


def _knob(angle_deg: float) -> InteractionPoint:
    """A knob ahead of the right shoulder at about elbow height, facing the person, pinched
    and turned clockwise seen by her (right-handed about its axis, which points at her)."""
    return InteractionPoint("knob", "Knob", Cylinder(centre=(0.20, 0.40, 1.15),
                            axis=(0, -1, 0), radius=0.02, length=0.025), "pad_to_pad",
                            "right", task=Task("turn", angle_deg=angle_deg))


def _handle(distance_mm: float, kind: str = "pull", direction=(0, -1, 0)) -> InteractionPoint:
    """A drawer handle ahead of the person, pulled straight towards her."""
    return InteractionPoint("drawer", "Drawer", Cylinder(centre=(0.15, 0.40, 1.00),
                            axis=(1, 0, 0), radius=0.012, length=0.12), "cylindrical",
                            "right", part="drawer",
                            task=Task(kind, distance_m=distance_mm / 1000.0,
                                      direction=direction))


def _analyze(point: InteractionPoint, parts: dict | None = None, manikin: str = "50M"):
    ids = dict.fromkeys([*(parts or {}), *([point.part] if point.part else [])])
    layout = Layout(name="motion rig", parts=[Part(pid, pid.title(), MESH) for pid in ids],
                    points=[point],
                    manikins=[m for m in default_manikins() if m.id == manikin])
    result = analyze(layout, parts)
    return result, result.cells[0].hands[0]


def _task_finding(hand):
    return next(f for f in hand.findings if f.code == "task")


# -- the path -------------------------------------------------------------------------------
def test_a_turn_is_the_control_turned_about_its_axis_by_its_angle():
    path = task_path(_knob(90.0))
    assert len(path) == math.ceil(90.0 / STEP_DEG) + 1
    centre, axis = np.array([0.20, 0.40, 1.15]), np.array([0.0, -1.0, 0.0])
    rim = centre + np.array([0.02, 0.0, 0.0])  # a point on the knob's rim
    for angle, m in zip(path.progress, path.motions, strict=True):
        moved = m[:3, :3] @ rim + m[:3, 3]
        np.testing.assert_allclose(m[:3, :3] @ centre + m[:3, 3], centre, atol=1e-12)
        # Right-handed about -y: x -> x cos a + (-y cross x) sin a = (cos a, 0, sin a).
        np.testing.assert_allclose(moved - centre, 0.02 * np.array(
            [math.cos(angle), 0.0, math.sin(angle)]), atol=1e-12)
        np.testing.assert_allclose(m[:3, :3] @ axis, axis, atol=1e-12)
    assert math.degrees(path.progress[-1]) == pytest.approx(90.0)
    assert path.round  # a cylinder turned about its own axis


def test_a_push_moves_along_the_buttons_normal_inwards_and_a_pull_outwards():
    normal = np.array([0.0, -1.0, 0.0])
    for kind, sign in (("push", -1.0), ("pull", 1.0)):
        point = InteractionPoint("b", "Button", PushPoint(position=(0.1, 0.4, 1.2),
                                 normal=normal), "fingertip_push", "right",
                                 task=Task(kind, distance_m=0.012))
        path = task_path(point)
        np.testing.assert_allclose(path.progress[-1], 0.012)
        np.testing.assert_allclose(path.motions[-1][:3, 3], sign * 0.012 * normal, atol=1e-15)
        np.testing.assert_allclose(path.motions[:, :3, :3], np.tile(np.eye(3), (len(path), 1, 1)))
        assert np.all(np.diff(path.progress) <= 0.005 + 1e-12)


def test_a_press_without_a_stroke_and_a_point_without_a_task_have_no_path():
    point = InteractionPoint("b", "Button", PushPoint(position=(0.1, 0.4, 1.2),
                             normal=(0, -1, 0)), "fingertip_push", "right")
    assert task_path(point) is None
    assert task_path(dataclasses.replace(point, task=Task("push"))) is None


def test_a_push_with_no_direction_on_a_primitive_without_one_names_the_field():
    point = InteractionPoint("lever", "Lever", Box(centre=(0.1, 0.4, 1.0), rotation=np.eye(3),
                             size=(0.03, 0.04, 0.08)), "cylindrical", "right",
                             task=Task("push", distance_m=0.05))
    with pytest.raises(ValueError, match=r"task\.direction: a push of a box needs"):
        task_path(point)


# -- solved along the path ------------------------------------------------------------------
def test_the_hand_goes_with_the_control_at_every_step():
    """Forward kinematics of every step's posture puts the hand where the turned knob takes
    the hand of step 0 (no re-grasp in a 30 deg turn)."""
    result, hand = _analyze(_knob(30.0))
    motion = hand.motion
    assert motion is not None and motion.regrasps == ()
    s2w = result.manikins[0].shoulder2world("right")
    frames = forward_many(hand.arm, np.radians(motion.q_deg))
    hands_world = s2w @ frames.hand
    for m, h in zip(motion.path.motions, hands_world, strict=True):
        expected = m @ hands_world[0]
        np.testing.assert_allclose(h[:3, 3], expected[:3, 3], atol=1e-3)
        cos = (np.trace(h[:3, :3].T @ expected[:3, :3]) - 1.0) / 2.0
        assert math.degrees(math.acos(min(1.0, cos))) < 0.5
    np.testing.assert_allclose(motion.q_deg[0], hand.solution.q)  # step 0: the static posture


def test_no_joint_jumps_between_steps():
    _, hand = _analyze(_knob(270.0))
    motion = hand.motion
    change = np.abs((np.diff(motion.q_deg, axis=0) + 180.0) % 360.0 - 180.0).max(axis=1)
    steady = np.setdiff1d(np.arange(1, len(motion.q_deg)), motion.regrasps) - 1
    assert change[steady].max() <= JUMP_DEG


def test_a_knob_turned_far_is_regrasped_and_says_so_a_short_turn_is_not():
    _, short = _analyze(_knob(30.0))
    _, far = _analyze(_knob(270.0))
    assert short.motion.regrasps == ()
    assert "re-grasp" not in _task_finding(short).reason
    assert len(far.motion.regrasps) >= 1
    finding = _task_finding(far)
    assert finding.reason.startswith("turning 270 deg")
    assert re.search(r"\d+ re-grasps? \(at \d+ deg", finding.reason), finding.reason
    assert finding.figures["regrasps_at"] and all(
        0.0 < a < 270.0 + 1e-9 for a in finding.figures["regrasps_at"])
    # The arm's range over the motion is reported, and wider for the longer turn.
    ranges = {n: b - a for n, (a, b) in finding.figures["joint_ranges_deg"].items()}
    short_ranges = {n: b - a for n, (a, b) in
                    _task_finding(short).figures["joint_ranges_deg"].items()}
    assert ranges["forearm_pronation"] >= short_ranges["forearm_pronation"]


def test_changing_the_distance_changes_the_result_where_it_should():
    _, near = _analyze(_handle(30.0))
    _, far = _analyze(_handle(600.0))
    assert len(near.motion.path) < len(far.motion.path)
    assert _task_finding(near).severity == "ok"
    finding = _task_finding(far)
    assert finding.severity == "problem"
    assert re.search(r"out of reach by \d+ mm \d+ mm into the pull", finding.reason) or \
        "cannot follow" in finding.reason, finding.reason
    # The verdict names a step beyond what an arm can pull towards the body from there,
    # and the cell's verdict is that worst step.
    assert 50.0 < finding.figures["worst_at"] <= 600.0
    assert worst(far.findings) == "problem"


def test_the_controls_own_part_moves_with_it_and_an_obstacle_in_the_way_is_hit():
    """A drawer's handle part moves with the pull: the hand holding it is never "inside"
    it. A block standing where the pulled hand goes is hit, and the finding says when."""
    handle = trimesh.creation.cylinder(radius=0.012, height=0.12)
    handle.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0, 1, 0]))
    handle.apply_translation((0.15, 0.40, 1.00))
    parts = {"drawer": (handle.vertices, handle.faces)}
    _, free = _analyze(_handle(100.0), parts)
    assert _task_finding(free).severity == "ok", _task_finding(free).reason
    assert not free.motion.collides.any()
    # Pushed down 100 mm: a block 70 mm under the handle, where only the hand arrives.
    down = _handle(100.0, "push", (0, 0, -1))
    _, free = _analyze(down, parts)
    assert _task_finding(free).severity == "ok", _task_finding(free).reason
    block = trimesh.creation.box((0.08, 0.05, 0.02))
    block.apply_translation((0.15, 0.40, 1.00 - 0.07))
    parts["block"] = (block.vertices, block.faces)
    _, hit = _analyze(down, parts)
    finding = _task_finding(hit)
    assert finding.severity == "problem", finding.reason
    assert re.search(r"the hand hits Block", finding.reason), finding.reason  # its name
    assert 20.0 <= finding.figures["worst_at"] <= 100.0
    assert not hit.motion.collides[0]  # the static posture is clear: the push hits it


def test_a_knob_whose_static_grasp_runs_out_of_range_is_taken_wound_up():
    """End-state comfort (Rosenbaum et al. 1990): to turn a knob a quarter, a person takes it
    with the forearm turned against the turn, so that the whole turn fits its range. The
    rig's knob turned 90 deg anticlockwise (seen by her): the hand starts turned round the
    knob from where it rests, the turn runs to its end with no joint at a limit, and the
    finding says so. A 30 deg turn that fits as the hand rests is taken as it rests."""
    _, hand = _analyze(_knob(-90.0))
    motion, finding = hand.motion, _task_finding(hand)
    assert motion.wound_deg > 0.0
    assert motion.reached.all() and (motion.limit_severity < 2).all()
    assert motion.regrasps == ()
    assert finding.severity != "problem", finding.reason
    assert f"takes it {motion.wound_deg:.0f} deg round" in finding.reason
    assert finding.figures["wound_deg"] == pytest.approx(motion.wound_deg, abs=0.05)
    # The start is the resting grasp turned about the knob's axis, against the turn.
    rest, start = hand.grasp[:3, :3], motion.grasp[0][:3, :3]
    turn = rest.T @ start
    axis = rest.T @ np.array([0.0, -1.0, 0.0])
    angle = math.degrees(math.atan2(np.dot(axis, [turn[2, 1] - turn[1, 2],
                                                  turn[0, 2] - turn[2, 0],
                                                  turn[1, 0] - turn[0, 1]]) / 2.0,
                                    (np.trace(turn) - 1.0) / 2.0))
    assert angle == pytest.approx(motion.wound_deg, abs=0.5)  # right-handed about +axis
    _, short = _analyze(_knob(30.0))
    assert short.motion.wound_deg == 0.0
    np.testing.assert_allclose(short.motion.q_deg[0], short.solution.q, atol=1e-6)


def test_a_quarter_turn_of_a_knob_ahead_of_the_shoulder_brings_no_joint_near_a_limit():
    """The forearm turns through 160 deg (80 each way: Norkin & White, the AAOS column), so a
    quarter turn leaves it 35 deg at each end, more than the 16 deg of its near-limit bands:
    a person turning a knob ahead of the shoulder at elbow to chest height takes it so that
    the turn goes with room to spare (end-state comfort), and an ergonomist would not flag
    the turn. Knobs facing the 50M ahead of the right shoulder, 350 and 450 mm ahead at
    1.1 m and 450 mm ahead at 1.2 m, turned a quarter either way: the turn's verdict is ok
    (the knob's static posture is judged by its own findings)."""
    where = [(0.35, 1.1), (0.45, 1.1), (0.45, 1.2)]
    points = [InteractionPoint(f"k{i}", f"Knob {ahead} m ahead at {high} m, {angle:+.0f} deg",
                               Cylinder(centre=(0.20, ahead, high), axis=(0, -1, 0),
                                        radius=0.018, length=0.02),
                               "pad_to_pad", "right", task=Task("turn", angle_deg=angle))
              for i, ((ahead, high), angle) in enumerate(
                  (w, a) for w in where for a in (90.0, -90.0))]
    layout = Layout(name="knobs", parts=[], points=points,
                    manikins=[m for m in default_manikins() if m.id == "50M"])
    result = analyze(layout)
    labels = {p.id: p.label for p in points}
    flagged = {labels[c.point]: _task_finding(c.hands[0]).reason for c in result.cells
               if _task_finding(c.hands[0]).severity != "ok"}
    assert not flagged, flagged


def test_a_quarter_turn_of_a_pinched_knob_in_front_of_the_body_needs_no_regrasp():
    """Nobody lets go of a knob to turn it a quarter: the forearm's 160 deg (Norkin & White)
    cover it, and the hand rolls on its pinch about the line between the pads (a pinch
    holds no torque about it) where the wrist would run out of room. Knobs facing the 5F and
    the 50M at the body's midline and halfway to the shoulder, 350 and 450 mm ahead, from
    waist to chest height (among the knobs of ``tests/bench/scan_turns.py``, whose 128
    turns for these two re-grasped 14 times before the roll), turned a quarter either way;
    and a selector on a desk, its axis tilted 50 deg back from the vertical, turned one 45
    deg click by the seated 50M: no re-grasp. (The 95M still re-grasps once, the knob at
    his midline 350 mm ahead at 1.1 m turned -90 deg: his wrist starts near its extension
    limit.)"""
    points = [InteractionPoint(f"k{i}", f"Knob x {x} m, {ahead} m ahead at {high} m, "
                                        f"{angle:+.0f} deg",
                               Cylinder(centre=(x, ahead, high), axis=(0, -1, 0),
                                        radius=0.018, length=0.02),
                               "pad_to_pad", "right", task=Task("turn", angle_deg=angle))
              for i, (x, ahead, high, angle) in enumerate(itertools.product(
                  (0.0, 0.1), (0.35, 0.45), (1.0, 1.1, 1.2), (90.0, -90.0)))]
    result = analyze(Layout(name="knobs", parts=[], points=points,
                            manikins=[m for m in default_manikins() if m.id != "95M"]))
    labels = {p.id: p.label for p in points}
    regrasped = [f"{c.manikin} {labels[c.point]}: {_task_finding(c.hands[0]).reason}"
                 for c in result.cells if c.hands[0].motion.regrasps]
    assert not regrasped, regrasped
    seated = dataclasses.replace(next(m for m in default_manikins() if m.id == "50M"),
                                 posture="seated", position=(0.0, 0.0, 0.45))
    tilt = math.radians(50.0)
    selector = InteractionPoint("mode", "Mode selector", Cylinder(
        centre=(0.20, 0.35, 0.80), axis=(0.0, -math.sin(tilt), math.cos(tilt)), radius=0.018,
        length=0.022), "pad_to_pad", "right", task=Task("turn", angle_deg=45.0))
    click = analyze(Layout(name="console", parts=[], points=[selector],
                           manikins=[seated])).cells[0].hands[0]
    assert not click.motion.regrasps, _task_finding(click).reason


def test_a_knob_on_a_panel_at_shoulder_height_turned_a_quarter_is_within_reach_and_range():
    """Third-party CAD (the Heathkit knob, 28.7 x 14.2 mm) on a panel 450 mm ahead at 1.2 m,
    pinched and turned 90 deg: an everyday control, well inside every manikin's reach
    (under 70 % of it), which an ergonomist accepts. No manikin's verdict is a problem: the
    hand takes the knob from its free face (not from behind the panel) and the turn stays
    within the joint ranges."""
    knob = trimesh.load(MESHES / "heathkit_knob_medium_concentric.stl", force="mesh")
    knob.apply_scale(1e-3)  # millimetres; its axis is +z, its base at z = 0
    knob.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [1, 0, 0]))
    knob.apply_translation((0.10, 0.45, 1.20))  # the base on the panel, the face at -y
    panel = trimesh.creation.box((0.6, 0.03, 0.6))
    panel.apply_translation((0.10, 0.465, 1.20))
    parts = {"knob": (knob.vertices, knob.faces), "panel": (panel.vertices, panel.faces)}
    point = InteractionPoint("turn", "Turn the knob", Cylinder(
        centre=(0.10, 0.4429, 1.20), axis=(0, -1, 0), radius=0.01435, length=0.0142),
        "pad_to_pad", "right", part="knob", task=Task("turn", angle_deg=90.0))
    layout = Layout(name="Heathkit knob on a panel",
                    parts=[Part("knob", "Knob", MESH), Part("panel", "Panel", MESH)],
                    points=[point])
    result = analyze(layout, parts)
    for cell in result.cells:
        (hand,) = cell.hands
        assert cell.status != "problem", (cell.manikin, cell.reason)
        assert not hand.clearance.collides, (cell.manikin, cell.reason)
        assert "cannot follow" not in _task_finding(hand).reason
        # The palm stays on the person's side of the panel at every step.
        assert (hand.motion.wrist[:, 1] < 0.45).all(), cell.manikin


def test_a_static_point_behaves_as_before():
    point = dataclasses.replace(_knob(90.0), task=None)
    _, hand = _analyze(point)
    assert hand.motion is None
    assert all(f.code != "task" for f in hand.findings)


def test_the_results_document_holds_each_steps_posture():
    result, hand = _analyze(_knob(90.0))
    doc = result.to_dict()
    check_results(doc)
    motion = doc["cells"][0]["hands"][0]["motion"]
    assert motion["kind"] == "turn" and motion["unit"] == "deg"
    assert motion["progress"][0] == 0.0 and motion["progress"][-1] == 90.0
    assert len(motion["q_deg"]) == len(motion["progress"]) == len(hand.motion.path)
    np.testing.assert_allclose(motion["q_deg"], hand.motion.q_deg, atol=0.051)
    assert isinstance(result, AnalysisResult)


# -- the limit bands, one rule --------------------------------------------------------------
def test_the_limit_severity_of_many_postures_is_that_of_the_findings():
    from workbench.core.checks import joint_limit_severity

    arm = Arm.preset("50M")
    rng = np.random.default_rng(13)
    span = arm.upper_deg - arm.lower_deg
    q = rng.uniform(arm.lower_deg - 0.05 * span, arm.upper_deg + 0.05 * span, (400, 7))
    q[:50] = np.where(rng.random((50, 7)) < 0.5, arm.lower_deg, arm.upper_deg)  # on a limit
    settings = Settings()
    expected = [SEVERITIES.index(worst(joint_limit_findings(row, arm, settings))) for row in q]
    np.testing.assert_array_equal(joint_limit_severity(q, arm, settings), expected)



def test_a_results_file_with_a_broken_motion_names_the_field():
    result, _ = _analyze(_knob(30.0))
    doc = result.to_dict()
    doc["cells"][0]["hands"][0]["motion"]["q_deg"][2] = [1.0, 2.0]
    with pytest.raises(ValueError, match=r"hands\[0\]\.motion\.q_deg\[2\]: expected 7 joint"):
        check_results(doc)


def test_the_csv_holds_each_joints_range_over_the_task(tmp_path):
    from workbench.io.report_csv import read_results_csv, write_results_csv

    result, hand = _analyze(_knob(270.0))
    path = tmp_path / "r.csv"
    write_results_csv(result.to_dict(), path)
    (row,) = read_results_csv(path)
    assert row["task_travel"] == 270.0 and row["task_unit"] == "deg"
    assert row["task_steps"] == len(hand.motion.path)
    assert row["task_regrasps"] == len(hand.motion.regrasps)
    for j, name in enumerate(JOINT_NAMES):  # the steps' own extremes
        assert row[f"task_{name}_min_deg"] == pytest.approx(hand.motion.q_deg[:, j].min(),
                                                            abs=0.051)
        assert row[f"task_{name}_max_deg"] == pytest.approx(hand.motion.q_deg[:, j].max(),
                                                            abs=0.051)


def test_the_pdf_report_draws_and_explains_the_tasks_range(tmp_path):
    import shutil
    import subprocess

    from workbench.io.report_pdf import write_report_pdf

    result, _ = _analyze(_knob(90.0))
    path = tmp_path / "r.pdf"
    write_report_pdf(result.to_dict(), path)
    text = subprocess.run([shutil.which("pdftotext"), "-enc", "UTF-8", str(path), "-"],
                          capture_output=True, check=True, timeout=600).stdout.decode()
    flat = re.sub(r"\s+", " ", text)
    assert "Black line: the joint's range over the task" in flat
    assert "turning 90 deg" in flat


# -- free paths for scripts -----------------------------------------------------------------
def _start_at(arm: Arm, point) -> object:
    from workbench.core.posture import Target, solve_many

    return solve_many(arm, [Target(np.asarray(point, dtype=float))])[0]


def test_a_polyline_carries_the_hand_through_its_points():
    from workbench.core.motion import follow
    from workbench.core.task_path import polyline_path

    arm = Arm.preset("50M")
    points = np.array([[0.10, 0.35, -0.20], [0.10, 0.45, -0.20], [0.20, 0.45, -0.10]])
    path = polyline_path(points)
    legs = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert path.progress[-1] == pytest.approx(legs.sum())
    assert np.diff(path.progress).max() <= 0.005 + 1e-12
    start = _start_at(arm, points[0])
    motion = follow(arm, path, start, np.eye(4), Settings())  # the shoulder frame itself
    assert motion.reached.all() and motion.regrasps == ()
    grasp = forward_many(arm, np.radians(motion.q_deg)).grasp[:, :3, 3]
    np.testing.assert_allclose(grasp[0], points[0], atol=1e-3)
    np.testing.assert_allclose(grasp[-1], points[-1], atol=1e-3)
    corner = int(np.argmin(np.abs(path.progress - legs[0])))  # the middle point's step
    np.testing.assert_allclose(grasp[corner], points[1], atol=2e-3)


def test_the_papers_elliptic_path_is_its_eq_9():
    """Eq. 9 by hand at s = 90 deg (sin s = 1) and s = sigma (v = 0)."""
    from workbench.core.task_path import elliptic_path

    centre, a, b, sigma, mu, nu = np.array([0.0, 0.35, -0.05]), 0.06, 0.04, 90.0, 20.0, 5.0
    path = elliptic_path(centre, a, b, sigma, mu, nu, steps=72)
    m, n = math.radians(mu), math.radians(nu)
    # s = 0: u = 0, v = b sin(-90 deg) = -b, into Eq. 9.
    start = centre + np.array([-b * math.sin(m) * math.sin(n), b * math.sin(m) * math.cos(n),
                               b * math.cos(m)])
    np.testing.assert_allclose(path.origin, start, atol=1e-12)
    points = path.origin + path.motions[:, :3, 3]
    np.testing.assert_allclose(points[0], points[-1], atol=1e-12)  # one whole cycle
    # s = 90 deg (step 18 of 72): u = a, v = b sin(0) = 0: the centre plus a along u.
    u_axis = np.array([math.cos(n), math.sin(n), 0.0])
    np.testing.assert_allclose(points[18], centre + a * u_axis, atol=1e-12)
    with pytest.raises(ValueError, match="a_m, b_m"):
        elliptic_path(centre, -0.1, 0.04, sigma, mu, nu)


def test_a_lever_swings_its_grip_on_an_arc_about_its_pivot(tmp_path):
    """A lever's grip 150 mm above its pivot, pulled 30 deg towards the person: the grip's
    path is an arc of radius 150 mm about the pivot (not a turn in place), and the layout
    file keeps the pivot."""
    from workbench.io.layout_file import load_layout, save_layout

    pivot = np.array([0.15, 0.40, 0.90])
    grip = pivot + np.array([0.0, 0.0, 0.15])
    point = InteractionPoint("lever", "Lever", Cylinder(centre=tuple(grip), axis=(1, 0, 0),
                             radius=0.012, length=0.10), "cylindrical", "right",
                             task=Task("turn", angle_deg=30.0, direction=(1, 0, 0),
                                       pivot=pivot))
    path = task_path(point)
    assert not path.round
    moved = path.motions[:, :3, :3] @ grip + path.motions[:, :3, 3]
    np.testing.assert_allclose(np.linalg.norm(moved - pivot, axis=1), 0.15, atol=1e-12)
    # 30 deg right-handed about +x: z goes to z cos a + (x cross z) sin a = (0, -sin a,
    # cos a): the grip comes towards the person (-y) and down.
    np.testing.assert_allclose(moved[-1], pivot + 0.15 * np.array(
        [0.0, -math.sin(math.radians(30)), math.cos(math.radians(30))]), atol=1e-12)
    _, hand = _analyze(point)
    assert hand.motion is not None and len(hand.motion.path) == 7
    layout = Layout(name="lever", parts=[], points=[point], manikins=default_manikins())
    save_layout(layout, tmp_path / "lever.json")
    assert '"pivot_mm": [150' in (tmp_path / "lever.json").read_text()
    back = load_layout(tmp_path / "lever.json").point("lever").task
    np.testing.assert_allclose(back.pivot, pivot, atol=1e-12)
    with pytest.raises(ValueError, match="pivot: only a turn has a pivot"):
        Task("push", distance_m=0.01, pivot=pivot)


def test_a_live_drag_follows_the_task_unless_told_to_leave_it_to_the_analysis():
    from workbench.core.live import LiveCell

    point = _knob(90.0)
    layout = Layout(name="rig", parts=[], points=[point],
                    manikins=[m for m in default_manikins() if m.id == "50M"])
    full = analyze(layout).to_dict()["cells"][0]
    live = LiveCell(layout, "knob", "50M").update([0.0, 0.0, 0.0]).to_dict()
    assert live == full  # exactly as the analysis: the task followed
    quick = LiveCell(layout, "knob", "50M", follow_tasks=False).update([0.0, 0.0, 0.0])
    quick = quick.to_dict()
    assert all(f["code"] != "task" for h in quick["hands"] for f in h["findings"])
    assert quick["hands"][0]["motion"] is None


@pytest.mark.parametrize(("high_steps", "reported"), [(1, False), (2, False), (5, True)])
def test_a_tasks_rula_counts_only_where_the_motion_holds_it(monkeypatch, high_steps,
                                                            reported):
    """RULA scores held postures: a score of 5 at one or two of a 90 deg turn's 18 moved
    steps is a band's edge tipped, not the task's; over a quarter of them it is."""
    from types import SimpleNamespace

    from workbench.core import task_checks

    calls = []

    def scores(*args, **kwargs):  # each motion judged: step 0 first, then the moved steps
        calls.append(None)
        step = (len(calls) - 1) % 19
        return SimpleNamespace(arm_wrist_score=5 if 1 <= step <= high_steps else 3)

    monkeypatch.setattr(task_checks, "rula_score", scores)
    _, hand = _analyze(_knob(90.0))
    assert len(hand.motion.path) == 19
    assert len(calls) % 19 == 0  # every step of each way of taking the knob that was judged
    reason = _task_finding(hand).reason
    assert ("RULA arm and wrist score 5" in reason) is reported, reason
    if reported:
        assert f"over {high_steps} of its 18 steps" in reason
