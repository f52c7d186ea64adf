"""A motion's next step judged in one compiled pass (``swivel_steps``), pinned to the Python
reference it replaces: the swivel family of ``swivel_postures``, the grasp held as the
forward kinematics has it, the jump from the step before and ``joint_limit_severity``."""

from __future__ import annotations

import numpy as np
import pytest

from workbench.core.arm import Arm
from workbench.core.checks import Settings, joint_limit_severity
from workbench.core.kinematics import forward_many
from workbench.core.motion import _REACH_TOL_DEG, _REACH_TOL_M, JUMP_DEG, _bands
from workbench.core.posture import swivel_postures
from workbench.core.swivel_steps import NOT_A_CANDIDATE, swivel_steps
from workbench.core.transforms import rotation_angle


def _reference(arm: Arm, grasp, swivels_deg, previous_deg, settings: Settings):
    """Each posture's severity, or NOT_A_CANDIDATE, by the slower numpy path."""
    q, inside = swivel_postures(arm, grasp, swivels_deg)
    held = forward_many(arm, np.radians(q)).grasp
    turned = rotation_angle(held[:, :3, :3], np.broadcast_to(grasp[:3, :3], (len(q), 3, 3)))
    reach = (np.linalg.norm(held[:, :3, 3] - grasp[:3, 3], axis=1) <= _REACH_TOL_M) & (
        np.degrees(turned) <= _REACH_TOL_DEG)
    jump = np.max(np.abs((q - previous_deg + 180.0) % 360.0 - 180.0), axis=1) <= JUMP_DEG
    severity = joint_limit_severity(q, arm, settings)
    return q, np.where(inside & reach & jump, severity, NOT_A_CANDIDATE)


@pytest.mark.parametrize("side", ["right", "left"])
def test_one_pass_judges_a_grasps_swivel_family_as_the_reference_does(side):
    rng = np.random.default_rng(11)
    arm = Arm.preset("50M", side=side, grasp_mode="pad_to_pad", grasp_size_m=0.02)
    settings = Settings()
    q0 = rng.uniform(arm.lower, arm.upper, (60, 7))
    grasps = forward_many(arm, q0).grasp
    seen = []
    for grasp, q in zip(grasps, q0, strict=True):
        swivels = rng.uniform(-180.0, 180.0, 25)
        previous = np.degrees(q) + rng.normal(0.0, 20.0, 7)
        got_q, got = swivel_steps(arm, grasp, swivels, previous, JUMP_DEG, _REACH_TOL_M,
                                  _REACH_TOL_DEG, _bands(settings))
        want_q, want = _reference(arm, grasp, swivels, previous, settings)
        np.testing.assert_allclose(got_q, want_q, atol=1e-9)
        np.testing.assert_array_equal(got, want)
        # Without continuity asked, only the jump is left out.
        _, free = swivel_steps(arm, grasp, swivels, None, JUMP_DEG, _REACH_TOL_M,
                               _REACH_TOL_DEG, _bands(settings))
        assert np.all((free != NOT_A_CANDIDATE) >= (got != NOT_A_CANDIDATE))
        seen.extend(got.tolist())
    # The draw exercises every outcome: no candidate, clear, near a limit, at one.
    assert set(seen) == {NOT_A_CANDIDATE, 0, 1, 2}
