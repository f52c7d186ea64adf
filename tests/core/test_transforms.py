"""The validators every value goes through: their rule written out against numpy's."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from workbench.core.transforms import ROTATION_TOL, check_rotation


def _allclose_rule(rot, tol=ROTATION_TOL):
    """The documented rule, by numpy: orthonormal within tol, determinant +1."""
    return np.allclose(rot @ rot.T, np.eye(3), atol=tol) and np.linalg.det(rot) > 0


@pytest.mark.parametrize("scale", [0.0, 1e-7, 3e-7, 1e-6, 3e-6, 1e-5, 1e-3])
def test_check_rotation_follows_the_allclose_rule(scale):
    """Rotations disturbed by noise of every size around the tolerance, and their mirror
    images: accepted exactly when np.allclose and np.linalg.det say so."""
    rng = np.random.default_rng(int(scale * 1e9) + 1)
    for rot in Rotation.random(200, random_state=rng).as_matrix():
        for candidate in (rot + rng.normal(scale=scale, size=(3, 3)),
                          np.diag([-1.0, 1.0, 1.0]) @ rot):
            ok = _allclose_rule(candidate)
            if ok:
                np.testing.assert_array_equal(check_rotation(candidate, "r"), candidate)
            else:
                with pytest.raises(ValueError, match=r"^r: must be"):
                    check_rotation(candidate, "r")
