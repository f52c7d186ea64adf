"""Pass 2 of reading a layout or session file: the semantics, and the model built from the
file (:mod:`workbench.io.layout_file`)."""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from workbench.core import anthropometry as anthro
from workbench.core.grasps import COMPATIBLE_MODES, GRASP_MODES
from workbench.core.primitives import primitive_from_dict
from workbench.core.scene import (
    HANDS,
    PLACEMENT_ATOL,
    HandGrasp,
    InteractionPoint,
    Layout,
    ManikinPlacement,
    MeshRef,
    Part,
    Task,
)
from workbench.core.transforms import is_number
from workbench.io._layout_base import (
    _KINDS,
    EULER_SEQUENCE,
    Session,
    _clip,
    _PathT,
    _Refused,
    _Report,
)
from workbench.io._layout_checks import _limit_problems, _schema_problems
from workbench.io._layout_json import _kind_of, _m_from_mm, _mm_from_m, _num, _plain, _show
from workbench.io._layout_migrations import _migrate
from workbench.io.layout_schema import (
    LAYOUT_FORMAT,
    SESSION_FORMAT,
    anthropometry_file_keys,
)
from workbench.io.meshes import MeshError, cad_units, file_sha256
from workbench.io.results_file import check_results

# ---------------------------------------------------------------------------------------
# Pass 2: semantics, and the model built from the file
# ---------------------------------------------------------------------------------------
_PRIMITIVE_MM = {"centre": "centre_mm", "radius": "radius_mm", "length": "length_mm",
                 "size": "size_mm", "position": "position_mm"}
_PRIMITIVE_FILE_TO_MODEL = {v: k for k, v in _PRIMITIVE_MM.items()}
_ANTHRO_KEYS = anthropometry_file_keys()


def _absolute_posix(file_path: str, base_dir: Path) -> str:
    if os.path.isabs(file_path):
        return Path(os.path.normpath(file_path)).as_posix()
    return Path(os.path.normpath(os.path.join(base_dir, file_path))).as_posix()


def _relative_posix(model_path: str, base_dir: Path) -> str:
    if not os.path.isabs(model_path):
        return model_path  # already relative to the file's folder: written as given
    try:
        return Path(os.path.relpath(model_path, base_dir)).as_posix()
    except ValueError:  # another drive (Windows): only an absolute path can say where
        return Path(model_path).as_posix()


def _placement_from_file(doc: Mapping[str, Any] | None) -> np.ndarray:
    doc = doc or {}
    t = np.eye(4)
    t[:3, 3] = [_m_from_mm(v) for v in doc.get("position_mm", (0, 0, 0))]
    angles = [_num(v) for v in doc.get("rotation_deg", (0, 0, 0))]
    if not all(math.isfinite(a) for a in angles):
        raise ValueError(f"rotation_deg: must be finite, got {angles}")
    if any(angles):
        from scipy.spatial.transform import Rotation  # here: scipy.spatial takes 0.4 s

        t[:3, :3] = Rotation.from_euler(EULER_SEQUENCE, angles, degrees=True).as_matrix()
    return t


def _readable_angles(rot: np.ndarray) -> list[float]:
    """Euler angles that reproduce ``rot`` to well within PLACEMENT_ATOL, as short as can
    be (90 rather than 90.00000000000001): people read and edit them."""
    if np.array_equal(rot, np.eye(3)):
        return [0.0, 0.0, 0.0]
    from scipy.spatial.transform import Rotation  # here: scipy.spatial takes 0.4 s

    with warnings.catch_warnings():  # gimbal lock: scipy still returns a valid triple
        warnings.simplefilter("ignore")
        raw = Rotation.from_matrix(rot).as_euler(EULER_SEQUENCE, degrees=True)
    for decimals in (0, 3, 6, 9, 12):
        angles = np.round(raw, decimals)
        back = Rotation.from_euler(EULER_SEQUENCE, angles, degrees=True).as_matrix()
        if np.max(np.abs(back - rot)) <= PLACEMENT_ATOL / 10:
            return [float(a) + 0.0 for a in angles]
    return [float(a) + 0.0 for a in raw]


def _is_vector3(value: Any) -> bool:
    return isinstance(value, list) and len(value) == 3 and all(is_number(x) for x in value)


def _direction(value: list) -> list[float]:
    """A file direction as floats. Absurdly long ones (1e308) are scaled down first: their
    norm would overflow to inf and the vector normalise to zero. Ordinary directions pass
    unchanged, so unit vectors stay bit-identical."""
    v = [_num(x) for x in value]
    big = max((abs(x) for x in v if math.isfinite(x)), default=0.0)
    return [x / big for x in v] if big > 1e150 else v


def _primitive_from_file(d: Mapping[str, Any]):
    model = {"kind": d["kind"]}
    for key, value in d.items():
        if key == "kind":
            continue
        name = _PRIMITIVE_FILE_TO_MODEL.get(key)
        if key == "rotation":
            model[key] = [[_num(x) for x in row] for row in value]
        elif name is None:  # a direction: axis, normal
            model[key] = _direction(value)
        elif isinstance(value, list):
            model[name] = [_m_from_mm(x) for x in value]
        else:
            model[name] = _m_from_mm(value)
    return primitive_from_dict(model, path="")


def _primitive_to_file(p) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in p.to_dict().items():
        if key in _PRIMITIVE_MM:
            out[_PRIMITIVE_MM[key]] = (
                [_mm_from_m(x) for x in value] if isinstance(value, list) else _mm_from_m(value)
            )
        else:
            out[key] = value
    return out


class _Reader:
    """Builds model items from a schema-checked document, collecting every problem."""

    def __init__(self, report: _Report, base_dir: Path, check_meshes: bool,
                 broken: list[_PathT], prefix: _PathT) -> None:
        self.report = report
        self.base_dir = base_dir
        self.check_meshes = check_meshes
        self.broken = broken
        self.prefix = prefix
        self._digests: dict[str, str | None] = {}
        self._broken_within: set[_PathT] | None = None

    def is_broken(self, path: _PathT) -> bool:
        """True when the schema (or pass 0) found a problem at ``path`` or inside it."""
        if self._broken_within is None:  # every prefix of every broken path, once
            self._broken_within = {e[:n] for e in self.broken for n in range(len(e) + 1)}
        return path in self._broken_within

    def items(self, doc: Mapping[str, Any], key: str, sound_only: bool = True):
        """(path, item) for every object of a top-level list; only those the schema passed
        unless ``sound_only`` is false (for the checks that run on broken items too)."""
        seq = doc.get(key, [])
        if not isinstance(seq, list):
            return
        for i, item in enumerate(seq):
            path = (*self.prefix, key, i)
            if isinstance(item, dict) and not (sound_only and self.is_broken(path)):
                yield path, item

    def unique_ids(self, doc: Mapping[str, Any], key: str) -> None:
        seq = doc.get(key, [])
        seen: dict[str, int] = {}
        for i, item in enumerate(seq if isinstance(seq, list) else []):
            item_id = item.get("id") if isinstance(item, dict) else None
            if not isinstance(item_id, str):
                continue
            if item_id in seen:
                self.report.add((*self.prefix, key, i, "id"),
                                f"duplicate id {_show(item_id)} (also {key}[{seen[item_id]}])")
            else:
                seen[item_id] = i

    # -- items ------------------------------------------------------------------------------
    def mesh(self, path: _PathT, d: Mapping[str, Any]) -> MeshRef | None:
        try:
            ref = MeshRef(
                path=_absolute_posix(d["path"], self.base_dir),
                units=d["units"],
                sha256=d.get("sha256"),
                placement=_placement_from_file(d.get("placement")),
                split=d.get("split", "auto"),
            )
        except ValueError as exc:
            self.report.model_error(path, exc, {"rotation_deg": "placement.rotation_deg"})
            return None
        if self.check_meshes:
            self._check_mesh_file(path, d["path"], ref)
        return ref

    def _check_mesh_file(self, path: _PathT, shown: str, ref: MeshRef) -> None:
        where = (*path, "path")
        shown, looked = _clip(shown, 200), _clip(ref.path, 200)  # a path may be 4096 long
        if not os.path.exists(ref.path):
            self.report.add(where, f"mesh file not found: {shown} (looked for {looked})")
            return
        if not os.path.isfile(ref.path):
            self.report.add(where, f"{shown} is not a file ({looked})")
            return
        self._check_cad_units(path, shown, ref)
        if ref.sha256 is None:
            return
        if ref.path not in self._digests:
            try:
                self._digests[ref.path] = file_sha256(ref.path)
            except MeshError as exc:
                self.report.add(where, str(exc))
                self._digests[ref.path] = None
        digest = self._digests[ref.path]
        if digest is not None and digest != ref.sha256:
            self.report.warn(where, f"{shown} has changed since the layout recorded it (its "
                                    "SHA-256 differs); check the parts and points on it")

    def _check_cad_units(self, path: _PathT, shown: str, ref: MeshRef) -> None:
        """A STEP's or IGES's ``units`` says the unit the file declares: OpenCASCADE reads
        it in that unit whatever the layout says (``meshes.cad_units``, as the loader)."""
        cad = cad_units(ref.path, ref.units)
        where = (*path, "units")
        if cad is None:
            return
        if cad.verdict == "contradicts":
            self.report.add(where, f"{ref.units!r} contradicts {shown}, which declares "
                                   f"{cad.declared}: OpenCASCADE reads a {cad.fmt} in the unit "
                                   f"it declares, so write {cad.write!r}")
        elif cad.verdict == "reader" and cad.unit is not None:
            self.report.warn(where, f"{ref.units!r} is the unit OpenCASCADE hands a {cad.fmt} "
                                    f"over in, which layouts had to say before; {shown} "
                                    f"declares {cad.declared}: write {cad.unit!r}")

    def part(self, path: _PathT, d: Mapping[str, Any], meshes: Mapping[str, MeshRef | None]
             ) -> Part | None:
        mesh_id = d.get("mesh")
        if isinstance(mesh_id, str) and mesh_id not in meshes:
            self.report.add((*path, "mesh"), f"no mesh with id {_show(mesh_id)}")
            return None
        if self.is_broken(path) or meshes.get(mesh_id) is None:
            return None  # its own problems (or its mesh entry's) are reported already
        try:
            return Part(d["id"], d["name"], meshes[mesh_id], d.get("node"))
        except ValueError as exc:  # pragma: no cover - the schema holds every rule
            self.report.model_error(path, exc)
            return None

    def task(self, path: _PathT, d: Mapping[str, Any] | None) -> tuple[bool, Task | None]:
        if d is None:
            return True, None
        try:
            return True, Task(
                d["kind"],
                angle_deg=_num(d["angle_deg"]) if "angle_deg" in d else None,
                distance_m=_m_from_mm(d["distance_mm"]) if "distance_mm" in d else None,
                direction=_direction(d["direction"]) if "direction" in d else None,
                pivot=[_m_from_mm(v) for v in d["pivot_mm"]] if "pivot_mm" in d else None,
            )
        except ValueError as exc:
            self.report.model_error(path, exc, {"distance_m": "distance_mm", "pivot": "pivot_mm"})
            return False, None

    def primitive(self, path: _PathT, d: Mapping[str, Any]):
        try:
            return _primitive_from_file(d)
        except ValueError as exc:
            self.report.model_error(path, exc, _PRIMITIVE_MM)
            return None

    # -- semantic checks that need no model: they run on broken items too -------------------
    def nonzero(self, path: _PathT, value: Any) -> None:
        if _is_vector3(value) and math.hypot(*(_num(x) for x in value)) < 1e-12:
            self.report.add(path, "must be a non-zero vector, got [0, 0, 0]")

    def precheck_grasp(self, path: _PathT, primitive: Any, mode: Any) -> None:
        """The grasp mode suits the primitive's kind (``grasps.COMPATIBLE_MODES``); the axis or
        normal is non-zero."""
        if not isinstance(primitive, dict):
            return
        for key in ("axis", "normal"):
            self.nonzero((*path, "primitive", key), primitive.get(key))
        kind = primitive.get("kind")
        if not (isinstance(kind, str) and isinstance(mode, str)):
            return  # the schema reports the wrong types
        if kind in COMPATIBLE_MODES and mode in GRASP_MODES and mode not in COMPATIBLE_MODES[kind]:
            self.report.add((*path, "grasp_mode"), f"{mode!r} does not suit a {kind}; choose one "
                                                   f"of {', '.join(COMPATIBLE_MODES[kind])}")

    def precheck_point(self, path: _PathT, d: Mapping[str, Any], part_ids: set[str]) -> None:
        self.precheck_grasp(path, d.get("primitive"), d.get("grasp_mode"))
        left, hand = d.get("left"), d.get("hand", "either")
        if isinstance(left, dict):
            self.precheck_grasp((*path, "left"), left.get("primitive"), left.get("grasp_mode"))
            if isinstance(hand, str) and hand in HANDS and hand != "both":
                self.report.add((*path, "left"), f"a separate left-hand grasp needs hand "
                                                 f"'both', got {hand!r}")
        for where, part in ((path, d.get("part")),
                            ((*path, "left"), left.get("part") if isinstance(left, dict)
                             else None)):
            if isinstance(part, str) and part not in part_ids:
                self.report.add((*where, "part"), f"no part with id {_show(part)}")
        task = d.get("task")
        if isinstance(task, dict):
            tpath = (*path, "task")
            kind = task.get("kind") if isinstance(task.get("kind"), str) else None
            if kind in ("push", "pull") and "angle_deg" in task:
                self.report.add((*tpath, "angle_deg"), f"only a turn has an angle, not a {kind}")
            if kind == "turn" and "distance_mm" in task:
                self.report.add((*tpath, "distance_mm"), "a turn has an angle, not a distance")
            if kind in ("push", "pull") and "pivot_mm" in task:
                self.report.add((*tpath, "pivot_mm"), f"only a turn has a pivot, not a {kind}")
            angle = task.get("angle_deg")
            if is_number(angle) and _num(angle) == 0.0:
                self.report.add((*tpath, "angle_deg"), "must be non-zero")
            self.nonzero((*tpath, "direction"), task.get("direction"))

    def point(self, path: _PathT, d: Mapping[str, Any], part_ids: set[str]
              ) -> InteractionPoint | None:
        before = len(self.report.problems)
        self.precheck_point(path, d, part_ids)
        if self.is_broken(path) or len(self.report.problems) > before:
            return None
        # What is left for the model to find: non-finite numbers (1e400), a box rotation that
        # is not a rotation.
        primitive = self.primitive((*path, "primitive"), d["primitive"])
        ok = primitive is not None
        left = None
        if d.get("left") is not None:
            left_prim = self.primitive((*path, "left", "primitive"), d["left"]["primitive"])
            if left_prim is None:
                ok = False
            else:
                try:
                    left = HandGrasp(left_prim, d["left"]["grasp_mode"], d["left"].get("part"))
                except ValueError as exc:  # pragma: no cover - prechecked
                    self.report.model_error((*path, "left"), exc)
                    ok = False
        task_ok, task = self.task((*path, "task"), d.get("task"))
        if not ok or not task_ok:
            return None
        try:
            return InteractionPoint(
                d["id"], d["label"], primitive, d["grasp_mode"], hand=d.get("hand", "either"),
                part=d.get("part"), task=task, left=left,
            )
        except ValueError as exc:  # pragma: no cover - prechecked
            self.report.model_error(path, exc)
            return None

    def manikin(self, path: _PathT, d: Mapping[str, Any]) -> ManikinPlacement | None:
        try:
            if "preset" in d:
                body = anthro.preset(d["preset"])
            elif "custom" in d:
                c = d["custom"]
                body = anthro.custom(_m_from_mm(c["stature_mm"]), c["sex"], c.get("name"))
            else:
                a = d["anthropometry"]
                body = anthro.Anthropometry.from_dict({
                    name: a[key] if key == name else _m_from_mm(a[key])
                    for name, key in _ANTHRO_KEYS.items()
                })
        except ValueError as exc:
            which = next(k for k in ("preset", "custom", "anthropometry") if k in d)
            self.report.add((*path, which), str(exc))
            return None
        try:
            return ManikinPlacement(
                d["id"], body, posture=d.get("posture", "standing"),
                position=[_m_from_mm(v) for v in d.get("position_mm", (0, 0, 0))],
                heading_deg=_num(d.get("heading_deg", 0)),
            )
        except ValueError as exc:
            self.report.model_error(path, exc, {"position": "position_mm"})
            return None

    # -- the whole layout -------------------------------------------------------------------
    def layout(self, doc: Mapping[str, Any]) -> Layout | None:
        for key in ("meshes", "parts", "points", "manikins"):
            self.unique_ids(doc, key)
        # Ids of entries with problems of their own still exist: a reference to them is not
        # a second problem. Their value stays None.
        meshes: dict[str, MeshRef | None] = dict.fromkeys(self.all_ids(doc, "meshes"))
        for path, d in self.items(doc, "meshes"):
            if meshes[d["id"]] is None:
                meshes[d["id"]] = self.mesh(path, d)
        part_ids = set(self.all_ids(doc, "parts"))
        parts = [self.part(p, d, meshes) for p, d in self.items(doc, "parts", False)]
        used = {d.get("mesh") for _, d in self.items(doc, "parts")}
        for path, d in self.items(doc, "meshes"):
            if d["id"] not in used:
                self.report.warn(path, f"mesh {_show(d['id'])} is used by no part; it is dropped "
                                       "when the layout is saved")
        points = [self.point(p, d, part_ids) for p, d in self.items(doc, "points", False)]
        manikins = [self.manikin(p, d) for p, d in self.items(doc, "manikins")]
        if self.report.problems:
            return None
        try:
            return Layout(doc.get("name", ""), doc.get("description", ""), parts, points,
                          manikins)
        except ValueError as exc:  # pragma: no cover - every rule is checked above
            self.report.add(self.prefix, str(exc))
            return None

    @staticmethod
    def all_ids(doc: Mapping[str, Any], key: str) -> list[str]:
        seq = doc.get(key, [])
        return [item["id"] for item in (seq if isinstance(seq, list) else [])
                if isinstance(item, dict) and isinstance(item.get("id"), str)]


def _check_header(doc: Mapping[str, Any], want: str | None) -> str:
    """The document's kind (``"layout"`` or ``"session"``) from its ``format``."""
    fmt = doc.get("format")
    if "format" not in doc:
        raise _Refused('has no "format", so it is not a workbench layout or session file')
    if not isinstance(fmt, str) or fmt not in _KINDS:
        raise _Refused(f"format {_show(fmt)} is not one this workbench reads ({LAYOUT_FORMAT} "
                       f"or {SESSION_FORMAT})")
    kind = _KINDS[fmt]
    if want is not None and kind != want:
        other = "load_session or load_document" if kind == "session" else "load_layout"
        raise _Refused(f"is a {kind} file, not a {want} file (open it with {other})")
    return kind


def _layout_from_doc(doc: Mapping[str, Any], base_dir: Path, report: _Report,
                     check_meshes: bool, broken: list[_PathT], prefix: _PathT
                     ) -> Layout | None:
    reader = _Reader(report, base_dir, check_meshes, broken, prefix)
    layout = reader.layout(doc)
    if layout is not None:
        layout.warnings = tuple(report.warnings)
    return layout


def _read_any(doc: Any, base_dir: Path, check_meshes: bool, want: str | None
              ) -> tuple[str, Layout | Session | None, _Report]:
    """Header, migrations, both passes. Raises _Refused for a document-level problem."""
    if not isinstance(doc, Mapping):
        raise _Refused(f"expected a JSON object at the top level, got {_kind_of(doc)}")
    kind = _check_header(doc, want)
    doc = _migrate(doc, kind)
    report = _Report()
    if kind == "session":
        inner = doc.get("layout")
        if isinstance(inner, Mapping):
            try:
                if inner.get("format") != LAYOUT_FORMAT:
                    _check_header(inner, "layout")
                doc["layout"] = _migrate(inner, "layout")
            except _Refused as exc:
                raise _Refused(f"layout: {exc.problem}") from None
    _limit_problems(kind, doc, report)
    broken = _schema_problems(kind, doc, report)
    with np.errstate(all="ignore"):  # 1e308 overflows in the model's checks: reported, not warned
        return _build(kind, doc, base_dir, report, check_meshes, broken)


def _build(kind: str, doc: dict[str, Any], base_dir: Path, report: _Report, check_meshes: bool,
           broken: list[_PathT]) -> tuple[str, Layout | Session | None, _Report]:
    if kind == "layout":
        layout = _layout_from_doc(doc, base_dir, report, check_meshes, broken, ())
        return kind, (layout if not report.problems else None), report
    layout = None
    if isinstance(doc.get("layout"), Mapping):
        layout = _layout_from_doc(doc["layout"], base_dir, report, check_meshes, broken,
                                  ("layout",))
    if report.problems or layout is None:
        return kind, None, report
    results = _session_results(_plain(doc.get("results")), report)
    layout.warnings = tuple(report.warnings)  # with the results' own, if any
    return kind, Session(layout, results, _plain(doc.get("view", {}))), report


def _session_results(results: dict | None, report: _Report) -> dict | None:
    """A session's results as the format has them (``io.results_file.check_results``), or
    None with a warning naming the first wrong field: the layout still opens, and the
    analysis can make the results again, where a broken document would fail later in a
    table, a picture or a report."""
    if results is None:
        return None
    try:
        check_results(results)
    except ValueError as exc:
        problem = str(exc).removeprefix("results: ")
        report.warn(("results",), f"{problem}; the results were not loaded (run the analysis "
                    "again)")
        return None
    return results
