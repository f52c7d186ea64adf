"""The scene model: products, their parts, interaction points and manikins, with events.

This is the model the GUI views and the analysis reads (``docs/architecture.md``, habit 3): it
knows nothing of Qt or VTK and announces every edit through psygnal signals, so a view holds
a :class:`Layout` and subscribes to ``layout.events`` while the model never knows its views.

Items are frozen dataclasses validated when they are made (a bad field raises a ValueError
whose message starts with the field's name, ``"grasp_mode: ..."``), and an edit *replaces*
an item rather than changing it. That keeps three things simple: a view compares old and new
items to decide what to redraw, the analysis can hold items across threads without copies,
and undo/redo (a later issue) is a stack of ``(old item, new item)`` pairs.

Frames and units (``docs/kinematics.md``): everything is in metres. The **product frame** has
x to the person's right, y away from them and z up, as the shoulder frame has; a manikin with
heading 0 faces +y. Angles that people type are kept in degrees and say so in their names
(``heading_deg``, ``angle_deg``).

The file format that stores a layout (millimetres and degrees) is in
``workbench.io.layout_file`` and ``docs/layout-format.md``.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from psygnal import Signal, SignalGroup

from workbench.core import anthropometry as anthro
from workbench.core.grasps import COMPATIBLE_MODES, GRASP_MODES
from workbench.core.primitives import Box, Cylinder, Primitive, PushPoint, Rod, Sphere
from workbench.core.transforms import check_transform, is_number

__all__ = [
    "HANDS",
    "MESH_UNITS",
    "MESH_UNITS_TO_M",
    "PLACEMENT_ATOL",
    "SIDES",
    "TASK_KINDS",
    "HandGrasp",
    "InteractionPoint",
    "Layout",
    "LayoutEvents",
    "ManikinPlacement",
    "MeshRef",
    "Part",
    "Task",
    "connect_all",
    "default_manikins",
    "disconnect_all",
    "moved_control",
    "moved_point",
]

#: Which hand operates a control. ``"either"`` lets the analysis try both and report each;
#: ``"both"`` is a two-handed task (the paper's bottle cap: the right hand turns the cap, the
#: left holds the bottle, see :class:`InteractionPoint`).
HANDS: tuple[str, ...] = ("right", "left", "either", "both")
#: The arms of a manikin.
SIDES: tuple[str, ...] = ("right", "left")
#: What the hand does once it holds the control.
TASK_KINDS: tuple[str, ...] = ("turn", "push", "pull")
#: Metres per unit of every length unit a mesh file may be read in: the one table (the io
#: layer's ``UNITS_TO_M`` is this one).
MESH_UNITS_TO_M: dict[str, float] = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}
#: The unit names, in that order.
MESH_UNITS: tuple[str, ...] = tuple(MESH_UNITS_TO_M)
#: Placements compare equal within this (metres for the translation, matrix entries for the
#: rotation): a layout file stores the rotation as Euler angles in degrees for people to read,
#: and matrix -> angles -> matrix is exact only to about 1e-15.
PLACEMENT_ATOL = 1e-12

_PRIMITIVE_TYPES = (Cylinder, Rod, Sphere, Box, PushPoint)
_SHA256 = re.compile(r"^[0-9a-f]{64}$")


# ---------------------------------------------------------------------------------------
# Checks at the boundary (messages start with the field name, for the file layer to prefix)
# ---------------------------------------------------------------------------------------
def _check_id(value: Any, name: str = "id") -> str:
    """Ids are what files and undo records refer to: non-empty, no edge whitespace."""
    if not isinstance(value, str):
        raise ValueError(f"{name}: must be a string, got {value!r}")
    if not value or value != value.strip() or any(ord(c) < 32 for c in value):
        raise ValueError(
            f"{name}: must be non-empty, without leading or trailing whitespace or control "
            f"characters, got {value!r}"
        )
    return value


def _check_text(value: Any, name: str) -> str:
    if not isinstance(value, str):
        raise ValueError(f"{name}: must be a string, got {value!r}")
    return value


def _check_choice(value: Any, name: str, choices: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ValueError(f"{name}: must be one of {', '.join(choices)}, got {value!r}")
    return value


def _check_float(value: Any, name: str) -> float:
    if not is_number(value):
        raise ValueError(f"{name}: must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    return x + 0.0  # -0.0 -> 0.0, so that files never show "-0"


def _frozen(arr: np.ndarray) -> np.ndarray:
    arr.setflags(write=False)
    return arr


def _check_vector(value: Any, name: str) -> np.ndarray:
    """A read-only (3,) float vector of finite numbers; the error names the bad element."""
    if isinstance(value, str | bytes | dict):
        raise ValueError(f"{name}: expected 3 numbers, got {value!r}")
    try:
        items = list(value)
    except TypeError:
        raise ValueError(f"{name}: expected 3 numbers, got {value!r}") from None
    if len(items) != 3:
        raise ValueError(f"{name}: expected 3 numbers, got {len(items)}")
    out = np.empty(3)
    for i, item in enumerate(items):
        if not is_number(item):
            raise ValueError(f"{name}[{i}]: must be a number, got {item!r}")
        out[i] = float(item)
        if not math.isfinite(out[i]):
            raise ValueError(f"{name}[{i}]: must be finite, got {item!r}")
    return _frozen(out + 0.0)


def _check_direction(value: Any, name: str) -> np.ndarray:
    """A unit vector; unit input is kept bit-identical so that files round-trip exactly."""
    v = np.array(_check_vector(value, name))
    norm = math.hypot(*v)  # np.linalg.norm overflows to inf for 1e308 and "normalises" to 0
    if norm < 1e-12:
        raise ValueError(f"{name}: must be a non-zero vector, got {v.tolist()}")
    if abs(norm - 1.0) > 1e-12:
        v /= norm
    return _frozen(v)


def _check_rigid(value: Any, name: str) -> np.ndarray:
    """A read-only 4x4 rigid transform (:func:`~workbench.core.transforms.check_transform`),
    with -0.0 written as 0.0 so that files never show "-0"."""
    return _frozen(check_transform(value, name) + 0.0)


def _check_primitive(value: Any, name: str = "primitive") -> Primitive:
    if not isinstance(value, _PRIMITIVE_TYPES):
        raise ValueError(
            f"{name}: must be a Cylinder, Rod, Sphere, Box or PushPoint, got "
            f"{type(value).__name__}"
        )
    return value


def _check_grasp(mode: Any, primitive: Primitive, name: str = "grasp_mode") -> str:
    """The grasp mode must exist and suit the primitive (``grasps.COMPATIBLE_MODES``)."""
    _check_choice(mode, name, GRASP_MODES)
    allowed = COMPATIBLE_MODES[primitive.kind]
    if mode not in allowed:
        raise ValueError(
            f"{name}: {mode!r} does not suit a {primitive.kind}; choose one of "
            f"{', '.join(allowed)}"
        )
    return mode


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (
            isinstance(a, np.ndarray)
            and isinstance(b, np.ndarray)
            and a.shape == b.shape
            and bool(np.array_equal(a, b))
        )
    return bool(a == b)


def _hashable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return (value.shape, value.tobytes())
    return value


class _ValueItem:
    """Equality by value (arrays element by element) and a matching hash.

    Dataclass equality would compare numpy arrays with ``==`` and fail on their truth value.
    """

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(
            _same(getattr(self, f.name), getattr(other, f.name))
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
        )

    def __hash__(self) -> int:
        values = (_hashable(getattr(self, f.name)) for f in dataclasses.fields(self))  # type: ignore[arg-type]
        return hash((type(self).__name__, *values))


# ---------------------------------------------------------------------------------------
# Items
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class MeshRef(_ValueItem):
    """Where a part's geometry comes from, and how it sits in the product frame.

    Parameters
    ----------
    path : str
        The mesh file, with ``/`` separators. A relative path is relative to the folder of
        the layout file it is saved in (it is written as it is); an absolute one is written
        relative to that folder. A layout *loaded* from a file holds absolute paths, so it
        can be saved anywhere (``workbench.io.layout_file``).
    units : str
        What the file's coordinates are in: ``"mm"``, ``"cm"``, ``"m"`` or ``"in"``
        (``workbench.io.meshes.load_mesh``'s ``units``). Required in files: a metre glTF
        read as millimetres would be a thousand times too small.
    sha256 : str or None
        The file's SHA-256 (lowercase hex) when it was referenced, so that a changed CAD file
        is noticed on reload; ``None`` when not recorded.
    placement : (4, 4) float
        Rigid mesh-to-product transform in metres, applied after the unit conversion.

    Notes
    -----
    Equality compares the placement within :data:`PLACEMENT_ATOL` (see there); the hash
    leaves the placement out so that it agrees with that equality.
    """

    path: str
    units: str = "mm"
    sha256: str | None = None
    placement: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __post_init__(self) -> None:
        if not isinstance(self.path, str) or not self.path.strip():
            raise ValueError(f"path: must be a non-empty string, got {self.path!r}")
        if "\\" in self.path:
            raise ValueError(f"path: use '/' as the separator, got {self.path!r}")
        _check_choice(self.units, "units", MESH_UNITS)
        if self.sha256 is not None:
            if not isinstance(self.sha256, str) or not _SHA256.match(self.sha256.lower()):
                raise ValueError(f"sha256: must be 64 hex digits or None, got {self.sha256!r}")
            object.__setattr__(self, "sha256", self.sha256.lower())
        object.__setattr__(self, "placement", _check_rigid(self.placement, "placement"))

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return (
            (self.path, self.units, self.sha256) == (other.path, other.units, other.sha256)
            and bool(np.allclose(self.placement, other.placement, rtol=0.0,
                                 atol=PLACEMENT_ATOL))
        )

    def __hash__(self) -> int:
        return hash(("MeshRef", self.path, self.units, self.sha256))


@dataclass(frozen=True, eq=False)
class Part(_ValueItem):
    """A named piece of the product: a whole mesh file or one named node inside it.

    Parameters
    ----------
    id : str
        Unique among the layout's parts; what interaction points refer to.
    name : str
        Shown to people.
    mesh : MeshRef
    node : str or None
        The part's name inside the mesh file (a STEP assembly node, a glTF node: the
        ``MeshPart.name`` that ``load_mesh`` gives it); ``None`` for the whole file. It is
        checked when the mesh is loaded, not when the layout is, so that opening a layout
        does not have to read every CAD file.
    """

    id: str
    name: str
    mesh: MeshRef
    node: str | None = None

    def __post_init__(self) -> None:
        _check_id(self.id)
        _check_text(self.name, "name")
        if not isinstance(self.mesh, MeshRef):
            raise ValueError(f"mesh: must be a MeshRef, got {type(self.mesh).__name__}")
        if self.node is not None and (not isinstance(self.node, str) or not self.node):
            raise ValueError(f"node: must be a non-empty string or None, got {self.node!r}")


@dataclass(frozen=True, eq=False)
class Task(_ValueItem):
    """What the hand does with the control once it holds it.

    Parameters
    ----------
    kind : str
        ``"turn"`` (a knob or a cap), ``"push"`` (a button, a drawer) or ``"pull"``.
    angle_deg : float or None
        Turns only: how far, in degrees, right-handed about ``direction`` (or, without one,
        about the primitive's axis). Non-zero.
    distance_m : float or None
        Pushes and pulls only: the travel in metres, > 0.
    direction : (3,) float or None
        Product frame, normalised. For a turn the axis turned about; for a push or pull the
        direction the hand moves (default: into a push point's surface, ``-normal``, and out
        of it for a pull). ``None`` takes the default from the primitive.

    A field that does not belong to the kind (an angle on a push) is refused rather than
    ignored: in a hand-edited file it is most likely a mistake about the kind.
    """

    kind: str
    angle_deg: float | None = None
    distance_m: float | None = None
    direction: np.ndarray | None = None

    def __post_init__(self) -> None:
        _check_choice(self.kind, "kind", TASK_KINDS)
        if self.angle_deg is not None:
            if self.kind != "turn":
                raise ValueError(f"angle_deg: only a turn has an angle, not a {self.kind}")
            angle = _check_float(self.angle_deg, "angle_deg")
            if angle == 0.0:
                raise ValueError("angle_deg: must be non-zero")
            object.__setattr__(self, "angle_deg", angle)
        if self.distance_m is not None:
            if self.kind == "turn":
                raise ValueError("distance_m: a turn has an angle, not a distance")
            distance = _check_float(self.distance_m, "distance_m")
            if distance <= 0.0:
                raise ValueError(f"distance_m: must be > 0, got {self.distance_m!r}")
            object.__setattr__(self, "distance_m", distance)
        if self.direction is not None:
            object.__setattr__(self, "direction", _check_direction(self.direction, "direction"))


@dataclass(frozen=True, eq=False)
class HandGrasp(_ValueItem):
    """One hand's own grasp: a primitive and the grasp mode held on it.

    Used for the left hand of a two-handed :class:`InteractionPoint`.
    """

    primitive: Primitive
    grasp_mode: str

    def __post_init__(self) -> None:
        _check_primitive(self.primitive)
        _check_grasp(self.grasp_mode, self.primitive)


@dataclass(frozen=True, eq=False)
class InteractionPoint(_ValueItem):
    """A control the person operates: where it is, how it is held, by which hand, and how.

    Parameters
    ----------
    id : str
        Unique among the layout's points.
    label : str
        Shown to people (may be empty: views then show the id).
    primitive : Primitive
        The control's geometry in the product frame (metres): what the grasp is placed on.
    grasp_mode : str
        One of ``grasps.COMPATIBLE_MODES[primitive.kind]``: a sphere cannot be held in a
        cylindrical grip, a button only pushed with a fingertip.
    hand : str
        ``"right"``, ``"left"``, ``"either"`` or ``"both"``.
    part : str or None
        The id of the :class:`Part` the control is on (the layout checks it exists); a
        collision check ignores contact between the hand and this part.
    task : Task or None
        What is done once held; ``None`` for a reach-and-hold check only.
    left : HandGrasp or None
        With ``hand="both"`` only: the left hand's own grasp, for two-handed tasks where the
        hands hold different things (the paper's bottle-cap task: the right hand on the cap,
        ``primitive``; the left on the bottle, ``left``). ``None`` with ``"both"`` means both
        hands on ``primitive`` (a steering wheel, a wide handle).
    """

    id: str
    label: str
    primitive: Primitive
    grasp_mode: str
    hand: str = "either"
    part: str | None = None
    task: Task | None = None
    left: HandGrasp | None = None

    def __post_init__(self) -> None:
        _check_id(self.id)
        _check_text(self.label, "label")
        _check_primitive(self.primitive)
        _check_grasp(self.grasp_mode, self.primitive)
        _check_choice(self.hand, "hand", HANDS)
        if self.part is not None:
            _check_id(self.part, "part")
        if self.task is not None and not isinstance(self.task, Task):
            raise ValueError(f"task: must be a Task or None, got {type(self.task).__name__}")
        if self.left is not None:
            if not isinstance(self.left, HandGrasp):
                raise ValueError(
                    f"left: must be a HandGrasp or None, got {type(self.left).__name__}")
            if self.hand != "both":
                raise ValueError(
                    f"left: a separate left-hand grasp needs hand='both', got {self.hand!r}")

    def grasp(self, side: str) -> HandGrasp:
        """The grasp the ``"right"`` or ``"left"`` hand holds on this control.

        Raises
        ------
        ValueError
            If ``side`` is unknown or the point is for the other hand only.
        """
        _check_choice(side, "side", SIDES)
        if self.hand in SIDES and self.hand != side:
            raise ValueError(f"side: point {self.id!r} is for the {self.hand} hand only")
        if side == "left" and self.left is not None:
            return self.left
        return HandGrasp(self.primitive, self.grasp_mode)


def _rot_z(angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True, eq=False)
class ManikinPlacement(_ValueItem):
    """A manikin standing or sitting at the product.

    Parameters
    ----------
    id : str
        Unique among the layout's manikins.
    anthropometry : Anthropometry
        A preset (``anthropometry.preset("5F")``), a custom manikin or any full set.
    posture : str
        ``"standing"`` or ``"seated"``: which shoulder heights apply.
    position : (3,) float
        Metres, product frame. Standing: the floor point midway between the feet; seated:
        the seat reference point. Either way the origin of the body frame of
        ``anthropometry.shoulder_centres_m`` (which lies in the shoulders' coronal plane).
    heading_deg : float
        Rotation of the body about +z, right-handed (counter-clockwise seen from above);
        0 = facing +y, 90 = facing -x.
    """

    id: str
    anthropometry: anthro.Anthropometry
    posture: str = "standing"
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    heading_deg: float = 0.0

    def __post_init__(self) -> None:
        _check_id(self.id)
        if not isinstance(self.anthropometry, anthro.Anthropometry):
            raise ValueError(
                f"anthropometry: must be an Anthropometry, got "
                f"{type(self.anthropometry).__name__}"
            )
        _check_choice(self.posture, "posture", anthro.POSTURES)
        object.__setattr__(self, "position", _check_vector(self.position, "position"))
        object.__setattr__(self, "heading_deg", _check_float(self.heading_deg, "heading_deg"))

    def body2world(self) -> np.ndarray:
        """(4, 4) float: the body frame (x right, y forward, z up) in the product frame."""
        t = np.eye(4)
        t[:3, :3] = _rot_z(math.radians(self.heading_deg))
        t[:3, 3] = self.position
        return t

    def shoulder2world(self, side: str) -> np.ndarray:
        """(4, 4) float: the ``side`` arm's shoulder frame in the product frame.

        Both arms' shoulder frames have the body's axes (``docs/kinematics.md``: the left arm
        is mirrored inside the engine, not here), centred on the glenohumeral joint that
        ``anthropometry.shoulder_centres_m`` gives for the posture.
        """
        _check_choice(side, "side", SIDES)
        centres = anthro.shoulder_centres_m(self.anthropometry, self.posture)
        local = np.eye(4)
        local[:3, 3] = centres[SIDES.index(side)]
        return self.body2world() @ local

    def world2shoulder(self, side: str) -> np.ndarray:
        """(4, 4) float: the inverse of :meth:`shoulder2world` (product -> shoulder frame)."""
        t = self.shoulder2world(side)
        inv = np.eye(4)
        inv[:3, :3] = t[:3, :3].T
        inv[:3, 3] = -t[:3, :3].T @ t[:3, 3]
        return inv

    def world_to_shoulder(self, side: str, values, *, vectors: bool = False) -> np.ndarray:
        """Express product-frame points (or, with ``vectors=True``, directions) in a shoulder
        frame: what the posture engine's ``Target`` takes.

        Parameters
        ----------
        side : {"right", "left"}
        values : (3,) or (n, 3) float
            Points in metres, or direction vectors (rotated only, not translated).
        vectors : bool
            Treat ``values`` as directions.

        Returns
        -------
        numpy.ndarray
            The same shape as ``values``.
        """
        arr = np.asarray(values, dtype=float)
        if arr.shape[-1:] != (3,) or arr.ndim not in (1, 2):
            raise ValueError(f"values: expected shape (3,) or (n, 3), got {arr.shape}")
        t = self.world2shoulder(side)
        out = arr @ t[:3, :3].T
        return out if vectors else out + t[:3, 3]


def default_manikins(
    posture: str = "standing", position=(0.0, 0.0, 0.0), heading_deg: float = 0.0
) -> tuple[ManikinPlacement, ...]:
    """The usual design family: a 5th-percentile woman, a 50th- and a 95th-percentile man.

    Designing for the 5F and the 95M brackets reach (the small person) and clearance (the
    large one); the 50M is the typical user. All three share one placement.

    Returns
    -------
    tuple of ManikinPlacement
        Ids ``"5F"``, ``"50M"``, ``"95M"``.
    """
    return tuple(
        ManikinPlacement(name, anthro.preset(name), posture, position, heading_deg)
        for name in ("5F", "50M", "95M")
    )


# ---------------------------------------------------------------------------------------
# Moving a control (pure: the layout is not changed; the caller replaces the items)
# ---------------------------------------------------------------------------------------
def _translation(translation_m: Any) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = _check_vector(translation_m, "translation_m")
    return t


def moved_point(point: InteractionPoint, translation_m) -> InteractionPoint:
    """The interaction point translated by ``translation_m`` (3,) metres, product frame.

    Its primitive and, for a two-handed point, the left hand's own grasp move together: they
    are one control. The part it is on is not moved (see :func:`moved_control`).

    Raises
    ------
    ValueError
        ``"translation_m: ..."`` for anything but 3 finite numbers, or a non-point.
    """
    if not isinstance(point, InteractionPoint):
        raise ValueError(f"point: must be an InteractionPoint, got {type(point).__name__}")
    t = _translation(translation_m)
    left = None if point.left is None else HandGrasp(point.left.primitive.transformed(t),
                                                     point.left.grasp_mode)
    return dataclasses.replace(point, primitive=point.primitive.transformed(t), left=left)


def moved_control(layout: Layout, part_id: str, translation_m
                  ) -> tuple[Part, tuple[InteractionPoint, ...]]:
    """A part and the interaction points on it, translated together in the product frame.

    Dragging a control moves its geometry and the grasp on it as one: the part's mesh
    placement becomes ``T @ placement`` (``T`` the translation), and every point whose
    ``part`` is ``part_id`` is translated by :func:`moved_point` (with its left-hand grasp,
    if any, since that belongs to the same point). The layout is not changed: the caller
    applies the items with ``layout.replace_part`` / ``layout.replace_point`` (one undo
    step), or only evaluates them (a live drag).

    Parameters
    ----------
    layout : Layout
    part_id : str
    translation_m : (3,) float
        Metres, product frame.

    Returns
    -------
    part : Part
        The moved part.
    points : tuple of InteractionPoint
        The moved points on it, in layout order (empty if none).

    Raises
    ------
    KeyError
        If the layout has no such part.
    ValueError
        If ``translation_m`` is not 3 finite numbers.
    """
    t = _translation(translation_m)
    part = layout.part(part_id)
    mesh = dataclasses.replace(part.mesh, placement=t @ part.mesh.placement)
    points = tuple(moved_point(p, t[:3, 3]) for p in layout.points if p.part == part_id)
    return dataclasses.replace(part, mesh=mesh), points


# ---------------------------------------------------------------------------------------
# The evented root
# ---------------------------------------------------------------------------------------
class LayoutEvents(SignalGroup):
    """Every edit of a :class:`Layout`, emitted after the layout has changed.

    Per-item signals carry the item's id; the item itself is ``layout.point(id)`` (absent
    after a removal). ``layout.events.all.connect(cb)`` hears every signal (psygnal's relay:
    ``cb`` gets an ``EmissionInfo``), which is what a "modified" flag wants.
    """

    name = Signal(str)
    description = Signal(str)
    part_added = Signal(str)
    part_removed = Signal(str)
    part_changed = Signal(str)
    point_added = Signal(str)
    point_removed = Signal(str)
    point_changed = Signal(str)
    manikin_added = Signal(str)
    manikin_removed = Signal(str)
    manikin_changed = Signal(str)



def connect_all(pairs) -> list[tuple]:
    """Connect ``(signal, slot)`` pairs (a view following a layout's events) and return
    them, for :func:`disconnect_all` when the view stops following."""
    pairs = list(pairs)
    for signal, slot in pairs:
        signal.connect(slot)
    return pairs


def disconnect_all(connections: list) -> None:
    """Undo :func:`connect_all` (the list is emptied: calling it again is harmless)."""
    for signal, slot in connections:
        signal.disconnect(slot)
    connections.clear()


def _check_items(items: Iterable[Any], cls: type, what: str) -> list:
    out = []
    seen: set[str] = set()
    for i, item in enumerate(items):
        if not isinstance(item, cls):
            raise ValueError(f"{what}[{i}]: must be a {cls.__name__}, got {type(item).__name__}")
        if item.id in seen:
            raise ValueError(f"{what}[{i}].id: duplicate id {item.id!r}")
        seen.add(item.id)
        out.append(item)
    return out


class Layout:
    """A product (its parts and controls) and the manikins that use it: the model's root.

    Collections are ordered and their ids unique. Reading returns tuples of immutable items;
    every change goes through a method, which validates it (a ValueError naming the id or
    field: the layout is never left half-changed) and then emits one signal of
    :attr:`events`.

    Parameters
    ----------
    name, description : str
    parts, points, manikins : iterable
        Of :class:`Part`, :class:`InteractionPoint` and :class:`ManikinPlacement`. Every
        point's ``part`` must name one of ``parts``.

    Attributes
    ----------
    events : LayoutEvents
    warnings : tuple of str
        What the loader noticed but did not refuse (a mesh file changed since the layout was
        saved). Not content: equality ignores it, :meth:`copy` keeps it.

    Notes
    -----
    Missing ids raise KeyError; duplicate ids and broken references raise ValueError.
    ``layout == other`` compares the content (name, description and the three collections,
    in order); :meth:`copy` gives an equal layout with its own events.
    """

    def __init__(
        self,
        name: str = "",
        description: str = "",
        parts: Iterable[Part] = (),
        points: Iterable[InteractionPoint] = (),
        manikins: Iterable[ManikinPlacement] = (),
    ) -> None:
        self._name = _check_text(name, "name")
        self._description = _check_text(description, "description")
        self._parts = _check_items(parts, Part, "parts")
        self._points = _check_items(points, InteractionPoint, "points")
        self._manikins = _check_items(manikins, ManikinPlacement, "manikins")
        part_ids = {p.id for p in self._parts}
        for i, point in enumerate(self._points):
            if point.part is not None and point.part not in part_ids:
                raise ValueError(f"points[{i}].part: no part with id {point.part!r}")
        self.events = LayoutEvents()
        self.warnings: tuple[str, ...] = ()

    # -- plain properties -------------------------------------------------------------------
    @property
    def name(self) -> str:
        """The layout's title."""
        return self._name

    @name.setter
    def name(self, value: str) -> None:
        value = _check_text(value, "name")
        if value != self._name:
            self._name = value
            self.events.name.emit(value)

    @property
    def description(self) -> str:
        """Free text for people."""
        return self._description

    @description.setter
    def description(self, value: str) -> None:
        value = _check_text(value, "description")
        if value != self._description:
            self._description = value
            self.events.description.emit(value)

    @property
    def parts(self) -> tuple[Part, ...]:
        """The product's parts, in order."""
        return tuple(self._parts)

    @property
    def points(self) -> tuple[InteractionPoint, ...]:
        """The interaction points, in order."""
        return tuple(self._points)

    @property
    def manikins(self) -> tuple[ManikinPlacement, ...]:
        """The manikins, in order."""
        return tuple(self._manikins)

    @property
    def part_ids(self) -> tuple[str, ...]:
        """Ids of :attr:`parts`, in order (``part_ids.index(id)`` for an undo record)."""
        return tuple(p.id for p in self._parts)

    @property
    def point_ids(self) -> tuple[str, ...]:
        """Ids of :attr:`points`, in order."""
        return tuple(p.id for p in self._points)

    @property
    def manikin_ids(self) -> tuple[str, ...]:
        """Ids of :attr:`manikins`, in order."""
        return tuple(m.id for m in self._manikins)

    # -- shared machinery -------------------------------------------------------------------
    @staticmethod
    def _find(items: list, item_id: str, what: str) -> int:
        for i, item in enumerate(items):
            if item.id == item_id:
                return i
        raise KeyError(f"no {what} with id {item_id!r}")

    def _add(self, items: list, item: Any, cls: type, what: str, index: int | None) -> None:
        if not isinstance(item, cls):
            raise ValueError(f"{what}: must be a {cls.__name__}, got {type(item).__name__}")
        if any(other.id == item.id for other in items):
            raise ValueError(f"id: a {what} with id {item.id!r} already exists")
        if index is None:
            items.append(item)
        else:
            if not isinstance(index, int) or not 0 <= index <= len(items):
                raise ValueError(f"index: must be an int in [0, {len(items)}], got {index!r}")
            items.insert(index, item)

    def _check_part_ref(self, point: InteractionPoint) -> None:
        if point.part is not None and point.part not in self.part_ids:
            raise ValueError(f"part: no part with id {point.part!r} (point {point.id!r})")

    # -- parts ------------------------------------------------------------------------------
    def part(self, part_id: str) -> Part:
        """The part with this id (KeyError if none)."""
        return self._parts[self._find(self._parts, part_id, "part")]

    def add_part(self, part: Part, index: int | None = None) -> None:
        """Add a part (at ``index``, default the end: undo of a removal puts it back)."""
        self._add(self._parts, part, Part, "part", index)
        self.events.part_added.emit(part.id)

    def replace_part(self, part: Part) -> Part:
        """Put ``part`` in place of the part with the same id; return the old one."""
        if not isinstance(part, Part):
            raise ValueError(f"part: must be a Part, got {type(part).__name__}")
        i = self._find(self._parts, part.id, "part")
        old, self._parts[i] = self._parts[i], part
        self.events.part_changed.emit(part.id)
        return old

    def remove_part(self, part_id: str) -> Part:
        """Remove a part no point is on; return it.

        Raises
        ------
        ValueError
            If points are on the part, naming them: removing it would leave them pointing at
            nothing, so they must be removed or moved to another part first.
        """
        i = self._find(self._parts, part_id, "part")
        users = [p.id for p in self._points if p.part == part_id]
        if users:
            raise ValueError(
                f"part {part_id!r} carries point(s) {', '.join(users)}; remove them or "
                "move them to another part first"
            )
        old = self._parts.pop(i)
        self.events.part_removed.emit(part_id)
        return old

    # -- points -----------------------------------------------------------------------------
    def point(self, point_id: str) -> InteractionPoint:
        """The interaction point with this id (KeyError if none)."""
        return self._points[self._find(self._points, point_id, "point")]

    def add_point(self, point: InteractionPoint, index: int | None = None) -> None:
        """Add an interaction point; its ``part`` must exist."""
        if isinstance(point, InteractionPoint):
            self._check_part_ref(point)
        self._add(self._points, point, InteractionPoint, "point", index)
        self.events.point_added.emit(point.id)

    def replace_point(self, point: InteractionPoint) -> InteractionPoint:
        """Put ``point`` in place of the point with the same id; return the old one."""
        if not isinstance(point, InteractionPoint):
            raise ValueError(f"point: must be an InteractionPoint, got {type(point).__name__}")
        i = self._find(self._points, point.id, "point")
        self._check_part_ref(point)
        old, self._points[i] = self._points[i], point
        self.events.point_changed.emit(point.id)
        return old

    def remove_point(self, point_id: str) -> InteractionPoint:
        """Remove a point; return it."""
        old = self._points.pop(self._find(self._points, point_id, "point"))
        self.events.point_removed.emit(point_id)
        return old

    # -- manikins ---------------------------------------------------------------------------
    def manikin(self, manikin_id: str) -> ManikinPlacement:
        """The manikin with this id (KeyError if none)."""
        return self._manikins[self._find(self._manikins, manikin_id, "manikin")]

    def add_manikin(self, manikin: ManikinPlacement, index: int | None = None) -> None:
        """Add a manikin."""
        self._add(self._manikins, manikin, ManikinPlacement, "manikin", index)
        self.events.manikin_added.emit(manikin.id)

    def replace_manikin(self, manikin: ManikinPlacement) -> ManikinPlacement:
        """Put ``manikin`` in place of the manikin with the same id; return the old one."""
        if not isinstance(manikin, ManikinPlacement):
            raise ValueError(
                f"manikin: must be a ManikinPlacement, got {type(manikin).__name__}")
        i = self._find(self._manikins, manikin.id, "manikin")
        old, self._manikins[i] = self._manikins[i], manikin
        self.events.manikin_changed.emit(manikin.id)
        return old

    def remove_manikin(self, manikin_id: str) -> ManikinPlacement:
        """Remove a manikin; return it."""
        old = self._manikins.pop(self._find(self._manikins, manikin_id, "manikin"))
        self.events.manikin_removed.emit(manikin_id)
        return old

    # -- content ----------------------------------------------------------------------------
    def copy(self) -> Layout:
        """An equal layout with its own collections and events (items are shared: they are
        immutable)."""
        new = Layout(self._name, self._description, self._parts, self._points, self._manikins)
        new.warnings = self.warnings
        return new

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Layout):
            return NotImplemented
        return (
            self._name == other._name
            and self._description == other._description
            and self._parts == other._parts
            and self._points == other._points
            and self._manikins == other._manikins
        )

    __hash__ = None  # type: ignore[assignment]  # mutable

    def __repr__(self) -> str:
        return (
            f"Layout(name={self._name!r}, {len(self._parts)} parts, {len(self._points)} "
            f"points, {len(self._manikins)} manikins)"
        )
