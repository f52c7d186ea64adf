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

The items themselves are :mod:`workbench.core.scene_items`' (their names are importable from
here too); this module holds them in a :class:`Layout`, with its events and the edits that
move a control. The file format that stores a layout (millimetres and degrees) is in
``workbench.io.layout_file`` and ``docs/layout-format.md``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from typing import Any

import numpy as np
from psygnal import Signal, SignalGroup

from workbench.core.scene_items import (
    HANDS,
    MESH_SPLITS,
    MESH_UNITS,
    MESH_UNITS_TO_M,
    PLACEMENT_ATOL,
    SIDES,
    TASK_KINDS,
    HandGrasp,
    InteractionPoint,
    ManikinPlacement,
    MeshRef,
    Part,
    Task,
    _check_text,
    _check_vector,
    default_manikins,
)
from workbench.core.transforms import check_transform

__all__ = [
    "HANDS",
    "MESH_SPLITS",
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


# ---------------------------------------------------------------------------------------
# Moving a control (pure: the layout is not changed; the caller replaces the items)
# ---------------------------------------------------------------------------------------
def _motion(motion: Any, name: str = "translation_m") -> np.ndarray:
    """A rigid 4x4 from a translation ``(3,)`` (metres) or a rigid transform ``(4, 4)``."""
    if np.shape(motion) == (4, 4):
        return check_transform(motion, name)
    t = np.eye(4)
    t[:3, 3] = _check_vector(motion, name)
    return t


def _moved_task(task, t: np.ndarray):
    """A task moved with its control: a turn's axis and a lever's pivot turn and move with
    it (a direction only turns)."""
    if task is None:
        return None
    changes = {}
    if task.direction is not None:
        changes["direction"] = t[:3, :3] @ task.direction
    if task.pivot is not None:
        changes["pivot"] = t[:3, :3] @ task.pivot + t[:3, 3]
    return dataclasses.replace(task, **changes) if changes else task


def moved_point(point: InteractionPoint, translation_m) -> InteractionPoint:
    """The interaction point moved by ``translation_m``: a translation (3,) metres, or a
    rigid transform (4, 4), product frame.

    Its primitive, its task's axis and pivot and, for a two-handed point, the left hand's
    own grasp move together: they are one control. The part it is on is not moved (see
    :func:`moved_control`).

    Raises
    ------
    ValueError
        ``"translation_m: ..."`` for anything but 3 finite numbers or a rigid transform,
        or a non-point.
    """
    if not isinstance(point, InteractionPoint):
        raise ValueError(f"point: must be an InteractionPoint, got {type(point).__name__}")
    t = _motion(translation_m)
    left = None if point.left is None else dataclasses.replace(
        point.left, primitive=point.left.primitive.transformed(t))
    return dataclasses.replace(point, primitive=point.primitive.transformed(t), left=left,
                               task=_moved_task(point.task, t))


def moved_control(layout: Layout, part_id: str, translation_m
                  ) -> tuple[Part, tuple[InteractionPoint, ...]]:
    """A part and the interaction points on it, moved together in the product frame.

    Dragging a control, or placing a part anew, moves its geometry and the grasp on it as
    one: the part's mesh placement becomes ``T @ placement`` (``T`` the translation or
    rigid transform), and every point whose ``part`` is ``part_id`` is moved by
    :func:`moved_point` (with its left-hand grasp, if any, since that belongs to the same
    point). The layout is not changed: the caller applies the items with
    ``layout.replace_part`` / ``layout.replace_point`` (one undo step), or only evaluates
    them (a live drag).

    Parameters
    ----------
    layout : Layout
    part_id : str
    translation_m : (3,) float or (4, 4) float
        Metres, product frame: a translation, or a rigid transform.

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
        If ``translation_m`` is neither 3 finite numbers nor a rigid transform.
    """
    t = _motion(translation_m)
    part = layout.part(part_id)
    mesh = dataclasses.replace(part.mesh, placement=t @ part.mesh.placement)
    points = tuple(moved_point(p, t) for p in layout.points if p.part == part_id)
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
            if point.left is not None and point.left.part not in (None, *part_ids):
                raise ValueError(f"points[{i}].left.part: no part with id "
                                 f"{point.left.part!r}")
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
    def control_part_ids(self) -> frozenset[str]:
        """The parts a hand operates or holds at some point (``held_parts``): the
        controls, which an arm may move if it rests on them."""
        return frozenset(part for p in self._points
                         for side in (("right", "left") if p.hand in ("both", "either")
                                      else (p.hand,))
                         for part in p.held_parts(side))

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
        if point.left is not None and point.left.part not in (None, *self.part_ids):
            raise ValueError(f"left.part: no part with id {point.left.part!r} "
                             f"(point {point.id!r})")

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
        users = [p.id for p in self._points if part_id in (p.part, p.left and p.left.part)]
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
