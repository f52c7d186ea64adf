"""Geometric primitives for product controls (fitting them to picked mesh patches is
:mod:`workbench.core.fitting`'s).

The seed paper (Kondo, section 3) classifies the local geometry to be grasped into a simple
primitive "characterized by some information about size and at most one orientation
vector": the primitive's centre places the arm, its orientation vector turns the wrist and its
size sets the hand-to-grasp offset (``workbench.core.grasps``). A designer picks a part or a
patch of faces on a CAD mesh; :func:`workbench.core.fitting.fit_primitive` turns it into
one of the primitives here.

Everything is in metres. Every primitive is a frozen dataclass validated when it is made, so a
primitive read from a layout file cannot carry a negative radius or a zero axis into the
solver; a bad field raises a ValueError that names it (``"radius: must be > 0, got -0.01"``).

Kinds (the ``kind`` string used in files):

``"cylinder"``  knobs, dials, handles: centre, unit axis, radius, length.
``"rod"``       a thin cylinder, held in a pinch (radius below :data:`ROD_MAX_RADIUS_M`).
``"sphere"``    ball knobs, gear-stick tops: centre, radius.
``"box"``       levers, toggles, tabs: centre, rotation (columns = box axes), size (3,).
``"push_point"`` buttons and keys: the contact position and the surface's outward normal.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from workbench.core.transforms import check_rotation, check_transform, is_number

__all__ = [
    "PRIMITIVE_KINDS",
    "ROD_MAX_RADIUS_M",
    "Box",
    "Cylinder",
    "Primitive",
    "PushPoint",
    "Rod",
    "Sphere",
    "primitive_from_dict",
    "suggest_kind",
]


#: Below this radius a fitted cylinder is a :class:`Rod`, held in a pinch rather than a power
#: grip. Cal/OSHA and NIOSH's hand-tool guide (DHHS/NIOSH 2004-164) recommends handle diameters
#: of 1/4-1/2 in (6-13 mm) for precision work and 1 1/4-2 in (32-51 mm) for power grips; 12 mm
#: (24 mm diameter) lies between the two ranges (an engineering choice: ``docs/sources.md``).
ROD_MAX_RADIUS_M = 0.012


#: A box at least this long can be wrapped in a power grip about its long axis: the breadth of
#: a 5th-percentile woman's hand (72 mm, ANSUR II). Shorter boxes are tabs and keys, pinched.
BOX_GRIP_MIN_LENGTH_M = 0.07


# ---------------------------------------------------------------------------------------
# Validation at the boundary
# ---------------------------------------------------------------------------------------
def _vector(value: Any, name: str, size: int = 3) -> np.ndarray:
    """A read-only float vector of ``size`` finite numbers; the error names the bad element."""
    if isinstance(value, str | bytes | Mapping):
        raise ValueError(f"{name}: expected {size} numbers, got {value!r}")
    try:
        items = np.asarray(value, dtype=object)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected {size} numbers, got {value!r}") from None
    if items.shape != (size,):
        raise ValueError(f"{name}: expected {size} numbers, got {value!r}")
    for i, item in enumerate(items):
        if not is_number(item):
            raise ValueError(f"{name}[{i}]: must be a number, got {item!r}")
        if not np.isfinite(float(item)):
            raise ValueError(f"{name}[{i}]: must be finite, got {item!r}")
    arr = items.astype(float)
    arr.setflags(write=False)
    return arr


def _unit(value: Any, name: str) -> np.ndarray:
    v = np.array(_vector(value, name))
    big = float(np.max(np.abs(v)))
    if np.isfinite(big) and big > 1e150:  # |v| would overflow: scale first
        v = v / big
    norm = math.hypot(*v)
    if norm < 1e-12:
        raise ValueError(f"{name}: must be a non-zero vector, got {v.tolist()}")
    if abs(norm - 1.0) > 1e-12:  # leave unit vectors bit-identical: files round-trip exactly
        v /= norm
    v.setflags(write=False)
    return v


def _positive(value: Any, name: str) -> float:
    if not is_number(value):
        raise ValueError(f"{name}: must be a number, got {value!r}")
    x = float(value)
    if not np.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    if x <= 0.0:
        raise ValueError(f"{name}: must be > 0, got {value!r}")
    return x


def _rotation(value: Any, name: str) -> np.ndarray:
    try:
        rows = [list(r) for r in value] if not isinstance(value, str | bytes | Mapping) else None
    except TypeError:
        rows = None
    if rows is None or len(rows) != 3 or any(len(r) != 3 for r in rows):
        raise ValueError(f"{name}: expected a 3x3 rotation matrix, got {value!r}")
    rot = check_rotation(np.array([_vector(r, f"{name}[{i}]") for i, r in enumerate(rows)]),
                         name)
    # Re-orthonormalise within the tolerance so that repeated transforms do not drift (but
    # leave an orthonormal matrix bit-identical, so that files round-trip exactly).
    if not np.allclose(rot @ rot.T, np.eye(3), rtol=0.0, atol=1e-14):
        u, _, vt = np.linalg.svd(rot)
        rot = u @ vt
    rot.setflags(write=False)
    return rot


def _rigid(transform: Any, name: str = "transform") -> tuple[np.ndarray, np.ndarray]:
    """The rotation and the translation of a rigid ``transform`` (``check_transform``)."""
    t = check_transform(transform, name)
    return t[:3, :3], t[:3, 3]


def _points(value: Any, name: str, minimum: int) -> np.ndarray:
    try:
        pts = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected an (n, 3) array of numbers") from None
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"{name}: expected shape (n, 3), got {pts.shape}")
    if pts.shape[0] < minimum:
        raise ValueError(f"{name}: need at least {minimum} points, got {pts.shape[0]}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{name}: must be finite")
    return pts


def _normals(value: Any, n: int) -> np.ndarray | None:
    if value is None:
        return None
    nrm = _points(value, "normals", 1)
    if nrm.shape[0] != n:
        raise ValueError(f"normals: expected {n} normals (one per point), got {nrm.shape[0]}")
    length = np.linalg.norm(nrm, axis=1)
    if np.any(length < 1e-12):
        raise ValueError("normals: every normal must be non-zero")
    return nrm / length[:, None]


def _canonical_sign(v: np.ndarray) -> np.ndarray:
    """An axis has no preferred sign: pick the one whose largest component is positive, so a
    fit is reproducible."""
    return v if v[int(np.argmax(np.abs(v)))] >= 0.0 else -v


# ---------------------------------------------------------------------------------------
# The primitives
# ---------------------------------------------------------------------------------------
class _Primitive:
    """Shared behaviour: equality by value, a hash, plain-dict output."""

    kind: ClassVar[str]
    _fields: ClassVar[tuple[str, ...]]

    def to_dict(self) -> dict[str, Any]:
        """A plain, JSON-able dict: ``{"kind": ..., <field>: float or list}``."""
        out: dict[str, Any] = {"kind": self.kind}
        for name in self._fields:
            value = getattr(self, name)
            out[name] = value.tolist() if isinstance(value, np.ndarray) else float(value)
        return out

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(np.array_equal(getattr(self, f), getattr(other, f)) for f in self._fields)

    def __hash__(self) -> int:
        return hash((self.kind, *(np.asarray(getattr(self, f)).tobytes() for f in self._fields)))

    @property
    def location(self) -> np.ndarray:
        """(3,) float: where the control is, its centre (a push point's contact)."""
        return np.asarray(getattr(self, "centre", getattr(self, "position", None)),
                          dtype=float)

    @property
    def default_grasp_mode(self) -> str:  # pragma: no cover - overridden by every kind
        raise NotImplementedError


@dataclass(frozen=True, eq=False)
class _Axial(_Primitive):
    centre: np.ndarray
    axis: np.ndarray
    radius: float
    length: float

    _fields: ClassVar[tuple[str, ...]] = ("centre", "axis", "radius", "length")

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _vector(self.centre, "centre"))
        object.__setattr__(self, "axis", _unit(self.axis, "axis"))
        object.__setattr__(self, "radius", _positive(self.radius, "radius"))
        object.__setattr__(self, "length", _positive(self.length, "length"))

    def transformed(self, transform):
        """The primitive moved by a 4x4 rigid transform (``new = T @ old``)."""
        rot, t = _rigid(transform)
        return type(self)(rot @ self.centre + t, rot @ self.axis, self.radius, self.length)


@dataclass(frozen=True, eq=False)
class Cylinder(_Axial):
    """A knob, dial or handle: the paper's cylinder, its axis the orientation vector.

    Parameters
    ----------
    centre : (3,) float
        Midpoint of the axis segment (m).
    axis : (3,) float
        Direction of the axis; normalised. Its sign is kept: the cylindrical grasp aligns the
        grasp x-axis (the hand's radial, thumb side) with ``+axis``.
    radius, length : float
        Metres, > 0.
    """

    kind: ClassVar[str] = "cylinder"

    @property
    def default_grasp_mode(self) -> str:
        """``"cylindrical"``: the paper's power grip around a cylinder (its Fig. 1)."""
        return "cylindrical"


@dataclass(frozen=True, eq=False)
class Rod(_Axial):
    """A thin cylinder (a toggle's bat, a small shaft), held between thumb and index.

    Same fields as :class:`Cylinder`. The paper's pad-to-pad prehension of a thin rod (its
    Fig. 2) constrains the pinch direction to be perpendicular to the rod's axis.
    """

    kind: ClassVar[str] = "rod"

    @property
    def default_grasp_mode(self) -> str:
        """``"pad_to_pad"``: thumb-index pinch, the pinch direction across the rod."""
        return "pad_to_pad"


@dataclass(frozen=True, eq=False)
class Sphere(_Primitive):
    """A ball knob or gear-stick top: no orientation vector (the paper's spherical grip).

    Parameters
    ----------
    centre : (3,) float
        Metres.
    radius : float
        Metres, > 0.
    """

    centre: np.ndarray
    radius: float

    kind: ClassVar[str] = "sphere"
    _fields: ClassVar[tuple[str, ...]] = ("centre", "radius")

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _vector(self.centre, "centre"))
        object.__setattr__(self, "radius", _positive(self.radius, "radius"))

    def transformed(self, transform) -> Sphere:
        """The sphere moved by a 4x4 rigid transform."""
        rot, t = _rigid(transform)
        return Sphere(rot @ self.centre + t, self.radius)

    @property
    def default_grasp_mode(self) -> str:
        """``"spherical"``: the paper leaves the grasp x-axis free for a sphere."""
        return "spherical"


@dataclass(frozen=True, eq=False)
class Box(_Primitive):
    """A lever, toggle or tab: an oriented box.

    Parameters
    ----------
    centre : (3,) float
        Metres.
    rotation : (3, 3) float
        Box-to-world rotation; column ``i`` is the box axis along which ``size[i]`` is
        measured. Must be a proper rotation (re-orthonormalised within 1e-6).
    size : (3,) float
        Full edge lengths (m), each > 0.
    """

    centre: np.ndarray
    rotation: np.ndarray
    size: np.ndarray

    kind: ClassVar[str] = "box"
    _fields: ClassVar[tuple[str, ...]] = ("centre", "rotation", "size")

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _vector(self.centre, "centre"))
        object.__setattr__(self, "rotation", _rotation(self.rotation, "rotation"))
        size = _vector(self.size, "size")
        for i, s in enumerate(size):
            if s <= 0.0:
                raise ValueError(f"size[{i}]: must be > 0, got {s!r}")
        object.__setattr__(self, "size", size)

    def transformed(self, transform) -> Box:
        """The box moved by a 4x4 rigid transform."""
        rot, t = _rigid(transform)
        return Box(rot @ self.centre + t, rot @ self.rotation, self.size)

    @property
    def thickness(self) -> float:
        """The smallest edge: what a pinch closes on."""
        return float(np.min(self.size))

    @property
    def thin_axis(self) -> np.ndarray:
        """Unit axis along the smallest edge (the pinch direction of a tab or key)."""
        return self.rotation[:, int(np.argmin(self.size))].copy()

    @property
    def long_axis(self) -> np.ndarray:
        """Unit axis along the longest edge (the grip axis of a lever handle)."""
        return self.rotation[:, int(np.argmax(self.size))].copy()

    @property
    def default_grasp_mode(self) -> str:
        """``"cylindrical"`` about the long axis if the box is long enough to wrap a hand round
        (:data:`BOX_GRIP_MIN_LENGTH_M`), else ``"lateral_pinch"`` (a key or tab)."""
        return "cylindrical" if np.max(self.size) >= BOX_GRIP_MIN_LENGTH_M else "lateral_pinch"


@dataclass(frozen=True, eq=False)
class PushPoint(_Primitive):
    """A button or key: where the fingertip presses and the surface's outward normal.

    Parameters
    ----------
    position : (3,) float
        Contact point on the button's surface (m).
    normal : (3,) float
        Outward normal of the surface (towards the person); normalised. The push goes along
        ``-normal``, into the surface.
    """

    position: np.ndarray
    normal: np.ndarray

    kind: ClassVar[str] = "push_point"
    _fields: ClassVar[tuple[str, ...]] = ("position", "normal")

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _vector(self.position, "position"))
        object.__setattr__(self, "normal", _unit(self.normal, "normal"))

    def transformed(self, transform) -> PushPoint:
        """The push point moved by a 4x4 rigid transform."""
        rot, t = _rigid(transform)
        return PushPoint(rot @ self.position + t, rot @ self.normal)

    @property
    def default_grasp_mode(self) -> str:
        """``"fingertip_push"``."""
        return "fingertip_push"


Primitive = Cylinder | Rod | Sphere | Box | PushPoint


_CLASSES: dict[str, type] = {c.kind: c for c in (Cylinder, Rod, Sphere, Box, PushPoint)}


PRIMITIVE_KINDS: tuple[str, ...] = tuple(_CLASSES)


def primitive_from_dict(d: Mapping[str, Any], path: str = "primitive") -> Primitive:
    """A primitive from the plain dict :meth:`to_dict` wrote.

    Unknown and missing fields are refused rather than guessed: in a hand-edited layout file a
    typo must not silently become a default. Errors name the field path, e.g.
    ``"primitive.radius: must be > 0, got -0.01"`` (``path`` is the prefix).
    """
    if not isinstance(d, Mapping):
        raise ValueError(f"{path}: expected a mapping with a 'kind', got {type(d).__name__}")
    kind = d.get("kind")
    if kind not in _CLASSES:
        raise ValueError(f"{path}.kind: must be one of {', '.join(PRIMITIVE_KINDS)}, "
                         f"got {kind!r}")
    cls = _CLASSES[kind]
    fields = cls._fields
    missing = [f for f in fields if f not in d]
    if missing:
        raise ValueError(f"{path}.{missing[0]}: missing (a {kind} needs {', '.join(fields)})")
    unknown = sorted(set(d) - set(fields) - {"kind"}, key=str)
    if unknown:
        raise ValueError(f"{path}.{unknown[0]}: unknown field for a {kind}")
    try:
        return cls(**{f: d[f] for f in fields})
    except ValueError as exc:
        raise ValueError(f"{path}.{exc}") from None


def suggest_kind(primitive: Primitive) -> str:
    """The kind a fitted primitive should be given, by the size rules a designer would use.

    A cylinder thinner than :data:`ROD_MAX_RADIUS_M` is a rod (pinched, not gripped), and a rod
    thicker than it a cylinder; other kinds are kept.
    """
    if isinstance(primitive, Cylinder | Rod):
        return "rod" if primitive.radius < ROD_MAX_RADIUS_M else "cylinder"
    return primitive.kind
