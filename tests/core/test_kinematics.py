"""Forward kinematics: the conventions of docs/kinematics.md, checked joint by joint."""

import numpy as np
import pytest

from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.kinematics import _forward_right, forward, forward_many, jacobian
from workbench.core.transforms import MIRROR_X, transform

LU, LF = 0.30, 0.27


@pytest.fixture
def arm():
    return Arm.from_lengths(LU, LF, hand2grasp=transform(translation=[0.0, -0.02, 0.07]))


def q_deg(**angles):
    q = np.zeros(7)
    for name, value in angles.items():
        q[JOINT_NAMES.index(name)] = np.radians(value)
    return q


def test_zero_posture_hangs_with_thumb_forward(arm):
    f = forward(arm, np.zeros(7))
    np.testing.assert_allclose(f.elbow, [0, 0, -LU], atol=1e-12)
    np.testing.assert_allclose(f.wrist, [0, 0, -LU - LF], atol=1e-12)
    hand = f.hand[:3, :3]
    np.testing.assert_allclose(hand[:, 0], [0, 1, 0], atol=1e-12)  # radial: thumb forward
    np.testing.assert_allclose(hand[:, 1], [1, 0, 0], atol=1e-12)  # dorsal: lateral
    np.testing.assert_allclose(hand[:, 2], [0, 0, -1], atol=1e-12)  # distal: down


@pytest.mark.parametrize(
    ("angles", "elbow_dir", "wrist_dir"),
    [
        ({"shoulder_flexion": 90}, [0, 1, 0], [0, 1, 0]),
        ({"shoulder_abduction": 90}, [1, 0, 0], [1, 0, 0]),
        ({"shoulder_flexion": -30}, [0, -0.5, -np.sqrt(3) / 2], None),
        ({"elbow_flexion": 90}, [0, 0, -1], [0, 1, 0]),
        ({"elbow_flexion": 90, "humeral_rotation": 90}, [0, 0, -1], [-1, 0, 0]),
    ],
)
def test_arm_joints_move_as_named(arm, angles, elbow_dir, wrist_dir):
    f = forward(arm, q_deg(**angles))
    np.testing.assert_allclose(f.elbow / LU, elbow_dir, atol=1e-12)
    if wrist_dir is not None:
        np.testing.assert_allclose((f.wrist - f.elbow) / LF, wrist_dir, atol=1e-12)


def test_wrist_joints_move_as_named(arm):
    rest = forward(arm, np.zeros(7)).hand[:3, :3]
    # Pronation turns the thumb medially (towards -x) about the forearm.
    pron = forward(arm, q_deg(forearm_pronation=90)).hand[:3, :3]
    np.testing.assert_allclose(pron[:, 0], [-1, 0, 0], atol=1e-12)
    # Flexion bends the fingers towards the palm (palm faces -x at rest).
    flex = forward(arm, q_deg(wrist_flexion=90)).hand[:3, :3]
    np.testing.assert_allclose(flex[:, 2], [-1, 0, 0], atol=1e-12)
    # Radial deviation (abduction, positive) tilts the fingers towards the thumb (+y).
    rad = forward(arm, q_deg(wrist_abduction=30)).hand[:3, :3]
    assert rad[1, 2] > 0.49 and np.isclose(rad[:, 2] @ rest[:, 2], np.cos(np.radians(30)))


def test_grasp_frame_is_hand_times_hand2grasp(arm):
    q = np.radians([30, 10, -20, 60, 15, -10, 5])
    f = forward(arm, q)
    np.testing.assert_allclose(f.grasp, f.hand @ arm.hand2grasp, atol=1e-12)
    np.testing.assert_allclose(f.grasp_position, f.wrist + f.hand[:3, :3] @ [0, -0.02, 0.07])


def test_batch_equals_single(arm):
    rng = np.random.default_rng(3)
    q = rng.uniform(arm.lower, arm.upper, (20, 7))
    batch = forward_many(arm, q)
    for i in range(20):
        np.testing.assert_allclose(batch.grasp[i], forward(arm, q[i]).grasp, atol=1e-12)


def test_left_arm_is_the_mirror_image(arm):
    left = arm.with_side("left")
    q = np.radians([40, 20, 10, 70, 30, -15, 10])
    fr, fl = forward(arm, q), forward(left, q)
    np.testing.assert_allclose(fl.elbow, MIRROR_X @ fr.elbow, atol=1e-12)
    np.testing.assert_allclose(fl.grasp_position, MIRROR_X @ fr.grasp_position, atol=1e-12)
    # Both hands' x-axes point to the thumb: mirrored directions, frames right-handed.
    np.testing.assert_allclose(fl.grasp[:3, 0], MIRROR_X @ fr.grasp[:3, 0], atol=1e-12)
    assert np.isclose(np.linalg.det(fl.grasp[:3, :3]), 1.0)


def test_jacobian_matches_finite_differences(arm):
    rng = np.random.default_rng(5)
    for q in rng.uniform(arm.lower, arm.upper, (5, 7)):
        jac = jacobian(arm, q)
        f0 = _forward_right(arm, q)
        eps = 1e-7
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = eps
            f1 = _forward_right(arm, q + dq)
            np.testing.assert_allclose((f1.grasp[:3, 3] - f0.grasp[:3, 3]) / eps, jac[:3, j],
                                       atol=2e-6)
            drot = (f1.grasp[:3, :3] - f0.grasp[:3, :3]) / eps @ f0.grasp[:3, :3].T
            np.testing.assert_allclose([drot[2, 1], drot[0, 2], drot[1, 0]], jac[3:, j],
                                       atol=2e-6)


def test_bad_input_is_named(arm):
    with pytest.raises(ValueError, match="7 joint angles"):
        forward(arm, np.zeros(6))
    with pytest.raises(ValueError, match="finite"):
        forward(arm, [0, 0, np.nan, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="upper_arm_m"):
        Arm.from_lengths(-0.3, 0.27)
    with pytest.raises(ValueError, match="side"):
        Arm.from_lengths(0.3, 0.27, side="middle")
    with pytest.raises(ValueError, match="metres expected"):
        Arm.from_lengths(300.0, 270.0)


def test_presets_use_the_anthropometry():
    small, large = Arm.preset("5F"), Arm.preset("95M")
    assert small.upper_arm_m < large.upper_arm_m and small.forearm_m < large.forearm_m
    assert small.name == "5F" and large.name == "95M"
    # Range of motion is not scaled with body size.
    np.testing.assert_array_equal(small.lower, large.lower)
    with pytest.raises(ValueError, match="99X"):
        Arm.preset("99X")


# -- each equation once: the compiled kernels pinned to the numpy reference ----------------
def _random_postures(n=200, seed=12):
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, (n, 7))


def test_the_compiled_chain_equals_the_numpy_reference(arm):
    """forward_batch, _segment_rotations, _grasp_point and _chain (the kernels' forward
    kinematics) against _forward_right on random postures, any angles."""
    from workbench.core import swivel

    q = _random_postures()
    ref = _forward_right(arm, q)
    kernel = arm.kernel
    elbow, wrist, grasp = np.empty((len(q), 3)), np.empty((len(q), 3)), np.empty((len(q), 4, 4))
    swivel.forward_batch(kernel, q, elbow, wrist, grasp)
    np.testing.assert_allclose(elbow, ref.elbow, atol=1e-12)
    np.testing.assert_allclose(wrist, ref.wrist, atol=1e-12)
    np.testing.assert_allclose(grasp, ref.grasp, atol=1e-12)
    jac = np.empty((6, 7))
    for i in range(0, len(q), 10):
        sh, fore, hand = swivel._segment_rotations(q[i])
        np.testing.assert_allclose(sh, ref.upper_arm[i], atol=1e-12)
        np.testing.assert_allclose(fore, ref.forearm[i], atol=1e-12)
        np.testing.assert_allclose(hand, ref.hand[i, :3, :3], atol=1e-12)
        tip, wrist_i = swivel._grasp_point(q[i], kernel)
        np.testing.assert_allclose(tip, ref.grasp[i, :3, 3], atol=1e-12)
        np.testing.assert_allclose(wrist_i, ref.wrist[i], atol=1e-12)
        np.testing.assert_allclose(swivel._grasp_rotation(q[i], kernel.hand2grasp_rotation),
                                   ref.grasp[i, :3, :3], atol=1e-12)
        tip, rot = swivel._chain(q[i], kernel, jac)
        np.testing.assert_allclose(tip, ref.grasp[i, :3, 3], atol=1e-12)
        np.testing.assert_allclose(rot, ref.grasp[i, :3, :3], atol=1e-12)
        np.testing.assert_allclose(jac, jacobian(arm, q[i]), atol=1e-10)


def test_the_compiled_equation_2_equals_the_numpy_reference(arm):
    """swivel._estimate (stage 1 in every solve) against posture.sensorimotor_estimate on
    random wrists in and around the reach: the same elbow, and a posture whose upper arm
    and forearm point as Eq. 2 says."""
    from workbench.core import posture, swivel

    rng = np.random.default_rng(3)
    wrists = rng.uniform(-0.6, 0.6, (300, 3))
    upper_dir, fore_dir, _ = posture.sensorimotor_estimate(wrists)
    lu, functional = arm.kernel.upper_arm_m, arm.kernel.functional_wrist
    q = np.empty(7)
    for w, up, fo in zip(wrists, upper_dir, fore_dir, strict=True):
        elbow = swivel._estimate(w, lu, functional, q)
        np.testing.assert_allclose(elbow, lu * up, atol=1e-12)
        frames = _forward_right(arm, q)
        np.testing.assert_allclose(frames.elbow, lu * up, atol=1e-9)
        np.testing.assert_allclose(-frames.forearm[:, 2], fo, atol=1e-9)  # elbow to wrist
