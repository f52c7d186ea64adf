"""The 3D scene of a layout: one actor group per model object, kept in step with the model.

:class:`SceneView` holds a :class:`~workbench.core.scene.Layout` and a ``vtkRenderer`` (the
GUI's, or an offscreen one) and mirrors the model's objects as groups of actors, napari's
layer/visual split (``docs/architecture.md``, habits 3 and 4):

==================  =========================================================================
group               actors
==================  =========================================================================
``part``            the part's mesh (neutral grey) and its outline (sharp edges, dark)
``point``           the fitted primitive over its control and a status marker on a stem
``posture``         a manikin's arm(s) at the selected point, a sketch of the body, and the
                    shortfall when the control is out of reach
``envelope``        a manikin arm's reach envelope (translucent)
``highlight``       the selected point's halo
``preview``         a proposed primitive (a fit not yet accepted), translucent violet
``patch``           the faces a pick selected on a part, drawn over it in magenta
==================  =========================================================================

The view subscribes to ``layout.events``; each handler (``_on_point_changed(id)`` ...)
rebuilds only the group of that object, and a removal takes its actors out of the renderer.
Results (``docs/results-format.md``) come from a
:class:`~workbench.core.results_model.ResultsModel` (the window's, shared with its panels, or
the view's own, filled by :meth:`SceneView.set_results`): what it holds stale (an edited
point or manikin, a moved part near an arm) turns its marker grey (unknown), and a posture
shown on an edited point is taken away until new results arrive. No Qt here: the GUI's
viewport owns the render window and calls ``Render()``.

Picking (:meth:`SceneView.pick_part`, :meth:`SceneView.point_at`) works in VTK display
coordinates: pixels of the render window, origin bottom-left; the GUI converts its widget
coordinates (origin top-left, logical pixels) before asking.
"""

from __future__ import annotations

import logging

import numpy as np
from vtkmodules.vtkCommonMath import vtkMatrix4x4
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkCellPicker,
    vtkLightKit,
    vtkPolyDataMapper,
    vtkProp,
    vtkRenderer,
)

from workbench.core.results_model import ResultsModel
from workbench.core.scene import (
    InteractionPoint,
    Layout,
    connect_all,
    disconnect_all,
)
from workbench.render import actors, cameras, colours
from workbench.render._scene_closeup import closeup_camera
from workbench.render._scene_envelopes import SceneEnvelopes, cached_envelope
from workbench.render._scene_picking import PICK_TOLERANCE, Pick, ScenePicking
from workbench.render._scene_postures import ScenePostures, marker_anchor
from workbench.render.mesh_cache import MeshCache, MeshSource

log = logging.getLogger(__name__)

__all__ = [
    "PICK_TOLERANCE",
    "MeshCache",
    "MeshSource",
    "Pick",
    "SceneView",
    "cached_envelope",
    "marker_anchor",
    "style_renderer",
]


#: How far the picked faces' highlight is pulled towards the camera (VTK's coincident
#: topology offset, in depth-buffer units): it must win against the part it lies on.
PATCH_OFFSET_UNITS = -4.0

#: The opacity of a proposed primitive: the part stays visible through it.
PREVIEW_OPACITY = 0.45


def style_renderer(renderer: vtkRenderer) -> None:
    """The workbench's look for a renderer (the GUI's viewport calls it once, snapshots too):
    a light kit (key, fill, back and head lights, so that faces seen obliquely stay lit where
    a lone headlight leaves them black), a soft background gradient and FXAA edge smoothing
    (multisampling is off: ``docs/stack.md``)."""
    lights = vtkLightKit()
    lights.SetKeyLightIntensity(0.85)
    lights.AddLightsToRenderer(renderer)
    renderer.GradientBackgroundOn()
    renderer.SetBackground(*colours.BACKGROUND_BOTTOM_RGB)
    renderer.SetBackground2(*colours.BACKGROUND_TOP_RGB)
    renderer.UseFXAAOn()
    # Depth peeling (translucent surfaces in depth order) costs a third more per frame on
    # llvmpipe; the view turns it on only while a reach envelope is shown (the body
    # sketch's convex shapes blend well enough without).
    renderer.SetUseDepthPeeling(0)
    renderer.SetMaximumNumberOfPeels(6)
    renderer.SetOcclusionRatio(0.05)


class SceneView(ScenePicking, ScenePostures, SceneEnvelopes):
    """The VTK scene of a layout, one actor group per model object (see the module's doc).

    Parameters
    ----------
    layout : Layout
    renderer : vtkRenderer
        Where the actors go; the view never renders (its owner does).
    mesh_loader : callable or mapping, optional
        Where the parts' meshes come from (:data:`MeshSource`: a loader of mesh references
        or a ``part id -> mesh`` mapping), or a :class:`MeshCache` shared with other views
        (a report drawing many pictures of one layout reads and converts each mesh once).
        Without one no part is drawn (render does not read
        files: ``docs/architecture.md``). A part whose mesh cannot be had is left out and its
        error kept in :attr:`errors` (the view does not fail).
    subscribe : bool
        Follow the layout's events (off for a one-off picture).
    results : ResultsModel, optional
        The results to colour the markers and draw the postures by, and what of them is
        still true (:class:`workbench.core.results_model.ResultsModel`: the window's one
        model, shared with its panels); by default a model of the view's own, filled by
        :meth:`set_results`.
    marker_radius_m : float, optional
        The status markers' radius; by default 1 % of the product's diagonal, between 8 and
        25 mm, so that markers read in a picture of the whole product.
    people : bool
        While no posture is shown, draw the person at the product: the manikin the colours
        follow (``ResultsModel.colour_manikin``), else the first, arms hanging, on the
        floor or seat (``group("people")``), so that a layout shows who uses it and where.
    """

    def __init__(self, layout: Layout, renderer: vtkRenderer,
                 mesh_loader: MeshSource | MeshCache | None = None, *,
                 subscribe: bool = True, results: ResultsModel | None = None,
                 marker_radius_m: float | None = None, _cache: MeshCache | None = None,
                 people: bool = False) -> None:
        if not isinstance(layout, Layout):
            raise ValueError(f"layout: expected a Layout, got {type(layout).__name__}")
        if not isinstance(renderer, vtkRenderer):
            raise ValueError(f"renderer: expected a vtkRenderer, got {type(renderer).__name__}")
        self.layout = layout
        self.renderer = renderer
        if _cache is None:
            _cache = mesh_loader if isinstance(mesh_loader, MeshCache) else MeshCache(
                mesh_loader)
        self._cache = _cache
        self._groups: dict[tuple, list[vtkProp]] = {}
        self.errors: dict[str, str] = {}
        self._owns_results = results is None
        #: The results shown and what of them is stale (one model for every view).
        self.results = ResultsModel(layout) if results is None else results
        self._results_shown = self.results.results  # the document the posture was drawn from
        self._posture: tuple[str, str, str | None] | None = None
        self._body_cache: dict[tuple, tuple] = {}  # (manikin, arms used, ...) -> sketch
        # point id -> (the point its actors were built for, their status colour, the shift
        # applied to them since): a moved point's actors are shifted, not rebuilt
        self._points_built: dict[str, tuple] = {}
        self._posture_points: np.ndarray | None = None  # (k, 3) for the camera
        self._posture_meta: dict = {}
        self._envelopes: set[tuple[str, str]] = set()
        self._highlighted: str | None = None
        self._preview = None  # the proposed primitive shown, if any
        self._patch: tuple[str, np.ndarray] | None = None  # (part id, face ids) shown
        self._picker: vtkCellPicker | None = None
        self._occluders_built: tuple | None = None  # (key, Occluders, the polys kept)
        self._connections: list[tuple] = []
        self._closed = False
        self._people = people
        self._people_key: tuple | None = None  # what the person drawn was drawn from
        self._seen_through: dict[str, float] = {}  # part id -> its opacity before
        for part in layout.parts:
            self._build_part(part.id)
        self.marker_radius_m = (self._auto_marker_radius() if marker_radius_m is None
                                else float(marker_radius_m))
        for point in layout.points:
            self._build_point(point.id)
        self._build_people()
        self.results.changed.connect(self._on_results_changed)
        if subscribe:
            ev = layout.events
            self._connections += connect_all(((ev.part_added, self._on_part_added),
                                              (ev.part_removed, self._on_part_removed),
                                              (ev.part_changed, self._on_part_changed),
                                              (ev.point_added, self._on_point_added),
                                              (ev.point_removed, self._on_point_removed),
                                              (ev.point_changed, self._on_point_changed),
                                              (ev.manikin_added, self._on_manikin_added),
                                              (ev.manikin_removed, self._on_manikin_removed),
                                              (ev.manikin_changed, self._on_manikin_changed)))

    # -- groups -----------------------------------------------------------------------------
    def _set_group(self, key: tuple, props: list[vtkProp]) -> None:
        self._remove_group(key)
        if props:
            for p in props:
                self.renderer.AddViewProp(p)
            self._groups[key] = props

    def _remove_group(self, key: tuple) -> None:
        for p in self._groups.pop(key, []):
            self.renderer.RemoveViewProp(p)

    def group(self, kind: str, *ids: str) -> tuple[vtkProp, ...]:
        """The actors of one object: ``group("point", "knob_1")``, ``group("part", id)``,
        ``group("posture", manikin_id)``, ``group("envelope", manikin_id, side)``,
        ``group("highlight")``. Empty when it has none."""
        return tuple(self._groups.get((kind, *ids), ()))

    @property
    def groups(self) -> dict[tuple, tuple[vtkProp, ...]]:
        """Every group's actors, by ``(kind, *ids)``."""
        return {k: tuple(v) for k, v in self._groups.items()}

    # -- parts ------------------------------------------------------------------------------
    def product_bounds(self) -> np.ndarray | None:
        """``(2, 3)`` min/max corners of the parts drawn (``None`` without any)."""
        boxes = [np.reshape(a.GetBounds(), (3, 2)).T for key, props in self._groups.items()
                 if key[0] == "part" for a in props]
        if not boxes:
            return None
        return np.array([np.min([b[0] for b in boxes], axis=0),
                         np.max([b[1] for b in boxes], axis=0)])

    def _auto_marker_radius(self) -> float:
        b = self.product_bounds()
        diag = 1.0 if b is None else float(np.linalg.norm(b[1] - b[0]))
        return float(np.clip(0.01 * diag, 0.008, 0.025))

    def _build_part(self, part_id: str) -> None:
        part = self.layout.part(part_id)
        try:
            poly, outline, matrix = self._cache.placed(part)
        except Exception as exc:  # a broken file must not take the view down
            self.errors[part_id] = f"{part.name or part_id}: {exc}"
            log.warning("part %s not drawn: %s", part_id, str(exc))  # not exc: its frames
            self._remove_group(("part", part_id))
            return
        self.errors.pop(part_id, None)
        mapper = vtkPolyDataMapper()
        mapper.SetInputData(poly)
        mapper.ScalarVisibilityOff()
        actor = vtkActor()
        actor.SetMapper(mapper)
        prop = actor.GetProperty()
        prop.SetColor(*colours.PART_RGB)
        prop.SetAmbient(0.2)
        prop.SetDiffuse(0.8)
        prop.SetSpecular(0.1)
        edges = actors.lines_actor(outline, colours.EDGE_RGB)
        if matrix is not None:
            m = vtkMatrix4x4()
            m.DeepCopy(np.asarray(matrix, dtype=float).ravel())
            actor.SetUserMatrix(m)
            edges.SetUserMatrix(m)
        self._set_group(("part", part_id), [actor, edges])

    def _on_part_added(self, part_id: str) -> None:
        self._build_part(part_id)

    def _on_part_changed(self, part_id: str) -> None:
        self._build_part(part_id)
        if self._patch is not None and self._patch[0] == part_id:
            self.set_patch_highlight(None)  # its face ids may name other faces now

    def _on_part_removed(self, part_id: str) -> None:
        self.errors.pop(part_id, None)
        self._remove_group(("part", part_id))
        if self._patch is not None and self._patch[0] == part_id:
            self.set_patch_highlight(None)

    # -- points -----------------------------------------------------------------------------
    def status_of(self, point_id: str) -> str | None:
        """The status the point's marker shows: :meth:`ResultsModel.marker_status` (the
        chosen manikin's, or the worst; ``None``: unknown or stale)."""
        return self.results.marker_status(point_id)

    def _build_point(self, point_id: str) -> None:
        point = self.layout.point(point_id)
        built = self._points_built.get(point_id)
        status = self.status_of(point_id)
        if built is not None and built[1] == status and ("point", point_id) in self._groups:
            delta = _translation_between(built[0], point)
            if delta is not None:
                # Moved only (a drag): the same actors, shifted; nothing is rebuilt.
                offset = built[2] + delta
                for prop in self._groups[("point", point_id)]:
                    prop.SetPosition(*offset)
                self._points_built[point_id] = (point, status, offset)
                if self._highlighted == point_id:
                    for prop in self._groups.get(("highlight",), ()):
                        prop.AddPosition(*delta)
                return
        self._points_built[point_id] = (point, status, np.zeros(3))
        props: list[vtkProp] = [actors.primitive_actor(point.primitive)]
        if point.left is not None:
            props.append(actors.primitive_actor(point.left.primitive))
        base, up = marker_anchor(point.primitive)
        r = self.marker_radius_m
        head = base + np.array([0.0, 0.0, up + 0.025 + r])
        props.append(actors.point_marker(head, colours.status_rgb(self.status_of(point_id)),
                                         r, stem_from=base))
        self._set_group(("point", point_id), props)
        if self._highlighted == point_id:
            self._build_highlight()

    def hide_markers(self) -> None:
        """Hide every point's status marker (its ball on a stem), the fitted primitives kept:
        for a picture that marks the points its own way (the report's overview rings them,
        ``render.overview_marks``). A point rebuilt afterwards shows its marker again."""
        for point in self.layout.points:
            n = 1 if point.left is None else 2  # the primitives come first, then the marker
            for prop in self._groups.get(("point", point.id), [])[n:]:
                prop.VisibilityOff()

    def marker_position(self, point_id: str) -> np.ndarray:
        """Where the point's status marker's centre is (product frame, metres)."""
        base, up = marker_anchor(self.layout.point(point_id).primitive)
        return base + np.array([0.0, 0.0, up + 0.025 + self.marker_radius_m])

    def _on_point_added(self, point_id: str) -> None:
        self._build_point(point_id)

    def _on_point_changed(self, point_id: str) -> None:
        if self._posture is not None and self._posture[0] == point_id:
            self.clear_posture()
        self._build_point(point_id)

    def _on_point_removed(self, point_id: str) -> None:
        self._remove_group(("point", point_id))
        self._points_built.pop(point_id, None)
        if self._posture is not None and self._posture[0] == point_id:
            self.clear_posture()
        if self._highlighted == point_id:
            self.highlight(None)

    # -- manikins ---------------------------------------------------------------------------
    def _on_manikin_added(self, manikin_id: str) -> None:
        self._build_people()  # the first one comes to the product

    def _on_manikin_changed(self, manikin_id: str) -> None:
        if self._posture is not None and self._posture[1] == manikin_id:
            self.clear_posture()
        self._build_people()
        for mid, side in list(self._envelopes):
            if mid == manikin_id:
                self._build_envelope(mid, side)

    def _on_manikin_removed(self, manikin_id: str) -> None:
        if self._posture is not None and self._posture[1] == manikin_id:
            self.clear_posture()
        self._build_people()
        for mid, side in list(self._envelopes):
            if mid == manikin_id:
                self._envelopes.discard((mid, side))
                self._remove_group(("envelope", mid, side))
        self._update_peeling()

    # -- results ----------------------------------------------------------------------------
    def set_results(self, results) -> None:
        """Show these results (a results dict or an ``AnalysisResult``; ``None`` clears
        them): :meth:`ResultsModel.set_results` of the view's model, which every view of it
        hears."""
        self.results.set_results(results)

    def _on_results_changed(self) -> None:
        """The results were replaced or went stale, or a live cell came or went: the
        markers whose status changed are recoloured; new results redraw the posture shown
        (or take it away when they have no such cell)."""
        if self._closed:
            return
        for point in self.layout.points:
            built = self._points_built.get(point.id)
            if built is None or built[1] != self.status_of(point.id):
                self._build_point(point.id)
        self._build_people()  # whom the colours follow, where the placement check put them
        if self.results.results is not self._results_shown:
            self._results_shown = self.results.results
            if self._posture is not None:
                try:
                    self.show_posture(*self._posture)
                except (KeyError, ValueError, TypeError):  # no such cell, or not drawable
                    self.clear_posture()

    def cell(self, point_id: str, manikin_id: str) -> dict | None:
        """The results cell of a point and a manikin as it is still true (``None`` if
        absent or stale), or the live one of a point being dragged."""
        return self.results.current_cell(point_id, manikin_id)


    # -- selection --------------------------------------------------------------------------
    def highlight(self, point_id: str | None) -> None:
        """Mark one point as selected (a halo round its marker and its primitive outlined);
        ``None`` clears it."""
        if point_id is not None:
            self.layout.point(point_id)  # KeyError if unknown
        self._highlighted = point_id
        self._build_highlight()

    def _build_highlight(self) -> None:
        if self._highlighted is None:
            self._remove_group(("highlight",))
            return
        point = self.layout.point(self._highlighted)
        halo = actors.point_marker(self.marker_position(point.id), colours.HIGHLIGHT_RGB,
                                   1.7 * self.marker_radius_m)
        halo.GetProperty().SetOpacity(0.3)
        props: list[vtkProp] = [halo]
        prims = [point.primitive] + ([point.left.primitive] if point.left is not None else [])
        for prim in prims:
            props.append(actors.primitive_actor(prim, colours.HIGHLIGHT_RGB))
        self._set_group(("highlight",), props)


    # -- previews ---------------------------------------------------------------------------
    def set_preview(self, primitive) -> None:
        """Show a proposed primitive (a fit the user has not accepted yet) translucent in
        :data:`colours.PREVIEW_RGB`; ``None`` takes it away. Replaces any preview shown."""
        if primitive is None:
            self._preview = None
            self._remove_group(("preview",))
            return
        actor = actors.primitive_actor(primitive, colours.PREVIEW_RGB, PREVIEW_OPACITY)
        actor.PickableOff()
        self._preview = primitive
        self._set_group(("preview",), [actor])

    @property
    def preview(self):
        """The proposed primitive shown (``None``: none)."""
        return self._preview

    def set_patch_highlight(self, part_id: str | None, face_ids=None) -> None:
        """Draw the faces a pick selected on a part (all of them when ``face_ids`` is
        omitted) in :data:`colours.PATCH_RGB`, pulled slightly towards the camera so they
        cover the part's own surface; ``None`` clears it.

        Raises
        ------
        KeyError
            If the layout has no such part.
        ValueError
            If the part has no mesh in the view, or a face id is out of range.
        """
        if part_id is None:
            self._patch = None
            self._remove_group(("patch",))
            return
        part = self.layout.part(part_id)  # KeyError if unknown
        if part_id in self.errors or not self._groups.get(("part", part_id)):
            raise ValueError(f"part_id: part {part_id!r} is not drawn "
                             f"({self.errors.get(part_id, 'no mesh')})")
        vertices, faces = self._cache.arrays(part)
        faces = np.asarray(faces)
        if face_ids is None:
            ids = np.arange(len(faces))
        else:
            ids = np.unique(np.asarray(face_ids).reshape(-1))
            if ids.size == 0 or not np.issubdtype(ids.dtype, np.integer):
                raise ValueError("face_ids: expected a non-empty sequence of face indices")
            if ids[0] < 0 or ids[-1] >= len(faces):
                raise ValueError(f"face_ids: face indices must be in [0, {len(faces) - 1}]")
        poly = actors.polydata_from_arrays(vertices, faces[ids])
        mapper = vtkPolyDataMapper()
        mapper.SetInputData(poly)
        mapper.ScalarVisibilityOff()
        mapper.SetRelativeCoincidentTopologyPolygonOffsetParameters(-1.0, PATCH_OFFSET_UNITS)
        actor = vtkActor()
        actor.SetMapper(mapper)
        prop = actor.GetProperty()
        prop.SetColor(*colours.PATCH_RGB)
        prop.SetAmbient(0.35)
        prop.SetDiffuse(0.65)
        prop.BackfaceCullingOff()
        actor.PickableOff()
        self._patch = (part_id, ids)
        self._set_group(("patch",), [actor])

    @property
    def patch_highlight(self) -> tuple[str, np.ndarray] | None:
        """``(part id, sorted face ids)`` of the highlighted faces (``None``: none)."""
        return self._patch

    # -- cameras ----------------------------------------------------------------------------
    def view(self, name: str = "iso") -> None:
        """Set a standard camera: ``"front"``, ``"back"``, ``"top"``, ``"side"`` (from the
        person's right), ``"left"``, ``"right"``, ``"iso"``, ``"fit"`` (reframe the current
        direction) or ``"posture"`` (the shown posture from a direction that shows it; the
        iso view when none is shown) or ``"hand"`` (its hand on the control, close up)."""
        if name in ("posture", "hand"):
            if self._posture_points is None:
                name = "iso"
            elif name == "hand":
                self._hand_camera()
                return
            else:
                self._posture_camera()
                self._remember_posture_direction()
                return
        cameras.set_view(self.renderer, name)

    #: ``(posture shown, direction)`` of the last ``view("posture")``: the side a close-up
    #: of the same posture looks from.
    _posture_direction: tuple | None = None

    def _remember_posture_direction(self) -> None:
        camera = self.renderer.GetActiveCamera()
        direction = np.subtract(camera.GetPosition(), camera.GetFocalPoint())
        self._posture_direction = (self._posture, direction / np.linalg.norm(direction))

    def _hand_camera(self) -> None:
        """``view("hand")``: the shown posture's hand(s) on the control, close up
        (``render._scene_closeup``), from the side ``view("posture")`` chose for it."""
        shown = self._posture_direction
        if shown is None or shown[0] != self._posture:
            self._posture_camera()
            self._remember_posture_direction()
            shown = self._posture_direction
        closeup_camera(self, shown[1])


    # -- copies and teardown ----------------------------------------------------------------
    def clone_into(self, renderer: vtkRenderer) -> SceneView:
        """The same scene (results, posture, envelopes, selection) in another renderer,
        sharing the mesh data and not following the layout's events: what a snapshot
        draws, so the GUI's window and its OpenGL resources are never touched."""
        other = SceneView(self.layout, renderer, subscribe=False, results=self.results,
                          marker_radius_m=self.marker_radius_m, _cache=self._cache)
        if self._posture is not None:
            other.show_posture(*self._posture)
        for mid, side in self._envelopes:
            other.set_reach_envelope(mid, side, True)
        if self._highlighted is not None:
            other.highlight(self._highlighted)
        return other

    def close(self) -> None:
        """Disconnect from the layout and take every actor out of the renderer."""
        if self._closed:
            return
        disconnect_all(self._connections)
        self.results.changed.disconnect(self._on_results_changed)
        if self._owns_results:
            self.results.close()
        for key in list(self._groups):
            self._remove_group(key)
        self._preview = None
        self._patch = None
        self._picker = None
        self._body_cache.clear()
        self._occluders_built = None
        self._closed = True


def _translation_between(old: InteractionPoint, new: InteractionPoint) -> np.ndarray | None:
    """``new`` is ``old`` translated (its primitives, and nothing else, moved by one
    vector): that vector; otherwise None."""
    if old.id != new.id or (old.left is None) != (new.left is None) or \
            (old.label, old.grasp_mode, old.hand, old.part, old.task) != \
            (new.label, new.grasp_mode, new.hand, new.part, new.task):
        return None
    pairs = [(old.primitive, new.primitive)]
    if old.left is not None:
        if old.left.grasp_mode != new.left.grasp_mode:
            return None
        pairs.append((old.left.primitive, new.left.primitive))
    delta = None
    for a, b in pairs:
        da, db = a.to_dict(), b.to_dict()
        where = "centre" if "centre" in da else "position"
        if da.keys() != db.keys() or where not in da:
            return None
        for key in da:
            if key == where:
                continue
            if isinstance(da[key], str) or isinstance(db[key], str):
                if da[key] != db[key]:
                    return None
            elif not np.allclose(da[key], db[key], rtol=0.0, atol=1e-12):
                return None
        d = np.asarray(db[where], dtype=float) - np.asarray(da[where], dtype=float)
        if delta is not None and not np.allclose(d, delta, rtol=0.0, atol=1e-12):
            return None
        delta = d
    return delta


