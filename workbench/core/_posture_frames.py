"""Where right-arm-frame postures put the arm, many at a time (compiled, through ``swivel``):
the elbow, wrist and grasp frames of each posture, the elbow's swivel angle about a point,
the hand with its fingers curled as a grasp's freedom chose, and the errors of postures for
their targets. What the posture engine and the candidates report of a posture (metres,
degrees).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from workbench.core import freedom as _freedom
from workbench.core import swivel
from workbench.core.arm import Arm
from workbench.core.kinematics import mirror_poses
from workbench.core.transforms import MIRROR_X, rot_x

if TYPE_CHECKING:
    from workbench.core.targets import _TargetArrays


def _swivel_deg(elbow: np.ndarray, point: np.ndarray) -> np.ndarray:
    out = np.empty(len(elbow))
    swivel.swivel_angle_batch(np.ascontiguousarray(elbow), np.ascontiguousarray(point), out)
    return np.degrees(out)


def _flexed_hand2grasp(arm: Arm, theta: np.ndarray, pivot: np.ndarray) -> np.ndarray:
    """(m, 4, 4) hand-to-grasp transforms with the fingers curled by ``theta[:, FLEX]``
    (``freedom_search._hand_grasp``): the arm's own where a target leaves them as modelled."""
    m = len(theta)
    out = np.broadcast_to(arm.hand2grasp, (m, 4, 4)).copy()
    flex = np.nan_to_num(theta[:, _freedom.FLEX]) if m else np.zeros(0)
    bent = np.flatnonzero(flex != 0.0)
    if len(bent):
        rx = rot_x(flex[bent])  # (k, 3, 3)
        out[bent, :3, :3] = rx @ arm.hand2grasp[:3, :3]
        lever = arm.hand2grasp[:3, 3] - pivot[bent]
        out[bent, :3, 3] = np.einsum("kij,kj->ki", rx, lever) + pivot[bent]
    return out


def _forward_points(arm: Arm, q: np.ndarray, hand2grasp: np.ndarray | None = None):
    """Elbow, wrist and grasp frame of right-frame postures ``(m, 7)`` (compiled); with
    ``hand2grasp`` (m, 4, 4) each posture's own (fingers curled by a grasp's freedom)."""
    m = len(q)
    elbow, wrist, grasp = np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 4, 4))
    if hand2grasp is None or (hand2grasp == arm.hand2grasp).all():  # the arm's own hand
        swivel.forward_batch(arm.kernel, np.ascontiguousarray(q), elbow, wrist, grasp)
        return elbow, wrist, grasp
    swivel.forward_batch(arm.kernel.bare_hand(), np.ascontiguousarray(q), elbow, wrist,
                         grasp)  # the hand frames
    return elbow, wrist, grasp @ hand2grasp


def arm_frames(arm: Arm, q: np.ndarray, hand: bool = True):
    """Elbow, wrist ``(m, 3)`` and the hand's (or, ``hand=False``, the grasp's) frames
    ``(m, 4, 4)`` of postures ``q`` (``(m, 7)``, radians) in the arm's own shoulder frame, as
    ``kinematics.forward_many`` gives them (mirrored for a left arm), compiled: for the
    collision and reach tests of many candidate postures."""
    m = len(q)
    elbow, wrist, frames = np.empty((m, 3)), np.empty((m, 3)), np.empty((m, 4, 4))
    kernel = arm.kernel.bare_hand() if hand else arm.kernel
    swivel.forward_batch(kernel, np.ascontiguousarray(q, dtype=float), elbow, wrist, frames)
    if arm.side == "left":
        return elbow @ MIRROR_X, wrist @ MIRROR_X, mirror_poses(frames)
    return elbow, wrist, frames


def _check(arm: Arm, q: np.ndarray, t: _TargetArrays, hand2grasp: np.ndarray | None = None):
    """Position (m) and orientation (deg) errors of right-frame postures for their targets."""
    _, _, grasp = _forward_points(arm, q, hand2grasp)
    n = len(q)
    pos_err, ori_err = np.empty(n), np.empty(n)
    swivel.task_errors_batch(t.kind, t.position, t.rotation, t.vector, grasp, pos_err, ori_err)
    return pos_err, np.degrees(ori_err), grasp
