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

import dataclasses
import logging
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from vtkmodules.vtkCommonDataModel import vtkPolyData
from vtkmodules.vtkCommonMath import vtkMatrix4x4
from vtkmodules.vtkFiltersSources import vtkSuperquadricSource
from vtkmodules.vtkRenderingCore import (
    vtkActor,
    vtkCellPicker,
    vtkLightKit,
    vtkPolyDataMapper,
    vtkProp,
    vtkRenderer,
)

from workbench.core import grasps
from workbench.core.arm import JOINT_NAMES, Arm
from workbench.core.envelope import ReachEnvelope, reach_envelope
from workbench.core.kinematics import forward
from workbench.core.primitives import Box, Cylinder, PushPoint, Rod, Sphere
from workbench.core.results_model import ResultsModel
from workbench.core.scene import (
    InteractionPoint,
    Layout,
    ManikinPlacement,
    connect_all,
    disconnect_all,
)
from workbench.core.transforms import check_finite
from workbench.render import actors, cameras, colours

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

log = logging.getLogger(__name__)

#: The body sketch drawn with a posture is context: faint, so that it never hides the arm.
BODY_OPACITY = 0.3

#: The grasp the reach envelope is drawn for: a 30 mm handle in a power grip, the
#: ``Arm.from_anthropometry`` default.
ENVELOPE_GRASP_SIZE_M = 0.015

#: The cell picker's tolerance, as a fraction of the render window's diagonal: a pick is a
#: ray-triangle intersection, so this only matters on a part's silhouette.
PICK_TOLERANCE = 0.0005

#: How far the picked faces' highlight is pulled towards the camera (VTK's coincident
#: topology offset, in depth-buffer units): it must win against the part it lies on.
PATCH_OFFSET_UNITS = -4.0

#: The opacity of a proposed primitive: the part stays visible through it.
PREVIEW_OPACITY = 0.45


@dataclass(frozen=True, eq=False)
class Pick:
    """What is under a position of the 3D view: a part's face.

    Attributes
    ----------
    part_id : str
    face_id : int
        An index into the faces of ``MeshCache.arrays(part)``, the same numbering
        :func:`workbench.core.patches.grow_patch` and ``fit_primitive`` take.
    position : (3,) float
        Where the view ray meets the face, product frame, metres.
    normal : (3,) float
        The face's unit normal (its winding's outward side), product frame.
    """

    part_id: str
    face_id: int
    position: np.ndarray
    normal: np.ndarray


#: Where the parts' geometry comes from (render may not import io: the caller hands it in).
#: Either a callable ``loader(mesh_ref)`` returning the file's parts in metres, product frame,
#: placement applied (a ``workbench.io.meshes.LoadedMesh``, or ``(name, vertices, faces)``
#: triples), e.g. ``lambda ref: load_mesh(ref.path, units=ref.units,
#: placement=ref.placement)``; or a mapping ``part id -> mesh`` (``(vertices, faces)`` or an
#: object with ``.vertices`` and ``.faces``, as ``workbench.io.geometry.load_part_meshes``
#: returns).
MeshSource = Callable[[object], object] | Mapping[str, object]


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


def _as_arrays(mesh) -> tuple[np.ndarray, np.ndarray]:
    if hasattr(mesh, "vertices") and hasattr(mesh, "faces"):
        return np.asarray(mesh.vertices), np.asarray(mesh.faces)
    v, f = mesh
    return np.asarray(v), np.asarray(f)


def _file_parts(loaded) -> list[tuple[str, np.ndarray, np.ndarray]]:
    parts = loaded.parts if hasattr(loaded, "parts") else loaded
    out = []
    for p in parts:
        if hasattr(p, "name"):
            out.append((p.name, *_as_arrays(p)))
        else:
            name, v, f = p
            out.append((name, np.asarray(v), np.asarray(f)))
    return out


class MeshCache:
    """The parts' meshes as VTK data, shared by a view and its offscreen clones.

    With a loader, each file is read once, keyed by path, units and SHA-256 and asked for
    *without* its placement: a part's placement is applied here, to the cached vertices, so
    that moving a control (a new placement at every step of a drag) never reads its file
    again. Only the latest placement of each part is kept (a drag leaves no trail of
    copies). With a mapping, meshes are keyed by part id and taken as they are (product
    frame). ``vtkPolyData`` is not tied to an OpenGL context, so a snapshot's renderer can
    draw the same data as the GUI's.
    """

    def __init__(self, source: MeshSource | None = None) -> None:
        if source is not None and not (callable(source) or isinstance(source, Mapping)):
            raise ValueError(f"mesh_loader: expected a callable or a mapping, got "
                             f"{type(source).__name__}")
        self.source = source
        self._files: dict[tuple, list[tuple[str, np.ndarray, np.ndarray]]] = {}
        # (file key, node) or (part id,) -> (placement bytes, value)
        self._placed: dict[tuple, tuple[bytes, tuple[np.ndarray, np.ndarray]]] = {}
        self._polys: dict[tuple, tuple[bytes, vtkPolyData]] = {}

    @staticmethod
    def _key(ref) -> tuple:
        return (ref.path, ref.units, ref.sha256)

    def _local_arrays(self, part) -> tuple[np.ndarray, np.ndarray]:
        """The part's node of its file (or all of it) in the file's own frame, metres."""
        ref, node = part.mesh, part.node
        key = self._key(ref)
        if key not in self._files:
            unplaced = dataclasses.replace(ref, placement=np.eye(4))
            self._files[key] = _file_parts(self.source(unplaced))
        parts = self._files[key]
        if node is None:
            offsets = np.cumsum([0] + [len(v) for _, v, _ in parts[:-1]])
            return (np.concatenate([v for _, v, _ in parts]),
                    np.concatenate([f + o for (_, _, f), o in zip(parts, offsets, strict=True)]))
        for name, v, f in parts:
            if name == node:
                return v, f
        names = ", ".join(n for n, _, _ in parts)
        raise ValueError(f"{ref.path}: no node {node!r} (the file has {names})")

    def arrays(self, part) -> tuple[np.ndarray, np.ndarray]:
        """``(vertices, faces)`` of a part in the product frame: one node of its file, or
        all of it, placed."""
        if self.source is None:
            raise ValueError("no mesh loader was given to the view (render does not read "
                             "files itself: pass mesh_loader)")
        if isinstance(self.source, Mapping):
            if part.id not in self.source:
                raise ValueError(f"no geometry for part {part.id!r}")
            return _as_arrays(self.source[part.id])
        key, stamp = self._part_key(part)
        cached = self._placed.get(key)
        if cached is None or cached[0] != stamp:
            v, f = self._local_arrays(part)
            placement = np.asarray(part.mesh.placement, dtype=float)
            if not np.array_equal(placement, np.eye(4)):
                v = np.asarray(v, dtype=float) @ placement[:3, :3].T + placement[:3, 3]
            cached = (stamp, (v, f))
            self._placed[key] = cached
        return cached[1]

    def _part_key(self, part) -> tuple[tuple, bytes]:
        if isinstance(self.source, Mapping):
            return (part.id,), b""
        return ((*self._key(part.mesh), part.node),
                np.asarray(part.mesh.placement, dtype=float).tobytes())

    def _poly(self, kind: str, part, build) -> vtkPolyData:
        key, stamp = self._part_key(part)
        key = (kind, *key)
        cached = self._polys.get(key)
        if cached is None or cached[0] != stamp:
            cached = (stamp, build())
            self._polys[key] = cached
        return cached[1]

    def polydata(self, part) -> vtkPolyData:
        """The part's mesh with its normals, in the product frame (built once per
        placement)."""
        def build() -> vtkPolyData:
            v, f = self.arrays(part)
            return actors.mesh_actor(v, f).GetMapper().GetInput()

        return self._poly("mesh", part, build)

    def edges(self, part) -> vtkPolyData:
        """The part's outline (sharp and open edges) as lines, built once per placement."""
        return self._poly("edges", part, lambda: actors.feature_edges(self.polydata(part)))

    def placed(self, part) -> tuple[vtkPolyData, vtkPolyData, np.ndarray | None]:
        """``(mesh, outline, matrix)`` for drawing a part: the polydata as first built for
        this part's file and node, and the rigid ``(4, 4)`` matrix that takes it from the
        placement it was built at to the part's placement now (``None``: the same).

        What the view draws a moving control with: a new placement costs a matrix on the
        actor, not new normals and outlines at every step of a drag.
        """
        key, stamp = self._part_key(part)
        key = ("placed", *key)
        cached = self._polys.get(key)
        if cached is None:
            cached = (stamp, (self.polydata(part), self.edges(part),
                              np.asarray(getattr(part.mesh, "placement", np.eye(4)),
                                         dtype=float)))
            self._polys[key] = cached
        mesh, outline, built_at = cached[1]
        if cached[0] == stamp:
            return mesh, outline, None
        now = np.asarray(part.mesh.placement, dtype=float)
        inverse = np.eye(4)
        inverse[:3, :3] = built_at[:3, :3].T
        inverse[:3, 3] = -built_at[:3, :3].T @ built_at[:3, 3]
        return mesh, outline, now @ inverse


@lru_cache(maxsize=32)
def _envelope_for(upper_arm_m: float, forearm_m: float, hand_length_m: float,
                  hand_breadth_m: float, side: str) -> ReachEnvelope:
    arm = Arm(upper_arm_m=upper_arm_m, forearm_m=forearm_m,
              hand2grasp=grasps.hand2grasp("cylindrical", ENVELOPE_GRASP_SIZE_M,
                                           hand_length_m, hand_breadth_m),
              side=side, hand_length_m=hand_length_m, hand_breadth_m=hand_breadth_m)
    return reach_envelope(arm)


def cached_envelope(anthropometry, side: str) -> ReachEnvelope:
    """The reach envelope of a manikin's arm holding a 30 mm handle (cached per body)."""
    a = anthropometry
    return _envelope_for(float(a.upper_arm_m), float(a.forearm_m), float(a.hand_length_m),
                         float(a.hand_breadth_m), side)


def marker_anchor(primitive) -> tuple[np.ndarray, float]:
    """Where a control's status marker stands: ``(base point, height above it)``.

    The marker is a pin standing up (+z) from the top of the control, so that it neither
    hides the control in a front or side view nor disappears inside the part: its base is
    the primitive's centre (a push point's contact) and its height the primitive's extent
    above that centre.
    """
    if isinstance(primitive, PushPoint):
        return np.asarray(primitive.position, dtype=float), 0.0
    if isinstance(primitive, Sphere):
        return np.asarray(primitive.centre, dtype=float), float(primitive.radius)
    if isinstance(primitive, Cylinder | Rod):
        a = np.asarray(primitive.axis, dtype=float)
        # the top of a cylinder: half its length along the axis' z, its radius across
        up = 0.5 * primitive.length * abs(a[2]) + primitive.radius * np.sqrt(max(0.0, 1 - a[2]
                                                                                 ** 2))
        return np.asarray(primitive.centre, dtype=float), float(up)
    if isinstance(primitive, Box):
        r = np.asarray(primitive.rotation, dtype=float)
        up = 0.5 * float(np.sum(np.abs(r[2, :]) * np.asarray(primitive.size)))
        return np.asarray(primitive.centre, dtype=float), up
    raise ValueError(f"primitive: unknown type {type(primitive).__name__}")


def _mm_to_m(v) -> np.ndarray | None:
    return None if v is None else np.asarray(v, dtype=float) / 1000.0


class SceneView:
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
    """

    def __init__(self, layout: Layout, renderer: vtkRenderer,
                 mesh_loader: MeshSource | MeshCache | None = None, *,
                 subscribe: bool = True, results: ResultsModel | None = None,
                 marker_radius_m: float | None = None, _cache: MeshCache | None = None) -> None:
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
        self._body_cache: dict[tuple, list[vtkProp]] = {}  # (manikin, arms used) -> sketch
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
        self._connections: list[tuple] = []
        self._closed = False
        for part in layout.parts:
            self._build_part(part.id)
        self.marker_radius_m = (self._auto_marker_radius() if marker_radius_m is None
                                else float(marker_radius_m))
        for point in layout.points:
            self._build_point(point.id)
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
        """The status the point's marker shows: :meth:`ResultsModel.worst` (``None``:
        unknown or stale; a dragged point's live cell speaks for it)."""
        return self.results.worst(point_id)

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
        pass  # nothing is drawn for a manikin until a posture or an envelope is asked for

    def _on_manikin_changed(self, manikin_id: str) -> None:
        if self._posture is not None and self._posture[1] == manikin_id:
            self.clear_posture()
        for mid, side in list(self._envelopes):
            if mid == manikin_id:
                self._build_envelope(mid, side)

    def _on_manikin_removed(self, manikin_id: str) -> None:
        if self._posture is not None and self._posture[1] == manikin_id:
            self.clear_posture()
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

    # -- postures ---------------------------------------------------------------------------
    def clear_posture(self) -> None:
        """Take the shown posture away."""
        self._posture = None
        self._posture_points = None
        self._posture_meta = {}
        self._remove_group(("posture",))

    def show_posture(self, point_id: str, manikin_id: str, side: str | None = None) -> None:
        """Draw the manikin's arm(s) as the results have them at the point.

        The arm(s) the cell used (``side`` to pick one of a two-handed cell), the hand closed
        as its grasp mode holds, a small triad at the grasp frame, a faint sketch of the
        body for orientation, and, when the control is out of reach, a line in the status
        colour from the hand's grasp point to the control. Replaces any posture shown.

        Raises
        ------
        KeyError
            If the layout has no such point or manikin, or the results no such cell.
        """
        cell = self.cell(point_id, manikin_id)
        if cell is None:
            raise KeyError(f"no (current) results for point {point_id!r} and manikin "
                           f"{manikin_id!r}: call set_results first")
        hands = [h for h in cell.get("hands", []) if "elbow_mm" in h]
        if side is not None:
            hands = [h for h in hands if h["hand"] == side]
        self.show_hands(point_id, manikin_id, hands, cell.get("status"))
        self._posture = (point_id, manikin_id, side)

    def show_hands(self, point_id: str, manikin_id: str, hands: list[dict],
                   status: str | None) -> None:
        """Draw arms given as results hand dicts (``shoulder_mm``, ``elbow_mm``, ``wrist_mm``,
        ``grasp_mm``, ``q_deg``, ``hand``): a cell's posture, one stage of the algorithm
        (``core.stages.stage_postures``) or a live posture during a drag. Replaces any
        posture shown; the colour of an out-of-reach line follows ``status``."""
        point = self.layout.point(point_id)
        manikin = self.layout.manikin(manikin_id)
        self._posture = (point_id, manikin_id, None)
        props: list[vtkProp] = []
        pts = []
        for h in hands:
            arm_props, arm_pts = self._arm_props(point, manikin, h, status)
            props += arm_props
            pts += arm_pts
        used = {h["hand"] for h in hands}
        body_key = (manikin, frozenset(used))
        body_props = self._body_cache.get(body_key)
        if body_props is None:  # the same sketch for every posture of this manikin
            if len(self._body_cache) >= 8:
                self._body_cache.clear()
            body_props = self._body_cache[body_key] = self._body_props(manikin, used)
        props += body_props
        pts.append(manikin.shoulder2world("right")[:3, 3])
        pts.append(manikin.shoulder2world("left")[:3, 3])
        self._set_group(("posture",), props)
        self._posture_points = np.array(pts) if pts else None
        body = manikin.body2world()
        self._posture_meta = {
            "forward": body[:3, 1], "point": point_id, "manikin": manikin_id,
            "arms": [(h["hand"], _mm_to_m(h["shoulder_mm"]), _mm_to_m(h["elbow_mm"]),
                      _mm_to_m(h["wrist_mm"]), _mm_to_m(h["grasp_mm"])) for h in hands],
            "lateral": {s: body[:3, 0] * (1.0 if s == "right" else -1.0)
                        for s in ("right", "left")},
            "body_polys": [p.GetMapper().GetInput() for p in body_props],
            # the head and the shoulders are framed too: a person, not a floating arm
            "context": self._upper_body_points(manikin),
        }

    def _arm_props(self, point: InteractionPoint, manikin: ManikinPlacement, hand: dict,
                   status: str | None):
        side = hand["hand"]
        s = _mm_to_m(hand["shoulder_mm"])
        e = _mm_to_m(hand["elbow_mm"])
        w = _mm_to_m(hand["wrist_mm"])
        g = _mm_to_m(hand["grasp_mm"])
        a = manikin.anthropometry
        try:
            hg = point.grasp(side)
            mode = hg.grasp_mode
            arm = _arm_for(a, side, mode, grasps.grasp_size_m(hg.primitive, mode))
            q = np.radians([hand["q_deg"][n] for n in JOINT_NAMES])
            frames = forward(arm, q)
            s2w = manikin.shoulder2world(side)
            hand_frame = s2w @ frames.hand
            grasp_frame = s2w @ frames.grasp
        except (ValueError, KeyError) as exc:  # stale or foreign results: guess the hand
            log.info("hand orientation of %s/%s not computed: %s", point.id, manikin.id,
                     str(exc))
            mode, hand_frame = None, None
            grasp_frame = np.eye(4)
            if "grasp_axes" in hand:
                grasp_frame[:3, :3] = np.asarray(hand["grasp_axes"], dtype=float)
        # Positions are the results' (authoritative); the frames give the orientations.
        grasp_frame = np.array(grasp_frame)
        grasp_frame[:3, 3] = g
        if hand_frame is not None:
            hand_frame = np.array(hand_frame)
            hand_frame[:3, 3] = w
        scale = a.stature_m / 1.755  # the default radii are a 50th-percentile man's
        radii = tuple(r * scale for r in actors.ARM_RADII_M)
        parts = actors.arm_actors(e, w, grasp_frame, s, radii, hand_frame=hand_frame,
                                  side=side, hand_length_m=a.hand_length_m,
                                  hand_breadth_m=a.hand_breadth_m, grasp_mode=mode)
        props: list[vtkProp] = list(parts.values())
        shortfall = float(hand.get("shortfall_mm") or 0.0) / 1000.0
        if shortfall > 0.002:
            base, _ = marker_anchor(point.grasp(side).primitive if point.hand != "both"
                                    or side == "right" or point.left is None
                                    else point.left.primitive)
            props.append(actors.capsule_actor(g, base, 0.003, colours.status_rgb(status)))
        return props, [s, e, w, g]

    @staticmethod
    def _upper_body_points(manikin: ManikinPlacement) -> list[np.ndarray]:
        """The shoulders and the chin: framed with the arm so that the picture shows a
        person's shoulders, not a floating arm (the top of the head may be cut)."""
        body = manikin.body2world()
        rs = manikin.shoulder2world("right")[:3, 3]
        ls = manikin.shoulder2world("left")[:3, 3]
        return [rs, ls, 0.5 * (rs + ls) + 0.12 * body[:3, 2]]

    def _body_props(self, manikin: ManikinPlacement, used: set[str]) -> list[vtkProp]:
        """A faint sketch of the manikin: torso, head and the arms not in use, hanging."""
        a = manikin.anthropometry
        body = manikin.body2world()
        rs = manikin.shoulder2world("right")[:3, 3]
        ls = manikin.shoulder2world("left")[:3, 3]
        mid = 0.5 * (rs + ls)
        up = body[:3, 2]
        seated = manikin.posture == "seated"
        ground = body[:3, 3]
        bottom = ground + up * (0.04 if seated else 0.52 * a.stature_m)
        top_of_head = ground + up * (a.sitting_height_m if seated else a.stature_m)
        props: list[vtkProp] = []
        half_w = 0.5 * float(np.linalg.norm(rs - ls))
        torso_top = mid + 0.035 * up  # the acromions sit above the joint centres
        height = float(np.dot(torso_top - bottom, up))
        props.append(_rounded_box(0.5 * (torso_top + bottom), body[:3, :3],
                                  (2 * half_w * 0.92, 0.22 * a.stature_m / 1.755, height)))
        head_r = 0.095 * a.stature_m / 1.755
        head = top_of_head - up * head_r * 1.1
        props.append(actors.capsule_actor(torso_top, head - up * head_r * 0.6, 0.05,
                                          colours.BODY_RGB))
        props.append(actors.capsule_actor(head - 0.2 * head_r * up, head + 0.2 * head_r * up,
                                          head_r, colours.BODY_RGB))
        for side in ("right", "left"):
            if side in used:
                continue
            s = rs if side == "right" else ls
            lateral = body[:3, 0] * (1.0 if side == "right" else -1.0)
            e = s - up * a.upper_arm_m * 0.99 + lateral * 0.03
            w = e - up * a.forearm_m * 0.94 + body[:3, 1] * 0.08
            props.append(actors.capsule_actor(s, e, 0.038, colours.BODY_RGB))
            props.append(actors.capsule_actor(e, w, (0.032, 0.024), colours.BODY_RGB))
        for p in props:
            p.GetProperty().SetOpacity(BODY_OPACITY)
        return props

    # -- envelopes --------------------------------------------------------------------------
    def set_reach_envelope(self, manikin_id: str, side: str, visible: bool = True) -> None:
        """Show or hide the reach envelope of a manikin's arm (built once per body, about
        a second, then cached)."""
        if side not in ("right", "left"):
            raise ValueError(f"side: must be 'right' or 'left', got {side!r}")
        self.layout.manikin(manikin_id)  # KeyError if unknown
        if visible:
            self._envelopes.add((manikin_id, side))
            self._build_envelope(manikin_id, side)
        else:
            self._envelopes.discard((manikin_id, side))
            self._remove_group(("envelope", manikin_id, side))
        self._update_peeling()

    def _update_peeling(self) -> None:
        # the envelope's folds need translucency in depth order (see style_renderer)
        self.renderer.SetUseDepthPeeling(1 if self._envelopes else 0)

    def _build_envelope(self, manikin_id: str, side: str) -> None:
        m = self.layout.manikin(manikin_id)
        env = cached_envelope(m.anthropometry, side)
        self._set_group(("envelope", manikin_id, side),
                        [actors.reach_envelope_actor(env, m.shoulder2world(side))])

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

    # -- picking ----------------------------------------------------------------------------
    def _part_actors(self) -> dict[int, tuple[str, vtkActor]]:
        """The parts' surface actors (not their outlines), by the actor's address."""
        out = {}
        for key, props in self._groups.items():
            if key[0] == "part" and props:
                out[id(props[0])] = (key[1], props[0])
        return out

    def _face_of_cell(self, part_id: str, cell_id: int, position: np.ndarray) -> int:
        """The face of the part's arrays that the picked cell of its polydata is.

        ``MeshCache.polydata`` runs the arrays through ``vtkPolyDataNormals``, which keeps
        one cell per triangle in order (it splits points, not cells), so the ids agree; if a
        future filter ever changed the cell count, the face nearest the picked position is
        taken instead (found by the centroids: a fallback, not the normal path).
        """
        part = self.layout.part(part_id)
        vertices, faces = self._cache.arrays(part)
        poly = self._cache.polydata(part)
        if poly.GetNumberOfCells() == len(faces) and 0 <= cell_id < len(faces):
            return int(cell_id)
        centroids = np.asarray(vertices, dtype=float)[np.asarray(faces)].mean(axis=1)
        return int(np.argmin(np.linalg.norm(centroids - position, axis=1)))

    def pick_part(self, x: float, y: float) -> Pick | None:
        """The part's face under a display position, or ``None`` (background, a marker...).

        Parameters
        ----------
        x, y : float
            VTK display coordinates: render-window pixels, origin bottom-left.

        Only the parts' surfaces are candidates (``PickFromList``): markers, primitives, the
        posture and the previews never hide a part from the pick. A translucent part is
        picked like an opaque one; a hidden one (visibility off) is not.
        """
        candidates = self._part_actors()
        if not candidates:
            return None
        if self._picker is None:
            self._picker = vtkCellPicker()
            self._picker.SetTolerance(PICK_TOLERANCE)
            self._picker.PickFromListOn()
        picker = self._picker
        picker.InitializePickList()
        for _, actor in candidates.values():
            picker.AddPickList(actor)
        # the picker's ray ends at the clipping planes: fit them to the scene first, as a
        # render would (the camera may have moved since the last frame)
        self.renderer.ResetCameraClippingRange()
        try:
            if not picker.Pick(float(x), float(y), 0.0, self.renderer):
                return None
            actor = picker.GetActor()
            hit = candidates.get(id(actor)) if actor is not None else None
            if hit is None or picker.GetCellId() < 0:
                return None
            part_id = hit[0]
            position = np.array(picker.GetPickPosition(), dtype=float)
            face_id = self._face_of_cell(part_id, int(picker.GetCellId()), position)
            vertices, faces = self._cache.arrays(self.layout.part(part_id))
            tri = np.asarray(vertices, dtype=float)[np.asarray(faces)[face_id]]
            normal = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            length = float(np.linalg.norm(normal))
            if length > 0.0:
                normal = normal / length
            else:  # a degenerate face: the picker's interpolated normal
                normal = np.array(picker.GetPickNormal(), dtype=float)
        finally:
            picker.InitializePickList()  # hold no actor after the pick
        position.setflags(write=False)
        normal.setflags(write=False)
        return Pick(part_id, face_id, position, normal)

    def world_to_display(self, point) -> tuple[float, float]:
        """Where a product-frame point is drawn: VTK display ``(x, y)``, origin bottom-left
        (with the current camera)."""
        p = check_finite(point, "point", (3,))
        self.renderer.SetWorldPoint(float(p[0]), float(p[1]), float(p[2]), 1.0)
        self.renderer.WorldToDisplay()
        x, y, _ = self.renderer.GetDisplayPoint()
        return float(x), float(y)

    def _display_depth(self, point: np.ndarray) -> float:
        self.renderer.SetWorldPoint(float(point[0]), float(point[1]), float(point[2]), 1.0)
        self.renderer.WorldToDisplay()
        return float(self.renderer.GetDisplayPoint()[2])

    def _display_to_world(self, x: float, y: float, z: float) -> np.ndarray:
        self.renderer.SetDisplayPoint(float(x), float(y), float(z))
        self.renderer.DisplayToWorld()
        w = np.array(self.renderer.GetWorldPoint(), dtype=float)
        return w[:3] / w[3]

    def display_ray(self, x: float, y: float) -> tuple[np.ndarray, np.ndarray]:
        """The view ray through a display position: ``(origin, unit direction)``, the
        origin on the near clipping plane (product frame, metres)."""
        near = self._display_to_world(x, y, 0.0)
        far = self._display_to_world(x, y, 1.0)
        d = far - near
        return near, d / np.linalg.norm(d)

    def display_to_world_on_plane(self, x: float, y: float, plane_point,
                                  plane_normal) -> np.ndarray | None:
        """Where the view ray through a display position meets a plane (product frame,
        metres); ``None`` when the ray runs parallel to it.

        What a drag moves a control on: the plane through it facing the camera, so that the
        control follows the mouse at its own depth.
        """
        p0 = check_finite(plane_point, "plane_point", (3,))
        n = check_finite(plane_normal, "plane_normal", (3,))
        length = float(np.linalg.norm(n))
        if length == 0.0:
            raise ValueError("plane_normal: must not be zero")
        n = n / length
        origin, direction = self.display_ray(x, y)
        denom = float(np.dot(direction, n))
        if abs(denom) < 1e-9:
            return None
        t = float(np.dot(p0 - origin, n)) / denom
        return origin + t * direction

    def point_at(self, x: float, y: float, tolerance_px: float = 8.0) -> str | None:
        """The interaction point whose status marker is under a display position.

        A marker is hit when the position lies within its drawn radius plus
        ``tolerance_px`` of its centre (markers are small: a finger-sized target); of several,
        the one whose edge is nearest wins, and of equals the one nearest the camera.
        ``None`` when no marker is that close. ``x, y`` are VTK display coordinates.
        """
        if not tolerance_px >= 0:
            raise ValueError(f"tolerance_px: must be >= 0, got {tolerance_px!r}")
        cam = self.renderer.GetActiveCamera()
        right = np.cross(np.array(cam.GetDirectionOfProjection()), np.array(cam.GetViewUp()))
        right /= max(float(np.linalg.norm(right)), 1e-12)
        best: tuple[float, float, str] | None = None
        for point in self.layout.points:
            if not self._groups.get(("point", point.id)):
                continue
            centre = self.marker_position(point.id)
            depth = self._display_depth(centre)
            if not 0.0 <= depth <= 1.0:  # behind the camera or clipped
                continue
            cx, cy = self.world_to_display(centre)
            ex, ey = self.world_to_display(centre + self.marker_radius_m * right)
            radius_px = float(np.hypot(ex - cx, ey - cy))
            gap = float(np.hypot(float(x) - cx, float(y) - cy)) - radius_px
            if gap <= tolerance_px and (best is None or (gap, depth) < best[:2]):
                best = (gap, depth, point.id)
        return None if best is None else best[2]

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
        iso view when none is shown)."""
        if name == "posture":
            if self._posture_points is None:
                name = "iso"
            else:
                self._posture_camera()
                return
        cameras.set_view(self.renderer, name)

    def _posture_camera(self) -> None:
        meta = self._posture_meta
        arms = meta["arms"]
        point = self.layout.point(meta["point"])
        focus = [p for arm in arms for p in arm[1:]]
        prims = [point.primitive] + ([point.left.primitive] if point.left is not None else [])
        for prim in prims:
            base, _ = marker_anchor(prim)
            focus.append(base)
        focus.append(self.marker_position(point.id) + np.array([0.0, 0.0,
                                                                 self.marker_radius_m]))
        focus += meta["context"]
        pts = np.array(focus)
        margin = 0.06
        bounds = np.stack([pts.min(axis=0) - margin, pts.max(axis=0) + margin])
        if arms:
            side, s, e, w, g = arms[0]
            lateral = meta["lateral"][side]
        else:
            s = e = w = g = pts.mean(axis=0)
            lateral = np.array([1.0, 0.0, 0.0])
        occluders = [self._cache.polydata(p) for p in self.layout.parts
                     if p.id != point.part and p.id not in self.errors]
        occluders += meta["body_polys"]
        direction = cameras.choose_posture_direction(
            s, e, w, g, forward=meta["forward"], lateral=lateral, occluders=occluders)
        cameras.fit_camera(self.renderer, direction, (0.0, 0.0, 1.0), bounds)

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
        self._closed = True


@lru_cache(maxsize=64)
def _arm_for(anthropometry, side: str, mode: str, size_m: float) -> Arm:
    """The arm a posture is drawn with (its hand frame), made once per manikin and grasp:
    a drag redraws the posture at every mouse move."""
    return Arm.from_anthropometry(anthropometry, side, mode, size_m)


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


def _rounded_box(centre, rotation, size) -> vtkActor:
    """A translucent rounded box (a superquadric) for the torso."""
    sq = vtkSuperquadricSource()
    sq.SetAxisOfSymmetry(2)  # z: then Scale is (x, y, z) as given
    sq.SetToroidal(0)
    sq.SetThetaRoundness(0.35)
    sq.SetPhiRoundness(0.35)
    sq.SetThetaResolution(32)
    sq.SetPhiResolution(24)
    sq.SetSize(1.0)
    sq.SetScale(float(size[0]) / 2.0, float(size[1]) / 2.0, float(size[2]) / 2.0)
    sq.Update()
    poly = vtkPolyData()
    poly.ShallowCopy(sq.GetOutput())
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = centre
    return actors._actor(actors._transformed(poly, t), colours.BODY_RGB, BODY_OPACITY)
