"""Forward kinematics and the Jacobian of the 7-DOF arm (docs/kinematics.md).

Everything is computed for the right arm in its shoulder frame; a left arm's results are
mirrored on the way out (positions ``M p``, rotations ``M R D``), so the joint angles of a
left posture are those of its right-arm mirror image.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from workbench.core.arm import Arm
from workbench.core.transforms import MIRROR_X, rot_x, rot_y, rot_z

__all__ = [
    "FOREARM2HAND",
    "Frames",
    "forward",
    "forward_many",
    "jacobian",
    "mirror_rotation",
    "shoulder_rotation",
    "wrist_rotation",
]

#: Forearm frame -> hand frame at zero wrist angles: hand x radial (forearm y), hand y dorsal
#: (forearm x, lateral at rest), hand z distal (forearm -z).
FOREARM2HAND = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FOREARM2HAND.setflags(write=False)

#: The hand-axis flip that keeps the left hand's frame right-handed (x radial, z distal).
_FLIP_Y = np.diag([1.0, -1.0, 1.0])


def mirror_rotation(rot: np.ndarray) -> np.ndarray:
    """A right-arm rotation as the left arm's (and back): ``M R D`` (docs/kinematics.md)."""
    return MIRROR_X @ rot @ _FLIP_Y


def shoulder_rotation(q: np.ndarray) -> np.ndarray:
    """Upper-arm frame in the shoulder frame, ``Rx(q0) Ry(-q1) Rz(q2)``, ``(..., 3, 3)``."""
    return rot_x(q[..., 0]) @ rot_y(-q[..., 1]) @ rot_z(q[..., 2])


def wrist_rotation(q_wrist: np.ndarray) -> np.ndarray:
    """Hand frame in the zero-wrist hand frame, ``Rz(-q4) Rx(q5) Ry(q6)``, ``(..., 3, 3)``."""
    return rot_z(-q_wrist[..., 0]) @ rot_x(q_wrist[..., 1]) @ rot_y(q_wrist[..., 2])


@dataclass(frozen=True)
class Frames:
    """Joint positions and frames of a posture, in the arm's shoulder frame (metres).

    Single postures hold ``(3,)`` points and ``(4, 4)`` frames; batches add a leading axis.
    """

    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    upper_arm: np.ndarray  # rotation of the upper-arm frame
    forearm: np.ndarray  # rotation of the forearm frame
    hand: np.ndarray  # 4x4 hand frame (origin at the wrist)
    grasp: np.ndarray  # 4x4 grasp frame

    @property
    def grasp_position(self) -> np.ndarray:
        return self.grasp[..., :3, 3]


def _forward_right(arm: Arm, q: np.ndarray) -> Frames:
    """The chain of docs/kinematics.md in the right-arm frame, in numpy: the documented
    reference. The compiled kernels write it for speed (``swivel._segment_rotations``,
    ``swivel.forward_batch``, ``swivel._chain`` with its Jacobian); ``tests/core/
    test_kinematics.py`` pins each equal to this on random postures."""
    lu, lf = arm.upper_arm_m, arm.forearm_m
    upper_arm = shoulder_rotation(q)
    forearm = upper_arm @ rot_x(q[..., 3])
    elbow = -lu * upper_arm[..., :, 2]
    wrist = elbow - lf * forearm[..., :, 2]
    hand_rot = forearm @ FOREARM2HAND @ wrist_rotation(q[..., 4:])
    hand = np.zeros((*q.shape[:-1], 4, 4))
    hand[..., :3, :3] = hand_rot
    hand[..., :3, 3] = wrist
    hand[..., 3, 3] = 1.0
    grasp = hand @ arm.hand2grasp
    shoulder = np.zeros_like(wrist)
    return Frames(shoulder, elbow, wrist, upper_arm, forearm, hand, grasp)


def mirror_poses(t: np.ndarray) -> np.ndarray:
    """Right-arm 4x4 poses ``(..., 4, 4)`` (a hand or grasp frame) as the left arm's (and
    back): the rotation by :func:`mirror_rotation`, the position through ``MIRROR_X``."""
    out = t.copy()
    out[..., :3, :3] = mirror_rotation(t[..., :3, :3])
    out[..., :3, 3] = t[..., :3, 3] @ MIRROR_X
    return out


def _mirror_frames(f: Frames) -> Frames:
    return Frames(
        f.shoulder, f.elbow @ MIRROR_X, f.wrist @ MIRROR_X,
        MIRROR_X @ f.upper_arm @ MIRROR_X, MIRROR_X @ f.forearm @ MIRROR_X,
        mirror_poses(f.hand), mirror_poses(f.grasp),
    )


def forward_many(arm: Arm, q: np.ndarray) -> Frames:
    """Frames of many postures; ``q`` is ``(n, 7)`` joint angles in **radians**."""
    q = np.asarray(q, dtype=float)
    if q.ndim != 2 or q.shape[1] != 7:
        raise ValueError(f"q: expected shape (n, 7) in radians, got {q.shape}")
    frames = _forward_right(arm, q)
    return _mirror_frames(frames) if arm.side == "left" else frames


def forward(arm: Arm, q) -> Frames:
    """Frames of one posture; ``q`` is 7 joint angles in **radians** (``JOINT_NAMES`` order)."""
    q = np.asarray(q, dtype=float)
    if q.shape != (7,):
        raise ValueError(f"q: expected 7 joint angles in radians, got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"q: joint angles must be finite, got {q.tolist()}")
    frames = _forward_right(arm, q)
    return _mirror_frames(frames) if arm.side == "left" else frames


def joint_axes(frames: Frames, q: np.ndarray) -> np.ndarray:
    """Unit rotation axes of the 7 joints in the (right-arm) shoulder frame, ``(..., 7, 3)``."""
    n = q.shape[:-1]
    axes = np.empty((*n, 7, 3))
    axes[..., 0, :] = (1.0, 0.0, 0.0)
    rx0 = rot_x(q[..., 0])
    axes[..., 1, :] = -rx0[..., :, 1]
    axes[..., 2, :] = frames.upper_arm[..., :, 2]
    axes[..., 3, :] = frames.upper_arm[..., :, 0]
    hand0 = frames.forearm @ FOREARM2HAND
    axes[..., 4, :] = frames.forearm[..., :, 2]
    after_pronation = hand0 @ rot_z(-q[..., 4])
    axes[..., 5, :] = after_pronation[..., :, 0]
    axes[..., 6, :] = (after_pronation @ rot_x(q[..., 5]))[..., :, 1]
    return axes


def jacobian(arm: Arm, q: np.ndarray, frames: Frames | None = None) -> np.ndarray:
    """Geometric Jacobian ``(6, 7)`` of the grasp frame: rows 0-2 linear velocity, 3-5 angular.

    It is expressed in the right-arm shoulder frame (the engine's internal frame; a left arm's
    angles are solved on its mirror image). ``q`` in radians; stacks ``(..., 7)`` allowed.
    """
    q = np.asarray(q, dtype=float)
    if frames is None:
        frames = _forward_right(arm, q)
    axes = joint_axes(frames, q)
    origins = np.empty_like(axes)
    origins[..., 0:3, :] = 0.0
    origins[..., 3, :] = frames.elbow
    origins[..., 4:7, :] = frames.wrist[..., None, :]
    tip = frames.grasp[..., :3, 3]
    linear = np.cross(axes, tip[..., None, :] - origins)
    return np.concatenate([np.swapaxes(linear, -1, -2), np.swapaxes(axes, -1, -2)], axis=-2)
