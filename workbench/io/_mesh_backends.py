"""The mesh loader's backends, one function per library (trimesh in this process; cascadio
and pymeshlab in a child with time and memory limits): each turns a file into plain arrays
in the file's own units (:class:`_RawScene`), for :func:`workbench.io.meshes.load_mesh`.

No Qt and no VTK here.
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata
import importlib.util
import io
import pathlib
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from workbench.io import _assembly_names as names
from workbench.io import _loader_runner, _pymeshlab_runner
from workbench.io import _mesh_sniff as sniff
from workbench.io._cad_text import step_instance_products
from workbench.io.mesh_formats import (
    _UNITS_FIXED_BY_READER,
    MAX_3MF_XML_MB,
    MAX_FILE_MB,
    MESH_FORMATS,
    _error,
    canonical_units,
)


@dataclass
class _RawPart:
    name: str
    vertices: np.ndarray  # (n, 3) float, file units, scene transform applied
    faces: np.ndarray  # (m, 3) int
    colour: np.ndarray | None = None


@dataclass
class _RawScene:
    parts: list[_RawPart]
    backend: str
    #: The unit the coordinates are in as handed over, if the file or format fixes one.
    declared_units: str | None = None
    #: Why ``declared_units`` holds, for the report.
    unit_source: str = ""
    #: Set when the file names a unit the workbench does not handle (then units= is needed).
    unit_problem: str | None = None
    notes: list[str] = field(default_factory=list)


def _require(module: str, package: str, path: pathlib.Path, fmt: str) -> ModuleType:
    """Import an optional backend, or fail naming what to install (only when needed)."""
    if importlib.util.find_spec(module) is None:
        raise _error(path, f"reading {fmt} needs the '{module}' package: pip install {package}")
    try:
        return importlib.import_module(module)
    except Exception as exc:
        raise _error(path, f"the '{module}' package is installed but broken: {exc}") from exc


def _count(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def _describe(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _colour_of(geometry) -> np.ndarray | None:
    """One RGBA colour in [0, 1] if the geometry clearly has one, else None.

    Only a PBR base colour (glTF, and STEP through cascadio) or uniform face/vertex
    colours count: trimesh invents a grey default for other materials.
    """
    visual = getattr(geometry, "visual", None)
    material = getattr(visual, "material", None)
    base = getattr(material, "baseColorFactor", None)
    if base is not None:
        return np.asarray(base, dtype=np.float64).reshape(-1)[:4] / 255.0
    kind = getattr(visual, "kind", None)
    if kind in ("face", "vertex"):
        colours = visual.face_colors if kind == "face" else visual.vertex_colors
        if len(colours) and (colours == colours[0]).all():
            return np.asarray(colours[0], dtype=np.float64) / 255.0
    return None


def _scene_parts(scene, notes: list[str],
                 rename: Callable[[list[str]], list[str]] | None = None) -> list[_RawPart]:
    """Turn a trimesh Scene into parts, one per geometry node, transforms applied.

    Nodes are ordered by their geometry's place in the file (``scene.geometry`` keeps
    file order; the graph's own order differs between STEP, GLB and 3MF). A part is named
    after its node, or by ``rename``, given every part's node name in that order.
    """
    order = {name: i for i, name in enumerate(scene.geometry)}
    nodes = sorted(
        scene.graph.nodes_geometry, key=lambda node: (order.get(scene.graph[node][1], 0), node)
    )
    parts, skipped = [], []
    for node in nodes:
        transform, geometry_name = scene.graph[node]
        geometry = scene.geometry[geometry_name]
        faces = getattr(geometry, "faces", None)
        if faces is None or len(faces) == 0:
            skipped.append(f"{node} ({type(geometry).__name__})")
            continue
        vertices = np.asarray(geometry.vertices, dtype=np.float64)
        transform = np.asarray(transform, dtype=np.float64)
        if not np.allclose(transform, np.eye(4)):
            vertices = vertices @ transform[:3, :3].T + transform[:3, 3]
        parts.append(_RawPart(str(node), vertices, np.asarray(faces), _colour_of(geometry)))
    if skipped:
        notes.append(f"ignored {len(skipped)} node(s) without triangles: {', '.join(skipped)}")
    if rename is not None and parts:
        for part, name in zip(parts, rename([p.name for p in parts]), strict=True):
            part.name = name
    return parts


def _assembly_renamer(paths: dict[str, list[names.Level]]
                      ) -> Callable[[list[str]], list[str]]:
    """Name STEP parts after their products and assemblies (:mod:`._assembly_names`),
    from the node tokens :func:`._assembly_names.tokenised` gave them."""

    def rename(nodes: list[str]) -> list[str]:
        levels = [paths.get(names.token_of(node) or "") for node in nodes]
        if any(level is None for level in levels):  # not cascadio's tree: keep its names
            return nodes
        try:
            return names.part_names(levels)
        except RecursionError:  # an assembly nested past any CAD's: the instance names
            return nodes

    return rename


def _check_trimesh_input(path: pathlib.Path, suffix: str) -> None:
    """Refuse, before trimesh parses it, a file that would make it work without bound.

    trimesh's parsers are pure Python and numpy: they cannot crash the process, and their
    time and memory grow with the bytes they are given, at most about 20 times the input
    in memory (measured: an ASCII STL 7x, OBJ 9-12x, binary PLY 21x, 3MF 20x its XML).
    So bounding the input bounds them: every file is at most :data:`MAX_FILE_MB`
    (checked first, for every format), a header's counts must fit the file (binary STL,
    PLY, OFF: trimesh sizes its binary reads by them), a 3MF's zip entries must
    decompress to at most :data:`MAX_3MF_XML_MB`, and a glTF's external buffers and
    images must be regular files (not a named pipe) within :data:`MAX_FILE_MB`.
    """
    limit = MAX_FILE_MB * 2**20
    check = {
        ".stl": sniff.check_stl,
        ".ply": sniff.check_ply,
        ".off": sniff.check_off,
        ".3mf": lambda p: sniff.check_zip_sizes(p, MAX_3MF_XML_MB * 2**20),
        ".gltf": lambda p: sniff.check_gltf_resources(p, limit),
        ".glb": lambda p: sniff.check_gltf_resources(p, limit),
    }.get(suffix)
    if check and (problem := check(path)):
        raise _error(path, problem)


def _load_with_trimesh(
    path: pathlib.Path, suffix: str, timeout_s: float, memory_limit_mb: float
) -> _RawScene:
    """Read a format trimesh handles, in-process: its input is bounded first."""
    fmt = MESH_FORMATS[suffix].name
    trimesh = _require("trimesh", "trimesh", path, fmt)
    if suffix == ".3mf":
        for module in ("lxml", "networkx"):
            _require(module, "lxml networkx", path, fmt)
    _check_trimesh_input(path, suffix)
    # OBJ objects ('o' lines) become scene nodes only when asked; they are the parts.
    kwargs = {"split_objects": True, "group_material": False} if suffix == ".obj" else {}
    try:
        scene = trimesh.load_scene(path, file_type=suffix[1:], process=False, **kwargs)
    except Exception as exc:
        raise _error(path, f"could not be read as {fmt}: {_describe(exc)}") from exc
    raw = _RawScene(parts=[], backend=f"trimesh {trimesh.__version__}")
    raw.parts = _scene_parts(scene, raw.notes)
    if suffix == ".off" and (promised := sniff.off_counts(path)):
        n_vertices = sum(len(p.vertices) for p in raw.parts)
        n_faces = sum(len(p.faces) for p in raw.parts)
        if n_vertices < promised[0] or n_faces < promised[1]:
            raise _error(
                path,
                f"truncated OFF file: its header promises {promised[0]} vertices and "
                f"{promised[1]} faces, but it holds {n_vertices} and {n_faces}",
            )
    if suffix in (".glb", ".gltf"):
        raw.declared_units, raw.unit_source = "m", "the glTF specification's unit"
    elif suffix == ".3mf":
        declared = scene.units or "millimeter"  # the 3MF specification's default
        try:
            raw.declared_units = canonical_units(declared)
        except ValueError:
            raise _error(
                path, f"declares the unit {declared!r}, which the workbench does not handle"
            ) from None
        raw.unit_source = f"declared in the file ({declared!r})"
    return raw


def _installed_version(module: str, package: str, path: pathlib.Path, fmt: str) -> str:
    """The version of a backend that runs in a child, without importing it here."""
    if importlib.util.find_spec(module) is None:
        raise _error(path, f"reading {fmt} needs the '{module}' package: pip install {package}")
    try:
        return importlib.metadata.version(package)
    except importlib.metadata.PackageNotFoundError:
        return ""


#: What OpenCASCADE prints (to stdout) when entities of a STEP fail to parse or refer to
#: ones that failed: the shapes that use them go missing without an error. Measured on
#: mutated copies of the bundled bottle: every one that loaded with parts or faces missing
#: printed such a line; the bundled and generated STEPs print none.
_OCCT_STEP_FAILURES = re.compile(r"ERR Step\w* : ([A-Za-z ]+?) : Fails Count : (\d+)")


@functools.cache
def _step_vocabulary() -> bytes | None:
    """The entity types cascadio's OpenCASCADE STEP libraries know
    (:func:`workbench.io._mesh_sniff.step_vocabulary`): read once per process, 0.2 s;
    None where they are not found beside the package (the check is skipped)."""
    spec = importlib.util.find_spec("cascadio")
    if spec is None or not spec.submodule_search_locations:
        return None
    site = pathlib.Path(next(iter(spec.submodule_search_locations))).parent
    libraries = sorted(p for p in site.glob("cascadio*/*") if "STEP" in p.name and "TK" in p.name)
    return sniff.step_vocabulary(libraries)


def _step_products(path: pathlib.Path) -> dict[str, str]:
    """A STEP's instance -> product names (:func:`._cad_text.step_instance_products`); none
    when the file cannot be read again (the reader then says why)."""
    try:
        return step_instance_products(path.read_bytes())
    except OSError:
        return {}


def _load_with_cascadio(
    path: pathlib.Path, suffix: str, timeout_s: float, memory_limit_mb: float
) -> _RawScene:
    """Tessellate a STEP or IGES with cascadio in a child process; parse its GLB here."""
    fmt = MESH_FORMATS[suffix].name
    is_iges = fmt == "IGES"
    version = _installed_version("cascadio", "cascadio", path, fmt)
    trimesh = _require("trimesh", "trimesh", path, fmt)
    problem = sniff.check_iges(path) if is_iges else sniff.check_step(path, _step_vocabulary())
    if problem:
        raise _error(path, problem)
    products = {} if is_iges else _step_products(path)
    glb, output = _loader_runner.run_job(
        {"op": "cascadio", "path": str(path.resolve()), "file_type": "iges" if is_iges else "step"},
        lambda out, output: (pathlib.Path(out).read_bytes(), output),
        timeout_s=timeout_s,
        memory_limit_bytes=int(memory_limit_mb * 2**20),
        what=f"OpenCASCADE {fmt} reader",
        error=lambda problem: _error(path, problem),
    )
    if not is_iges and (failures := _OCCT_STEP_FAILURES.findall(output)):
        found = ", ".join(
            f"{kind.strip().lower()} in {_count(int(n), 'place', 'places')}" for kind, n in failures
        )
        raise _error(
            path,
            f"OpenCASCADE found it damaged ({found}) and would read it with the shapes there "
            "missing; export it again from the CAD tool",
        )
    rename = None
    if not is_iges:
        glb, paths = names.tokenised(glb, products)
        rename = _assembly_renamer(paths)
    try:
        scene = trimesh.load_scene(io.BytesIO(glb), file_type="glb", process=False)
    except Exception as exc:
        problem = f"cascadio's tessellation could not be parsed: {_describe(exc)}"
        raise _error(path, problem) from exc
    raw = _RawScene(parts=[], backend=f"{f'cascadio {version}'.strip()} (in a child process)")
    raw.parts = _scene_parts(scene, raw.notes, rename)
    raw.declared_units, raw.unit_source = _UNITS_FIXED_BY_READER[suffix]
    return raw


def _load_with_pymeshlab(
    path: pathlib.Path, suffix: str, timeout_s: float, memory_limit_mb: float
) -> _RawScene:
    fmt = MESH_FORMATS[suffix].name
    check = {".3ds": sniff.check_3ds, ".ctm": sniff.check_ctm}.get(suffix)
    if check and (problem := check(path)):
        raise _error(path, problem)
    raw = _RawScene(parts=[], backend="pymeshlab (in a child process)")
    if suffix == ".dae":
        metres_per_unit, up_axis = sniff.collada_asset(path)
        if metres_per_unit is not None:
            name = sniff.collada_unit_name(metres_per_unit)
            raw.declared_units = name
            raw.unit_source = f'declared in the file (<unit meter="{metres_per_unit:g}">)'
            if name is None:
                raw.unit_problem = f"{metres_per_unit:g} m per unit"
        if up_axis and up_axis != "Z_UP":
            raw.notes.append(
                f"the file says up_axis {up_axis}; not applied (orient it with placement)"
            )
    meshes = _pymeshlab_runner.run_job(
        {"op": "load", "path": str(path.resolve())},
        timeout_s=timeout_s,
        what=f"pymeshlab {fmt} loader",
        error=lambda problem: _error(path, problem),
        memory_limit_bytes=int(memory_limit_mb * 2**20),
    )
    raw.parts = [
        _RawPart(label or path.stem, vertices, faces)
        for label, vertices, faces in meshes
        if len(faces)
    ]
    return raw


_LOADERS: dict[str, Callable[[pathlib.Path, str, float, float], _RawScene]] = {
    "trimesh": _load_with_trimesh,
    "cascadio": _load_with_cascadio,
    "pymeshlab": _load_with_pymeshlab,
}
