"""Rotation and rigid-transform helpers over numpy arrays, and checks at the boundary.

Frames are named ``A2B`` (a transform taking coordinates in frame A to frame B), as
pytransform3d does. Every function accepts a single item or a stack ``(..., 3, 3)``.
"""

from __future__ import annotations

import numbers
from decimal import Decimal

import numpy as np

__all__ = [
    "MIRROR_X",
    "ROTATION_TOL",
    "check_finite",
    "check_rotation",
    "check_transform",
    "check_unit_vector",
    "frame_from_two_vectors",
    "is_number",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_about",
    "rotation_angle",
    "skew",
    "transform",
]

#: Reflection of the x-axis: maps a right-arm posture onto the left arm (docs/kinematics.md).
MIRROR_X = np.diag([-1.0, 1.0, 1.0])
_IDENTITY = np.eye(3)


#: How far a rotation matrix ``R`` may be from orthonormal, for every check of a rotation or
#: a rigid transform: ``np.allclose(R @ R.T, I, atol=ROTATION_TOL)`` (numpy's relative 1e-5
#: adds to it on the diagonal). A rotation written to seven significant digits (a file, a
#: CAD export) passes; a scale of 1.0001 or a shear of 1e-4 does not.
ROTATION_TOL = 1e-6


def is_number(value) -> bool:
    """Whether ``value`` is a real number: an int, a float, a numpy scalar or a Decimal (the
    layout reader's exact numbers), but not a bool, which Python counts as 1 and a person
    never means as a size. Finiteness is the caller's to check: its message says which."""
    return isinstance(value, numbers.Real | Decimal) and not isinstance(value, bool | np.bool_)


def check_finite(value, name: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Coerce ``value`` to a float array, raising a ValueError naming ``name`` if it is bad."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected numbers, got {value!r}") from None
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: must be finite, got {np.array2string(arr, precision=4)}")
    return arr


def check_unit_vector(value, name: str) -> np.ndarray:
    """A finite, non-zero 3-vector, returned normalised."""
    v = check_finite(value, name, (3,))
    # Scaled by the largest component first: the squares of 1e200 overflow, of 1e-200 vanish.
    largest = float(np.abs(v).max())
    unit = v / largest if largest > 0.0 else v
    norm = largest * float(np.linalg.norm(unit))
    if norm < 1e-9:
        raise ValueError(f"{name}: must be a non-zero vector, got {v.tolist()}")
    return unit / float(np.linalg.norm(unit))


def _is_orthonormal(rot: np.ndarray, tol: float) -> bool:
    """``np.allclose(rot @ rot.T, I, atol=tol)`` written out (numpy's relative 1e-5 on the
    diagonal): it runs for every target of every solve, and allclose's generality cost
    20 us of a 60 us solve."""
    return bool((np.abs(rot @ rot.T - _IDENTITY) <= tol + 1e-5 * _IDENTITY).all())


def _mirrors(rot: np.ndarray) -> bool:
    """An orthonormal matrix of determinant -1: a reflection, which turns faces inside out."""
    (a, b, c), (d, e, f), (g, h, i) = rot.tolist()
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g) < 0.0


def check_rotation(value, name: str, tol: float = ROTATION_TOL) -> np.ndarray:
    """A proper 3x3 rotation matrix: finite, orthonormal within ``tol``, determinant +1."""
    rot = check_finite(value, name, (3, 3))
    if not _is_orthonormal(rot, tol):
        raise ValueError(f"{name}: must be orthonormal (a rotation matrix)")
    if _mirrors(rot):
        raise ValueError(f"{name}: must be a proper rotation (determinant +1), got a reflection")
    return rot


def check_transform(value, name: str, tol: float = ROTATION_TOL) -> np.ndarray:
    """A 4x4 rigid transform, as a new float array: finite, last row exactly (0, 0, 0, 1), its
    rotation part a proper rotation (orthonormal within ``tol``, determinant +1).

    Rigid, because scale belongs to a mesh's ``units`` and a mirror would turn its faces inside
    out. The last row is compared exactly: every transform the workbench builds has it so
    (:func:`transform`, products of such, the transposed inverses of ``scene`` and
    ``io.geometry``), and a row that is only close says the matrix is not one of them.
    """
    try:
        t = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a 4x4 rigid transform of numbers") from None
    if t.shape != (4, 4):
        raise ValueError(f"{name}: expected a 4x4 rigid transform, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ValueError(f"{name}: must be finite")
    if not np.array_equal(t[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"{name}: last row must be (0, 0, 0, 1), got {t[3].tolist()}")
    rot = t[:3, :3]
    if not _is_orthonormal(rot, tol):
        raise ValueError(f"{name}: rotation part must be a proper rotation, orthonormal (a "
                         "rigid transform neither scales nor shears)")
    if _mirrors(rot):
        raise ValueError(f"{name}: rotation part must be a proper rotation, not a mirror "
                         "(determinant -1)")
    return t


def _elementary(angle, i: int, j: int) -> np.ndarray:
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros((*a.shape, 3, 3))
    k = 3 - i - j
    out[..., k, k] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def rot_x(angle) -> np.ndarray:
    """Rotation about x by ``angle`` (radians); a stack for an array of angles."""
    return _elementary(angle, 1, 2)


def rot_y(angle) -> np.ndarray:
    """Rotation about y by ``angle`` (radians)."""
    return _elementary(angle, 2, 0)


def rot_z(angle) -> np.ndarray:
    """Rotation about z by ``angle`` (radians)."""
    return _elementary(angle, 0, 1)


def skew(v) -> np.ndarray:
    """The cross-product matrix ``[v]x`` of ``(..., 3)`` vectors, so ``skew(a) @ b == a x b``."""
    v = np.asarray(v, dtype=float)
    out = np.zeros((*v.shape[:-1], 3, 3))
    out[..., 0, 1] = -v[..., 2]
    out[..., 0, 2] = v[..., 1]
    out[..., 1, 0] = v[..., 2]
    out[..., 1, 2] = -v[..., 0]
    out[..., 2, 0] = -v[..., 1]
    out[..., 2, 1] = v[..., 0]
    return out


def rotation_about(axis, angle) -> np.ndarray:
    """Rodrigues' rotation by ``angle`` about the unit ``axis`` (both may be stacked)."""
    k = np.asarray(axis, dtype=float)
    a = np.asarray(angle, dtype=float)[..., None, None]
    kk = k[..., :, None] * k[..., None, :]
    return np.cos(a) * np.eye(3) + np.sin(a) * skew(k) + (1.0 - np.cos(a)) * kk


def transform(rotation=None, translation=None) -> np.ndarray:
    """A 4x4 transform from a rotation and a translation (either may be omitted)."""
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = rotation
    if translation is not None:
        t[:3, 3] = translation
    return t


def rotation_angle(rot_a, rot_b) -> np.ndarray:
    """The angle (radians) of the rotation taking ``rot_a`` to ``rot_b`` (stacks allowed)."""
    rel = np.einsum("...ji,...jk->...ik", rot_a, rot_b)
    trace = np.trace(rel, axis1=-2, axis2=-1)
    # acos of the trace loses precision near zero: use atan2 of the skew part's norm.
    sk = np.stack(
        [rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0],
         rel[..., 1, 0] - rel[..., 0, 1]],
        axis=-1,
    )
    return np.arctan2(0.5 * np.linalg.norm(sk, axis=-1), 0.5 * (trace - 1.0))


def frame_from_two_vectors(primary, secondary) -> np.ndarray:
    """Orthonormal frames whose first column is ``primary`` and whose second lies in the plane
    of ``primary`` and ``secondary`` (towards ``secondary``); ``(..., 3)`` in, ``(..., 3, 3)`` out.

    Aligning two such frames rotates one pair of vectors onto another: the engine uses it to
    place the arm so that the wrist and the elbow land where the swivel circle puts them.
    """
    u1 = primary / np.linalg.norm(primary, axis=-1, keepdims=True)
    s = secondary - np.sum(secondary * u1, axis=-1, keepdims=True) * u1
    u2 = s / np.linalg.norm(s, axis=-1, keepdims=True)
    u3 = np.cross(u1, u2)
    return np.stack([u1, u2, u3], axis=-1)
