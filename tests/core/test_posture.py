"""The posture engine: the seed paper's stages, exact where the paper is vague."""

import numpy as np
import pytest

from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.kinematics import forward_many
from workbench.core.posture import (
    ORIENTATION_TOL_DEG,
    POSITION_TOL_M,
    STAGE_NAMES,
    Target,
    sensorimotor_estimate,
    solve,
    solve_many,
    spherical_coordinates,
    swivel_postures,
)
from workbench.core.transforms import MIRROR_X, rot_x, rot_z, transform

HUMERAL = JOINT_NAMES.index("humeral_rotation")


@pytest.fixture(scope="module")
def arm():
    """The 50M arm holding a point 8 cm beyond the wrist along the hand (pitfalls.md's case)."""
    return Arm.preset("50M").with_grasp(transform(translation=[0.0, 0.0, 0.08]))


@pytest.fixture(scope="module")
def random_postures(arm):
    rng = np.random.default_rng(2026)
    q = _in_limits(arm, rng, 1000)
    return q, forward_many(arm, q)


def _in_limits(arm, rng, n):
    """``n`` postures uniform inside the arm's whole range (joint ranges and back limit)."""
    out = np.empty((0, 7))
    while len(out) < n:
        q = rng.uniform(arm.lower, arm.upper, (2 * n, 7))
        out = np.concatenate([out, q[arm.within_limits(q)]])
    return out[:n]


def _inside(arm, q_deg):
    return arm.within_limits(np.radians(q_deg), tol=1e-9)


# -- the round trip ---------------------------------------------------------------------------
def test_full_pose_round_trip(arm, random_postures):
    _, frames = random_postures
    batch = solve_many(arm, frames.grasp)
    assert batch.converged.mean() >= 0.995
    ok = batch.converged
    assert np.all(batch.position_error_m[ok] <= POSITION_TOL_M)
    assert np.all(batch.orientation_error_deg[ok] <= ORIENTATION_TOL_DEG)
    assert np.all(_inside(arm, batch.q))
    # The reported errors are true: recompute them from the joint angles.
    again = forward_many(arm, np.radians(batch.q))
    np.testing.assert_allclose(again.grasp[ok], frames.grasp[ok], atol=2e-4)


def test_axis_only_round_trip(arm, random_postures):
    _, frames = random_postures
    targets = [Target(g[:3, 3], axis=g[:3, 0]) for g in frames.grasp]
    batch = solve_many(arm, targets)
    assert batch.converged.mean() >= 0.995
    x = forward_many(arm, np.radians(batch.q)).grasp[:, :3, 0]
    angle = np.degrees(np.arccos(np.clip(np.sum(x * frames.grasp[:, :3, 0], -1), -1, 1)))
    assert np.all(angle[batch.converged] <= ORIENTATION_TOL_DEG)
    assert np.all(_inside(arm, batch.q))


def test_position_only_round_trip(arm, random_postures):
    _, frames = random_postures
    batch = solve_many(arm, frames.grasp[:, :3, 3].copy())
    assert batch.converged.mean() >= 0.995
    assert np.all(batch.position_error_m[batch.converged] <= POSITION_TOL_M)
    assert np.all(_inside(arm, batch.q))


def test_position_only_keeps_the_functional_wrist_where_it_can(arm):
    sol = solve(arm, Target([0.15, 0.45, -0.10]))
    assert sol.converged
    np.testing.assert_allclose(sol.q[4:], [0.0, -20.0, -10.0], atol=1e-9)


def test_solve_and_solve_many_agree(arm, random_postures):
    _, frames = random_postures
    batch = solve_many(arm, frames.grasp[:20])
    for i in range(20):
        np.testing.assert_allclose(solve(arm, Target.from_grasp(frames.grasp[i])).q,
                                   batch.q[i], atol=1e-9)


def _assert_same_solution(a, b):
    for name in ("q", "elbow", "wrist", "grasp", "hand2grasp"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=1e-12, err_msg=name)
    for name in ("position_error_m", "orientation_error_deg", "swivel_deg", "shortfall_m"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), abs=1e-12), name
    for name in ("converged", "joints_at_limit", "message", "iterations", "grasp_choice",
                 "note", "flip_code", "freedom_theta"):
        assert getattr(a, name) == getattr(b, name), name
    assert [s.name for s in a.stages] == [s.name for s in b.stages]
    for sa, sb in zip(a.stages, b.stages, strict=True):
        for name in ("q", "elbow", "wrist", "grasp_position"):
            np.testing.assert_allclose(getattr(sa, name), getattr(sb, name), atol=1e-12)
        assert sa.swivel_deg == pytest.approx(sb.swivel_deg, abs=1e-12)


@pytest.mark.parametrize("side", ["right", "left"])
def test_a_single_full_pose_solves_as_in_a_batch(random_postures, side):
    """solve() takes a shortcut for one full pose (one compiled call): every field of its
    Solution, every stage, equal to solve_many's, for reachable targets and for targets
    pushed out of reach (stage 4, a shortfall, joints at their limits), on either arm."""
    arm = Arm.preset("50M", side=side).with_grasp(transform(translation=[0.0, 0.0, 0.08]))
    _, frames = random_postures
    grasps = frames.grasp[:60].copy()
    if side == "left":
        grasps[:, :3, 3] = grasps[:, :3, 3] @ MIRROR_X
        grasps[:, :3, :3] = MIRROR_X @ grasps[:, :3, :3] @ MIRROR_X
    far = grasps[:20].copy()
    far[:, :3, 3] *= 1.6
    targets = [Target.from_grasp(g) for g in np.concatenate([grasps, far])]
    batch = solve_many(arm, targets)
    assert 0 < int(np.sum(~batch.converged)) < len(targets)
    for i, target in enumerate(targets):
        _assert_same_solution(solve(arm, target), batch[i])


# -- stage 1: the conventions pinned down ----------------------------------------------------
def test_equation_2_lands_5_to_12_cm_from_the_wrist_in_its_fitted_range(arm):
    """conventions.md: over R 30-55 cm, chi and psi within 40 deg, Eq. 2 with these conventions
    puts the wrist a median 8.7 cm from the target (flipped signs: 13-37 cm)."""
    rng = np.random.default_rng(7)
    r = rng.uniform(0.30, 0.55, 3000)
    chi, psi = np.radians(rng.uniform(-40, 40, (2, 3000)))
    wrist = np.stack([r * np.cos(psi) * np.sin(chi), r * np.cos(psi) * np.cos(chi),
                      r * np.sin(psi)], -1)
    arm30 = Arm.from_lengths(0.30, 0.30)
    up, fo, _ = sensorimotor_estimate(wrist)
    reached = arm30.upper_arm_m * up + arm30.forearm_m * fo
    err = np.linalg.norm(reached - wrist, axis=-1)
    assert 0.05 <= np.median(err) <= 0.12
    assert np.mean(reached[:, 2] - wrist[:, 2]) < -0.03  # mostly too low, as measured


def test_stage_1_over_the_round_trip_workspace():
    """pitfalls.md's arm (0.30 / 0.27 m, grasp 8 cm beyond the wrist) over 1,000 random
    in-limit postures: Eq. 2's wrist lands a median 5-12 cm from the target's wrist, over the
    whole workspace and inside Eq. 2's fitted range. (The 50M arm, 60 cm long, lands 12-13
    cm: Eq. 2 is in centimetres of its subjects' arms; docs/posture-engine.md.)"""
    arm = Arm.from_lengths(0.30, 0.27, hand2grasp=transform(translation=[0.0, 0.0, 0.08]))
    rng = np.random.default_rng(2026)
    frames = forward_many(arm, _in_limits(arm, rng, 1000))
    batch = solve_many(arm, frames.grasp)
    err = np.linalg.norm(batch.stage_wrist[0] - batch.wrist, axis=-1)
    assert 0.05 <= np.median(err) <= 0.12
    r_cm, chi, psi = spherical_coordinates(batch.wrist)
    fitted = (r_cm >= 30) & (r_cm <= 55) & (np.abs(chi) <= 40) & (np.abs(psi) <= 40)
    assert fitted.sum() > 50
    assert 0.05 <= np.median(err[fitted]) <= 0.12


def test_spherical_coordinates_use_atan2_behind_the_body():
    r, chi, psi = spherical_coordinates(np.array([[0.1, -0.3, 0.0], [0.0, 0.4, 0.4]]))
    assert chi[0] > 90  # behind and lateral: no branch cut folding it forward
    np.testing.assert_allclose(psi[1], 45.0)
    np.testing.assert_allclose(r[1], 100 * np.hypot(0.4, 0.4))


def test_final_posture_keeps_the_estimate_swivel_where_no_limit_intervenes(arm,
                                                                           random_postures):
    """Where the posture at the estimate's swivel (on the target's exact circle) is inside
    every limit (the joint ranges, the back limit), the final posture is that posture."""
    _, frames = random_postures
    batch = solve_many(arm, frames.grasp)
    free = []
    for i in np.flatnonzero(batch.converged):
        _, inside = swivel_postures(arm, frames.grasp[i], [batch.stage_swivel_deg[0, i]])
        if inside[0]:
            free.append(i)
    assert len(free) > 100
    estimate = batch.stage_swivel_deg[0, free]
    final = batch.swivel_deg[free]
    diff = (final - estimate + 180) % 360 - 180
    assert np.max(np.abs(diff)) < 1e-6


# -- stage 2: the humeral rotation repaired by the swivel -------------------------------------
def test_illegal_humeral_rotation_is_repaired_by_the_swivel_with_the_wrist_unmoved(arm):
    lo, hi = arm.lower_deg[HUMERAL], arm.upper_deg[HUMERAL]
    rng = np.random.default_rng(11)
    q = _in_limits(arm, rng, 400)
    batch = solve_many(arm, forward_many(arm, q).grasp)
    xi_est = batch.stage_q[0, :, HUMERAL]
    illegal = np.flatnonzero(((xi_est < lo) | (xi_est > hi)) & batch.converged)
    assert len(illegal) > 0, "no target with an illegal xi from Eq. 2 in the sample"
    for i in illegal:
        stage2 = batch[i].stage("humeral rotation check")
        assert lo - 1e-6 <= stage2.q[HUMERAL] <= hi + 1e-6
        # The wrist is where the target puts it, not where Eq. 2 put it.
        np.testing.assert_allclose(stage2.wrist, batch.wrist[i], atol=1e-9)
        # Only the swivel moved: the arm's joints 0-3 differ, the elbow flexion does not.
        assert stage2.q[3] == pytest.approx(batch[i].stage("wrist alignment").q[3])


# -- stage 3: the grasp modes -----------------------------------------------------------------
def test_cylindrical_grip_aligns_x_with_the_cylinder_axis():
    arm = Arm.preset("50M", grasp_mode="cylindrical", grasp_size_m=0.016)
    axis = np.array([0.0, 0.0, 1.0])  # a vertical handle, thumb up
    sol = solve(arm, Target([0.10, 0.42, -0.15], axis=axis))
    assert sol.converged
    x = sol.grasp[:3, 0]
    assert np.degrees(np.arccos(min(1.0, x @ axis))) < ORIENTATION_TOL_DEG
    assert np.linalg.norm(sol.grasp[:3, 3] - [0.10, 0.42, -0.15]) < POSITION_TOL_M
    assert [s.name for s in sol.stages] == list(STAGE_NAMES)
    # The estimate starts from the functional wrist.
    np.testing.assert_allclose(sol.stages[0].q[4:], [0.0, -20.0, -10.0])


def test_pad_to_pad_keeps_x_perpendicular_to_the_rod():
    arm = Arm.preset("50M", grasp_mode="pad_to_pad", grasp_size_m=0.006)
    rod = np.array([0.0, -1.0, 0.0])  # a knob's shaft pointing at the person
    sol = solve(arm, Target([0.05, 0.45, -0.05], perpendicular_to=rod))
    assert sol.converged
    assert abs(sol.grasp[:3, 0] @ rod) < np.sin(np.radians(ORIENTATION_TOL_DEG))
    assert np.linalg.norm(sol.grasp[:3, 3] - [0.05, 0.45, -0.05]) < POSITION_TOL_M


def _naturalness(arm, q_rad, swivel_rad, estimate_rad):
    """The documented cost of workbench.core.freedom, written out again in numpy: the swivel
    from the estimate, the wrist from functional, and the penalty in each joint's last 15 %
    of range (sqrt(9) at the limit)."""
    functional = np.radians([0.0, -20.0, -10.0])
    ds = (swivel_rad - estimate_rad + np.pi) % (2 * np.pi) - np.pi
    dw = (q_rad[..., 4:] - functional) / np.radians([45.0, 30.0, 10.0])
    zone = 0.15 * (arm.upper - arm.lower)
    gap = np.minimum(q_rad - arm.lower, arm.upper - q_rad)
    barrier = 3.0 * np.clip((zone - gap) / zone, 0.0, None)
    return (ds / np.radians(15.0)) ** 2 + np.sum(dw * dw, -1) + np.sum(barrier ** 2, -1)


def _estimate_swivel(arm, wrist):
    """Eq. 2's elbow (numpy, posture.sensorimotor_estimate) as a swivel angle about the
    shoulder-wrist axis: 0 at the lowest elbow, + laterally (docs/kinematics.md)."""
    upper_dir, _, _ = sensorimotor_estimate(wrist)
    n = wrist / np.linalg.norm(wrist, axis=-1, keepdims=True)
    low = np.array([0.0, 0.0, -1.0]) + n[..., 2:3] * n  # minus its component along n
    low /= np.linalg.norm(low, axis=-1, keepdims=True)
    lateral = np.cross(low, n)
    e = upper_dir * arm.upper_arm_m
    return np.arctan2(np.sum(e * lateral, -1), np.sum(e * low, -1))


def test_free_spin_is_the_most_natural_of_the_exact_solutions(arm):
    """Of every exact in-limit posture of an axis target (the spin about the axis every
    10 deg, the elbow swivel every 5 deg, each posture exact: ``swivel_postures``), the
    engine's choice is at least as natural by the documented cost (computed here again in
    numpy) as the best of them: the search finds the global optimum, not a nearby one."""
    rng = np.random.default_rng(4)
    # Targets a person holds with no joint in the last 15 % of its range, where the choice
    # of posture is what the cost is about: the global optimum within 2 %.
    middle = Arm.from_lengths(arm.upper_arm_m, arm.forearm_m, arm.hand2grasp,
                              lower=arm.lower + 0.15 * (arm.upper - arm.lower),
                              upper=arm.upper - 0.15 * (arm.upper - arm.lower))
    frames = forward_many(arm, _in_limits(middle, rng, 25))
    spins = np.radians(np.arange(0, 360, 10))
    swivels = np.arange(-180.0, 180.0, 5.0)
    for g in frames.grasp:
        chosen = solve(arm, Target(g[:3, 3], axis=g[:3, 0]))
        assert chosen.converged
        mine = _naturalness(arm, np.radians(chosen.q), np.radians(chosen.swivel_deg),
                            _estimate_swivel(arm, chosen.wrist))
        best = np.inf
        for s_ in spins:
            frame = g.copy()
            frame[:3, :3] = g[:3, :3] @ rot_x(s_)
            q_deg, inside = swivel_postures(arm, frame, swivels)
            if not inside.any():
                continue
            wrist = frame[:3, 3] - frame[:3, :3] @ arm.hand2grasp[:3, :3].T @ \
                arm.hand2grasp[:3, 3]
            cost = _naturalness(arm, np.radians(q_deg[inside]), np.radians(swivels[inside]),
                                _estimate_swivel(arm, wrist))
            best = min(best, float(np.min(cost)))
        assert np.isfinite(best)
        assert mine <= best + 0.02 * (1.0 + best), (mine, best)


# -- left and right ---------------------------------------------------------------------------
def test_left_and_right_solutions_are_mirror_images():
    right = Arm.preset("50M")
    left = right.with_side("left")
    rng = np.random.default_rng(8)
    q = _in_limits(right, rng, 50)
    frames = forward_many(right, q)
    for g in frames.grasp[:10]:
        t_right = Target(g[:3, 3], axis=g[:3, 0])
        sr, sl = solve(right, t_right), solve(left, t_right.mirrored())
        assert sr.converged and sl.converged
        np.testing.assert_allclose(sl.q, sr.q, atol=1e-7)
        np.testing.assert_allclose(sl.elbow, MIRROR_X @ sr.elbow, atol=1e-9)
        np.testing.assert_allclose(sl.grasp[:3, 0], MIRROR_X @ sr.grasp[:3, 0], atol=1e-9)
    # A full pose too.
    g = frames.grasp[20]
    sr, sl = solve(right, Target.from_grasp(g)), solve(left, Target.from_grasp(g).mirrored())
    np.testing.assert_allclose(sl.q, sr.q, atol=1e-7)
    np.testing.assert_allclose(sl.wrist, MIRROR_X @ sr.wrist, atol=1e-9)


# -- unreachable targets are results ----------------------------------------------------------
def test_out_of_reach_reports_its_shortfall(arm):
    target = np.array([0.1, 0.95, 0.0])
    sol = solve(arm, Target(target))
    assert not sol.converged
    grasp_reach = arm.reach_m + np.linalg.norm(arm.hand2grasp[:3, 3])
    expected = np.linalg.norm(target) - grasp_reach
    assert sol.shortfall_m == pytest.approx(expected, abs=0.01)
    assert "not reached" in sol.message and f"{sol.shortfall_m * 1000:.1f} mm" in sol.message
    assert _inside(arm, sol.q)
    assert sol.q[JOINT_NAMES.index("elbow_flexion")] < 2.0  # the arm stretched out


def test_beyond_the_joint_limits_names_the_joints(arm):
    # Straight behind the back, at shoulder height: needs far more than 60 deg extension.
    sol = solve(arm, Target([0.0, -0.45, 0.0]))
    assert not sol.converged
    assert sol.shortfall_m > 0.05
    assert "shoulder_flexion" in sol.joints_at_limit
    assert _inside(arm, sol.q)


def test_full_pose_with_an_impossible_wrist_is_flagged(arm):
    # Reachable position, but the hand turned palm-up and bent back beyond every limit.
    rot = rot_z(np.pi) @ rot_x(-np.pi / 2)
    sol = solve(arm, Target([0.1, 0.4, -0.1], rotation=rot))
    assert not sol.converged or sol.orientation_error_deg <= ORIENTATION_TOL_DEG
    assert _inside(arm, sol.q)


# -- the boundary ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"position": [0.1, np.nan, 0.0]}, "position: must be finite"),
        ({"position": [0.1, 0.3]}, "position: expected shape"),
        ({"position": [0.1, 0.3, 0.0], "axis": [0, 0, 0]}, "axis: must be a non-zero vector"),
        ({"position": [0.1, 0.3, 0.0], "axis": [0, 0, 1], "perpendicular_to": [1, 0, 0]},
         "at most one"),
        ({"position": [0.1, 0.3, 0.0], "rotation": np.ones((3, 3))}, "rotation matrix"),
        ({"position": "here"}, "position: expected numbers"),
    ],
)
def test_bad_targets_are_named(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Target(**kwargs)


def test_solve_many_names_the_bad_target(arm):
    with pytest.raises(ValueError, match=r"targets\[1\]"):
        solve_many(arm, [Target([0.1, 0.4, 0.0]), [0.0, np.inf, 0.0]])


def test_empty_batch(arm):
    assert len(solve_many(arm, [])) == 0
