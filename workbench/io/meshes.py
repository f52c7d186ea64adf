"""Mesh files in, clean named triangle meshes in metres out.

One loader per backend turns a file into plain arrays in the file's own units; a registry
keyed by suffix (:data:`MESH_FORMATS`) picks it, as trimesh's ``exchange/load.py``
merges its per-format tables. Everything after that is shared: the unit decision, the
conversion to metres, the checks for non-finite coordinates, the cleaning (each step
counted in :attr:`LoadedMesh.report`), the split into parts and the placement.

Backends and why:

- **trimesh** reads STL, OBJ, PLY, OFF, glTF/GLB and 3MF in-process (pure Python/numpy,
  no crash risk; 3MF needs lxml and networkx). Its time and memory are bounded by
  bounding its input before it parses: see :func:`_check_trimesh_input`.
- **cascadio** (OpenCASCADE) reads STEP and IGES into a GLB that trimesh parses, in a
  child process (:mod:`workbench.io._loader_runner`): one misspelt entity name in a STEP
  segfaults OpenCASCADE, and an absurd coordinate makes it loop or allocate for minutes.
  OpenCASCADE reads a damaged STEP in part without an error, so a STEP is refused when
  it refers to entities it never defines (a file cut short; checked before the child
  starts) or when OpenCASCADE's output says entities failed to parse.
- **pymeshlab** reads 3DS, COLLADA, VRML, X3D and OpenCTM, which trimesh lacks, in a
  child process too: its loaders segfault, abort or hang on broken files
  (``docs/stack.md``; a 3DS with bad face indices segfaults).

A child process has a wall-clock limit (:data:`LOAD_TIMEOUT_S`) and a memory limit
(:data:`LOAD_MEMORY_LIMIT_MB`); a crash, a hang or a runaway allocation costs an error
message, never the application.

Coordinates are kept as the file stores them: no format's up-axis convention is applied
(glTF's +Y up, COLLADA's ``up_axis``); orienting a product is the placement's job.
No Qt and no VTK here.
"""

from __future__ import annotations

import functools
import hashlib
import importlib
import importlib.metadata
import importlib.util
import io
import os
import pathlib
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from workbench.core.transforms import check_transform
from workbench.io import _loader_runner, _pymeshlab_runner
from workbench.io import _mesh_clean as clean
from workbench.io import _mesh_sniff as sniff

__all__ = [
    "CLUSTER_CELL_M",
    "DECIMATE_TIMEOUT_S",
    "LOAD_MEMORY_LIMIT_MB",
    "LOAD_TIMEOUT_S",
    "MAX_3MF_XML_MB",
    "MAX_FILE_MB",
    "MESH_FORMATS",
    "SUPPORTED_SUFFIXES",
    "UNITS_TO_M",
    "LoadedMesh",
    "MeshError",
    "MeshFormat",
    "MeshPart",
    "canonical_units",
    "decimate",
    "file_sha256",
    "load_mesh",
]

#: Wall-clock limit for one load in a child process (s): STEP and IGES through cascadio,
#: the pymeshlab formats. A 1.3M-face mesh loads in pymeshlab in about 5 s; the bundled
#: STEP assemblies take about 1 s in cascadio, a 43 MB one of 6.6M triangles 65 s.
LOAD_TIMEOUT_S = 120.0
#: Memory (address-space) limit of one load in a child process (MiB). Measured peaks:
#: the bundled STEPs 0.4-0.6 GB (most of it OpenCASCADE's code and threads), a 43 MB
#: STEP assembly of 2,800 solids (6.6M triangles, 65 s) 1.0 GB, pymeshlab reading a
#: 1.3M-face STL 1.0 GB. 4 GB fits four times that and stops a runaway reader (one
#: absurd coordinate made OpenCASCADE grow past 6 GB in 400 s) before it takes a
#: workstation's memory.
LOAD_MEMORY_LIMIT_MB = 4096
#: Largest mesh or CAD file read (MiB). trimesh parses in-process and needs up to about
#: 20 times a file's size in memory (measured: a 380 MB ASCII STL of 1.3M triangles
#: peaked at 2.6 GB, a 184 MB OBJ of 4.3M triangles at 1.7 GB, an 82 MB binary PLY of
#: 4.3M triangles at 1.7 GB); 512 MB holds millions of triangles in any format, more than
#: the analyses can use, and keeps the worst case to a few GB.
MAX_FILE_MB = 512
#: Most a 3MF's zip entries may decompress to, in all (MiB). A 3MF of 1.3M triangles
#: holds 116 MB of XML and peaked at 2.3 GB while trimesh parsed it.
MAX_3MF_XML_MB = 256
#: The cube of :func:`decimate`'s first pass, vertex clustering (m). No vertex moves by
#: more than its diagonal, 0.87 mm: under half the collision tolerance
#: (:data:`workbench.io.geometry.COLLISION_TOLERANCE_M`, 2 mm), leaving the rest to the
#: quadric pass that follows where clustering alone does not reach the target. Half a
#: millimetre keeps what a hand meets on a control (a 1 mm rib, a knurl's 0.5 mm pitch
#: collapses to its mean surface) and takes a CAD exporter's dense STL to what its shape
#: needs: a 1.27M-face panel to 41,781 faces, a 1.08M-face knob to 9,328.
CLUSTER_CELL_M = 0.5e-3
#: Wall-clock limit for one decimation (s), for each of its child processes. A 1.27M-face
#: part took 5.5-11.5 s to 50,000 faces on a loaded 2-core machine (pymeshlab alone 30-59 s).
DECIMATE_TIMEOUT_S = 300.0
#: fast-simplification's aggressiveness (its own default): its collapse threshold grows as
#: ``1e-9 * (iteration + 3) ** aggression`` in squared working units.
DECIMATE_AGGRESSION = 7.0
#: The working unit of the decimation (m): the part is centred and scaled to millimetres
#: first, because fast-simplification's thresholds are absolute; in metres its first pass
#: would already accept errors of about a millimetre, in any order.
DECIMATE_UNIT_M = 1e-3
#: Metres per unit for every unit a file may be read in.
UNITS_TO_M: dict[str, float] = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}

_UNIT_ALIASES = {
    "mm": "mm", "millimeter": "mm", "millimeters": "mm", "millimetre": "mm",
    "millimetres": "mm",
    "cm": "cm", "centimeter": "cm", "centimeters": "cm", "centimetre": "cm",
    "centimetres": "cm",
    "m": "m", "meter": "m", "meters": "m", "metre": "m", "metres": "m",
    "in": "in", "inch": "in", "inches": "in",
}  # fmt: skip

@dataclass(frozen=True)
class MeshFormat:
    """A file format :func:`load_mesh` reads: its name, for people (the load report, the
    errors), and the backend that reads it (a key of ``_LOADERS``)."""

    name: str
    backend: str


#: Suffix -> the format it names and the backend that reads it: the one table of what
#: load_mesh accepts. Everything else that lists mesh suffixes (the window's file filter and
#: drop handler) derives from it, so that a suffix added here is offered everywhere.
MESH_FORMATS: dict[str, MeshFormat] = {
    ".stl": MeshFormat("STL", "trimesh"),
    ".obj": MeshFormat("Wavefront OBJ", "trimesh"),
    ".ply": MeshFormat("PLY", "trimesh"),
    ".off": MeshFormat("OFF", "trimesh"),
    ".glb": MeshFormat("glTF binary", "trimesh"),
    ".gltf": MeshFormat("glTF", "trimesh"),
    ".3mf": MeshFormat("3MF", "trimesh"),
    ".step": MeshFormat("STEP", "cascadio"),
    ".stp": MeshFormat("STEP", "cascadio"),
    ".iges": MeshFormat("IGES", "cascadio"),
    ".igs": MeshFormat("IGES", "cascadio"),
    ".3ds": MeshFormat("3DS", "pymeshlab"),
    ".dae": MeshFormat("COLLADA", "pymeshlab"),
    ".wrl": MeshFormat("VRML", "pymeshlab"),
    ".x3d": MeshFormat("X3D", "pymeshlab"),
    ".x3dv": MeshFormat("X3D (classic VRML encoding)", "pymeshlab"),
    ".ctm": MeshFormat("OpenCTM", "pymeshlab"),
}

#: Suffix -> backend that reads it (from :data:`MESH_FORMATS`). The suffixes are what
#: load_mesh accepts.
SUPPORTED_SUFFIXES: dict[str, str] = {suffix: f.backend for suffix, f in MESH_FORMATS.items()}

_SPLITS = ("auto", "components", "none")

#: Formats whose reader applies the file's own unit, and the unit it hands over then.
#: Measured with cascadio 0.1.1 (tests/io pin both): STEP arrives in metres whatever the
#: file declares; IGES arrives in millimetres whatever the file declares (an inch file's
#: 1.0 arrives as 25.4), although cascadio's GLB claims metres for both.
_UNITS_FIXED_BY_READER = {
    ".step": ("m", "cascadio converts STEP to metres from the file's own unit"),
    ".stp": ("m", "cascadio converts STEP to metres from the file's own unit"),
    ".iges": ("mm", "OpenCASCADE converts IGES to millimetres from the file's own unit"),
    ".igs": ("mm", "OpenCASCADE converts IGES to millimetres from the file's own unit"),
}


class MeshError(ValueError):
    """A mesh file could not be turned into clean triangles.

    The message always starts with the file (or part) it is about and says what was
    wrong, so it can be shown to a user as it is; the library exception that caused it,
    if any, is chained as ``__cause__`` for the log.
    """


def _error(path: os.PathLike | str, problem: str) -> MeshError:
    return MeshError(f"{os.fspath(path)}: {problem}")


def canonical_units(units: str) -> str:
    """Name a length unit as one of :data:`UNITS_TO_M`'s keys.

    Parameters
    ----------
    units : str
        ``"mm"``, ``"cm"``, ``"m"``, ``"in"`` or a spelling such as ``"millimeters"``,
        ``"Metre"`` or trimesh's ``"inches"``.

    Returns
    -------
    str
        ``"mm"``, ``"cm"``, ``"m"`` or ``"in"``.

    Raises
    ------
    ValueError
        For anything else, naming the accepted units: guessing would scale a product
        by a factor of ten or more without anyone noticing.
    """
    key = units.strip().lower() if isinstance(units, str) else None
    if key not in _UNIT_ALIASES:
        raise ValueError(f"unknown length unit {units!r}; use one of 'mm', 'cm', 'm', 'in'")
    return _UNIT_ALIASES[key]


def _frozen(array: np.ndarray, dtype: type, what: str) -> np.ndarray:
    """Return a C-contiguous read-only array of ``dtype`` with shape (n, 3)."""
    if (
        isinstance(array, np.ndarray)
        and array.dtype == dtype
        and array.flags.c_contiguous
        and not array.flags.writeable
    ):
        out = array  # already frozen (typically another part's array): share it
    else:
        out = np.array(array, dtype=dtype, order="C", copy=True)
    if out.size == 0:
        out = out.reshape(0, 3)
    if out.ndim != 2 or out.shape[1] != 3:
        raise ValueError(f"{what} must have shape (n, 3), got {np.shape(array)}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class MeshPart:
    """One named triangle mesh in metres, in the product frame.

    The arrays are copied on construction and made read-only, so a part can be shared by
    the model, the renderer and the collision code without anyone editing it under the
    others. Equality is identity (``eq=False``): comparing meshes element by element is
    rarely what is meant and numpy arrays make dataclass equality ambiguous.

    Parameters
    ----------
    name : str
        Unique within its :class:`LoadedMesh`.
    vertices : (n, 3) float
        Positions in metres; stored as float64.
    faces : (m, 3) int
        Counter-clockwise vertex indices; stored as int64.
    colour : (4,) float or None
        RGBA in [0, 1] when the file gives the part one colour.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    colour: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"a mesh part needs a non-empty name, got {self.name!r}")
        vertices = _frozen(self.vertices, np.float64, f"part {self.name!r}: vertices")
        faces = _frozen(self.faces, np.int64, f"part {self.name!r}: faces")
        if not np.isfinite(vertices).all():
            raise ValueError(f"part {self.name!r}: vertices must be finite")
        if faces.size and (faces.min() < 0 or faces.max() >= len(vertices)):
            raise ValueError(
                f"part {self.name!r}: face indices must lie in [0, {len(vertices)}), "
                f"got [{faces.min()}, {faces.max()}]"
            )
        object.__setattr__(self, "vertices", vertices)
        object.__setattr__(self, "faces", faces)
        if self.colour is not None:
            colour = np.array(self.colour, dtype=np.float64).reshape(-1)
            if colour.shape != (4,) or not ((colour >= 0) & (colour <= 1)).all():
                raise ValueError(f"part {self.name!r}: colour must be RGBA in [0, 1]")
            colour.setflags(write=False)
            object.__setattr__(self, "colour", colour)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float: the minimum and maximum corner in metres (NaN when empty)."""
        if len(self.vertices) == 0:
            return np.full((2, 3), np.nan)
        return np.array([self.vertices.min(axis=0), self.vertices.max(axis=0)])


@dataclass(frozen=True, eq=False)
class LoadedMesh:
    """What :func:`load_mesh` read: the parts in metres and an account of what was done.

    Parameters
    ----------
    path : pathlib.Path
        The file as given to :func:`load_mesh`.
    units : str
        The unit the file's coordinates were read in (``"mm"``, ``"cm"``, ``"m"`` or
        ``"in"``), recorded so that a layout file can reload it the same way.
    parts : tuple of MeshPart
        At least one, with unique names.
    report : tuple of str
        Human-readable lines: the backend, the unit decision and why, and every cleaning
        step that changed something, so the user can judge an import without a viewer.
    """

    path: pathlib.Path
    units: str
    parts: tuple[MeshPart, ...]
    report: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", pathlib.Path(self.path))
        object.__setattr__(self, "units", canonical_units(self.units))
        object.__setattr__(self, "parts", tuple(self.parts))
        object.__setattr__(self, "report", tuple(str(line) for line in self.report))
        if not self.parts:
            raise ValueError(f"{self.path}: a loaded mesh needs at least one part")
        names = [part.name for part in self.parts]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.path}: part names must be unique, got {names}")

    @property
    def part_names(self) -> tuple[str, ...]:
        """The parts' names, in order."""
        return tuple(part.name for part in self.parts)

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float: the minimum and maximum corner of all parts, in metres."""
        corners = np.concatenate([part.bounds for part in self.parts])
        return np.array([np.nanmin(corners, axis=0), np.nanmax(corners, axis=0)])

    def combined(self) -> MeshPart:
        """All parts as one mesh named after the file, e.g. for one collision object.

        Vertices are concatenated, not merged: parts that touch stay separate surfaces.
        The colour is kept only when every part has the same one.
        """
        offsets = np.cumsum([0] + [len(part.vertices) for part in self.parts[:-1]])
        colours = {None if p.colour is None else tuple(p.colour) for p in self.parts}
        return MeshPart(
            name=self.path.stem,
            vertices=np.concatenate([part.vertices for part in self.parts]),
            faces=np.concatenate(
                [part.faces + offset for part, offset in zip(self.parts, offsets, strict=True)]
            ),
            colour=colours.pop() if len(colours) == 1 else None,
        )


# --------------------------------------------------------------------------------------
# What a backend hands over: plain arrays in the file's units, before any cleaning.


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


def _scene_parts(scene, notes: list[str]) -> list[_RawPart]:
    """Turn a trimesh Scene into parts, one per geometry node, transforms applied.

    Nodes are ordered by their geometry's place in the file (``scene.geometry`` keeps
    file order; the graph's own order differs between STEP, GLB and 3MF).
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
    return parts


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
    try:
        scene = trimesh.load_scene(io.BytesIO(glb), file_type="glb", process=False)
    except Exception as exc:
        problem = f"cascadio's tessellation could not be parsed: {_describe(exc)}"
        raise _error(path, problem) from exc
    raw = _RawScene(parts=[], backend=f"{f'cascadio {version}'.strip()} (in a child process)")
    raw.parts = _scene_parts(scene, raw.notes)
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


# --------------------------------------------------------------------------------------
# Shared steps after loading.


def _check_placement(path: pathlib.Path, placement) -> np.ndarray | None:
    """``placement`` as a proper rigid 4x4 (``core.transforms.check_transform``: scaling
    belongs to ``units`` and mirroring would turn faces inside out), or fail naming the file
    and the defect."""
    if placement is None:
        return None
    try:
        return check_transform(placement, "placement")
    except ValueError as exc:
        raise _error(path, str(exc)) from exc


def _decide_units(path: pathlib.Path, raw: _RawScene, units: str | None) -> tuple[str, str]:
    """Pick the unit the coordinates are read in and say why, for the report."""
    if units is None:
        if raw.unit_problem:
            raise _error(
                path,
                f"declares a unit of {raw.unit_problem}, not one of mm, cm, m, in; "
                "pass units= to say what its coordinates are in",
            )
        if raw.declared_units:
            return raw.declared_units, raw.unit_source
        return "mm", "the file has no unit, so the CAD default; pass units= if wrong"
    if raw.unit_problem:
        return units, f"as asked, although the file declares {raw.unit_problem}"
    if raw.declared_units and units != raw.declared_units:
        return units, f"as asked, although the file says {raw.declared_units} ({raw.unit_source})"
    return units, "as asked"


def _clean_part(
    vertices: np.ndarray, faces: np.ndarray
) -> tuple[np.ndarray, np.ndarray, dict[str, int]]:
    """Merge duplicates, drop degenerate faces, drop unused vertices; count each step."""
    vertices, faces, merged = clean.merge_duplicate_vertices(vertices, faces)
    degenerate = clean.degenerate_face_mask(vertices, faces)
    faces = faces[~degenerate]
    vertices, faces, unreferenced = clean.remove_unreferenced_vertices(vertices, faces)
    counts = {"merged": merged, "degenerate": int(degenerate.sum()), "unused": unreferenced}
    return vertices, faces, counts


def _concatenate(parts: list[_RawPart]) -> tuple[np.ndarray, np.ndarray]:
    offsets = np.cumsum([0] + [len(part.vertices) for part in parts[:-1]])
    vertices = np.concatenate([part.vertices for part in parts])
    faces = np.concatenate(
        [np.asarray(p.faces, dtype=np.int64) + o for p, o in zip(parts, offsets, strict=True)]
    )
    return vertices, faces


def _unique_names(names: list[str]) -> list[str]:
    """Make names unique by numbering repeats ``name_2``, ``name_3``... in order."""
    used: set[str] = set()
    out = []
    for name in names:
        base = name or "part"
        candidate, k = base, 1
        while candidate in used:
            k += 1
            candidate = f"{base}_{k}"
        used.add(candidate)
        out.append(candidate)
    return out


def _common_colour(parts: list[_RawPart]) -> np.ndarray | None:
    colours = {None if p.colour is None else tuple(p.colour) for p in parts}
    return np.array(colours.pop()) if len(colours) == 1 and None not in colours else None


def _check_readable(path: pathlib.Path) -> None:
    """Fail before any library sees the file when it is missing, unreadable or empty."""
    if not path.exists():
        raise _error(path, "no such file")
    if not path.is_file():
        raise _error(path, "not a regular file")
    try:
        size = path.stat().st_size
        with path.open("rb"):
            pass
    except OSError as exc:
        raise _error(path, f"cannot be read: {exc.strerror or exc}") from exc
    if size == 0:
        raise _error(path, "the file is empty (0 bytes)")
    if size > MAX_FILE_MB * 2**20:
        raise _error(
            path,
            f"the file has {size / 2**20:.0f} MB, more than the {MAX_FILE_MB} MB the "
            "workbench reads (MAX_FILE_MB); decimate it in a CAD or mesh tool first",
        )


def _scaled_parts(
    path: pathlib.Path, parts: list[_RawPart], scale: float, units: str, suffix: str
) -> list[_RawPart]:
    """Check the raw arrays once and convert them to metres.

    Non-finite coordinates are refused, not repaired: they mean a broken exporter and a
    silently dropped vertex would leave a hole nobody knows about.
    """
    parts = [p for p in parts if len(p.faces)]
    if not parts:
        raise _error(path, f"contains no triangles (read as {MESH_FORMATS[suffix].name})")
    for part in parts:
        # A damaged file can make a reader hand over 2-D points or ragged faces.
        for what, array in (("vertices", part.vertices), ("faces", part.faces)):
            shape = np.shape(array)
            if len(shape) != 2 or shape[1] != 3:
                problem = f"part {part.name!r} has {what} of shape {shape}, not (n, 3)"
                raise _error(path, f"{problem}; the file is damaged")
    bad = sum(int((~np.isfinite(p.vertices)).any(axis=1).sum()) for p in parts)
    if bad:
        counted = _count(bad, "vertex has", "vertices have")
        raise _error(path, f"{counted} NaN or infinite coordinates; refusing to guess them")
    scaled = []
    for part in parts:
        vertices = np.asarray(part.vertices, dtype=np.float64) * scale
        faces = np.asarray(part.faces, dtype=np.int64)
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise _error(
                path, f"part {part.name!r} has face indices outside its {len(vertices)} vertices"
            )
        scaled.append(_RawPart(part.name, vertices, faces, part.colour))
    largest = max(float(np.abs(p.vertices).max()) for p in scaled)
    if largest > clean.MAX_COORDINATE_M:
        raise _error(
            path,
            f"coordinates reach {largest:.3g} m after reading them in {units}; "
            "the file is garbage or the unit is wrong",
        )
    return scaled


def load_mesh(
    path: os.PathLike | str,
    units: str | None = None,
    placement: np.ndarray | None = None,
    split: str = "auto",
    *,
    timeout_s: float = LOAD_TIMEOUT_S,
    memory_limit_mb: float = LOAD_MEMORY_LIMIT_MB,
) -> LoadedMesh:
    """Read a mesh or CAD file into clean, named triangle meshes in metres.

    Parameters
    ----------
    path : path-like
        A file with one of the :data:`SUPPORTED_SUFFIXES` (case-insensitive).
    units : str, optional
        What the file's coordinates are in (``"mm"``, ``"cm"``, ``"m"``, ``"in"`` or a
        spelling like ``"millimeters"``). By default the unit the file or its format
        declares: metres for glTF (the specification), the 3MF ``unit`` attribute, the
        COLLADA ``<unit>``; for STEP and IGES OpenCASCADE applies the file's unit itself
        and ``units`` may only repeat what it hands over (``"m"`` for STEP, ``"mm"`` for
        IGES). Formats without a unit (STL, OBJ, PLY, OFF, 3DS, VRML, X3D, OpenCTM) are
        read as millimetres, the CAD default; scans such as the YCB objects are in metres
        and need ``units="m"``.
    placement : (4, 4) float, optional
        Rigid product-frame placement in metres, applied after the unit conversion.
    split : {"auto", "components", "none"}
        ``"auto"``: a file with several scene-graph nodes (STEP assembly, glTF, 3MF
        objects, OBJ objects, ASCII STL solids) gives one part per node, named after it;
        a single-body file gives one part named after the file stem. ``"components"``:
        the whole mesh split into connected components named ``<stem>_<i>``, in the
        order of their first face. ``"none"``: one part named after the stem.
    timeout_s : float
        Wall-clock limit (s) for a reader run in a child process: cascadio for STEP and
        IGES, pymeshlab for 3DS, COLLADA, VRML, X3D and OpenCTM.
    memory_limit_mb : float
        Memory (address-space) limit (MiB) for such a child. The formats trimesh reads
        in-process are bounded by their input instead (:data:`MAX_FILE_MB`).

    Returns
    -------
    LoadedMesh
        Parts in metres; ``report`` says which backend read the file, which unit was
        assumed and why, and what cleaning changed.

    Raises
    ------
    MeshError
        For a missing, empty, unreadable, truncated or unsupported file, one larger than
        :data:`MAX_FILE_MB` or whose header promises more than it holds, a STEP that
        refers to entities it never defines or that OpenCASCADE reads only in part, a
        crashed loader or one that ran past its time or memory limit, a missing backend
        (naming what to pip install), non-finite coordinates, a file without triangles,
        or a bad argument. The message starts with the file and says what the problem is.

    Notes
    -----
    Cleaning, in metres, per part: vertices within 1 nm are merged (this also closes
    STEP tessellations, which cascadio splits per B-rep face), faces whose height is at
    most 1 nm are dropped, and vertices no face uses are removed. Non-finite coordinates
    are never repaired: they mean a broken exporter, and the user should know.
    """
    path = pathlib.Path(path)
    if split not in _SPLITS:
        raise _error(path, f"split must be one of {_SPLITS}, got {split!r}")
    if units is not None:
        try:
            units = canonical_units(units)
        except ValueError as exc:
            raise _error(path, str(exc)) from None
    matrix = _check_placement(path, placement)
    suffix = path.suffix.lower()
    if suffix not in SUPPORTED_SUFFIXES:
        known = ", ".join(sorted(SUPPORTED_SUFFIXES))
        given = path.suffix or "(no suffix)"
        raise _error(path, f"unsupported file type {given!r}; supported: {known}")
    _check_readable(path)
    if units is not None and suffix in _UNITS_FIXED_BY_READER:
        # Checked before reading: a big STEP takes a while to tessellate.
        fixed, source = _UNITS_FIXED_BY_READER[suffix]
        if units != fixed:
            raise _error(
                path,
                f"units={units!r} cannot apply: {source}, so its coordinates arrive in "
                f"{fixed!r}; leave units=None",
            )

    raw = _LOADERS[SUPPORTED_SUFFIXES[suffix]](path, suffix, timeout_s, memory_limit_mb)
    report = [f"read as {MESH_FORMATS[suffix].name} by {raw.backend}"]
    report += raw.notes

    read_units, why = _decide_units(path, raw, units)
    scale = UNITS_TO_M[read_units]
    report.append(f"coordinates read in {read_units}: {why}; scaled by {scale:g} to metres")

    raw_parts = _scaled_parts(path, raw.parts, scale, read_units, suffix)

    stem = path.stem
    if split == "auto" and len(raw_parts) > 1:
        names = _unique_names([p.name for p in raw_parts])
        pieces = [
            (name, p.vertices, p.faces, p.colour) for name, p in zip(names, raw_parts, strict=True)
        ]
        report.append(f"{len(pieces)} parts from the file's scene graph")
    else:
        vertices, faces = _concatenate(raw_parts)
        pieces = [(stem, vertices, faces, _common_colour(raw_parts))]
        if len(raw_parts) > 1:
            report.append(f"{len(raw_parts)} scene-graph parts joined into one (split={split!r})")

    totals = {"merged": 0, "degenerate": 0, "unused": 0}
    parts: list[MeshPart] = []
    for name, vertices, faces, colour in pieces:
        vertices, faces, counts = _clean_part(vertices, faces)
        for key in totals:
            totals[key] += counts[key]
        if len(faces) == 0:
            report.append(f"dropped part {name!r}: no faces left after cleaning")
            continue
        parts.append(MeshPart(name, vertices, faces, colour))
    if not parts:
        raise _error(path, "contains only degenerate triangles")
    where = f" in {len(parts)} parts" if len(parts) > 1 else ""
    if totals["merged"]:
        merged = _count(totals["merged"], "duplicate vertex", "duplicate vertices")
        report.append(f"merged {merged}{where}")
    if totals["degenerate"]:
        dropped = _count(
            totals["degenerate"], "degenerate (zero-area) face", "degenerate (zero-area) faces"
        )
        report.append(f"dropped {dropped}{where}")
    if totals["unused"]:
        removed = _count(totals["unused"], "unreferenced vertex", "unreferenced vertices")
        report.append(f"removed {removed}{where}")
    if not any(totals.values()):
        report.append("no duplicate vertices, degenerate faces or unreferenced vertices")

    if split == "components":
        parts = _split_components(parts[0], stem)
        report.append(f"split into {len(parts)} connected components")

    if matrix is not None:
        rotation, translation = matrix[:3, :3], matrix[:3, 3]
        parts = [
            MeshPart(p.name, p.vertices @ rotation.T + translation, p.faces, p.colour)
            for p in parts
        ]
        report.append(
            "placed in the product frame (translation "
            + ", ".join(f"{x:g}" for x in translation)
            + " m)"
        )
    return LoadedMesh(path=path, units=read_units, parts=tuple(parts), report=tuple(report))


def _split_components(part: MeshPart, stem: str) -> list[MeshPart]:
    """One part per connected component, named ``<stem>_<i>`` in order of first face."""
    count, labels = clean.face_components(part.faces, len(part.vertices))
    out = []
    for i in range(count):
        vertices, faces, _ = clean.remove_unreferenced_vertices(
            part.vertices, part.faces[labels == i]
        )
        out.append(MeshPart(f"{stem}_{i}", vertices, faces, part.colour))
    return out


def decimate(
    part: MeshPart, target_faces: int, *, timeout_s: float = DECIMATE_TIMEOUT_S
) -> MeshPart:
    """A copy of ``part`` with at most ``target_faces`` faces, for the collision checks.

    First quadric vertex clustering in cubes of :data:`CLUSTER_CELL_M`
    (:func:`workbench.io._mesh_clean.cluster_vertices`): one compiled pass in this process
    (0.25 s for 1.27M faces, the GIL released), which moves no vertex by more than the
    cube's diagonal (0.87 mm) and takes the dense tessellation of CAD surfaces to what
    their shape needs. Only where that is still above the target (a large, finely shaped
    part), quadric edge collapse by fast-simplification (the decimator trimesh uses) takes
    the clustered copy the rest of the way, in a child process with a timeout, on the part
    centred and in millimetres (:data:`DECIMATE_UNIT_M`). A child and not this process: the
    library keeps its mesh in global variables (two threads decimating at once would mix
    them), holds the GIL for the whole simplification, and cannot be stopped from outside.
    Where fast-simplification stops above the target (its collapses must keep every angle
    above 2.6 deg, which long thin CAD strips can block), pymeshlab's quadric edge collapse
    with planar quadrics finishes the job, in its own child.

    Parameters
    ----------
    part : MeshPart
        Left untouched (it is immutable); returned as it is when it already has at most
        ``target_faces`` faces.
    target_faces : int
        Upper bound on the faces of the result, at least 4.
    timeout_s : float
        Wall-clock limit for each child (the decimation, and pymeshlab's if needed).

    Returns
    -------
    MeshPart
        Same name and colour; the shape is approximated, so keep the full mesh for the
        final exact checks. Clustering alone bounds the error by the cube's diagonal; a
        quadric pass after it minimises the error, it does not cap it. Measured
        (``docs/performance.md``, "A big product"), against the stated tolerance
        :data:`workbench.io.geometry.COLLISION_TOLERANCE_M` (2 mm).

    Raises
    ------
    MeshError
        When the quadric pass is needed and fast-simplification is missing, crashes, runs
        out of time or returns no faces, or stops above the target and pymeshlab is
        missing, fails or cannot reach it either; the message names the part.
    """
    if not isinstance(part, MeshPart):
        raise TypeError(f"decimate needs a MeshPart, got {type(part).__name__}")
    if isinstance(target_faces, bool) or not isinstance(target_faces, int | np.integer):
        raise MeshError(f"part {part.name!r}: target_faces must be an int, got {target_faces!r}")
    if target_faces < 4:
        raise MeshError(f"part {part.name!r}: target_faces must be at least 4, got {target_faces}")
    if len(part.faces) <= target_faces:
        return part

    def error(problem: str) -> MeshError:
        return MeshError(f"part {part.name!r}: decimating to {target_faces} faces: {problem}")

    vertices, faces = clean.cluster_vertices(part.vertices, part.faces, CLUSTER_CELL_M)
    if len(faces) == 0:  # a part smaller than a cube: leave it all to the quadric pass
        vertices, faces = part.vertices, part.faces
    if len(faces) > target_faces:
        vertices, faces = _quadric_decimate(vertices, faces, int(target_faces), timeout_s,
                                            error)
    vertices, faces, _ = clean.remove_unreferenced_vertices(vertices, faces)
    try:
        return MeshPart(part.name, vertices, faces, part.colour)
    except ValueError as exc:
        raise error(f"the decimation returned a broken mesh ({exc})") from None


def _quadric_decimate(
    vertices: np.ndarray,
    faces: np.ndarray,
    target_faces: int,
    timeout_s: float,
    error: Callable[[str], MeshError],
) -> tuple[np.ndarray, np.ndarray]:
    """fast-simplification, then pymeshlab where it stops above the target, both in a
    child, on the mesh centred and in millimetres; the result in the input's frame."""
    centre = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    scale = 1.0 / DECIMATE_UNIT_M
    vertices, faces = _fast_simplify(
        (vertices - centre) * scale, faces, target_faces, timeout_s, error
    )
    if len(faces) > target_faces:
        meshes = _pymeshlab_runner.run_job(
            {"op": "decimate", "target_faces": target_faces},
            timeout_s=timeout_s,
            what=f"pymeshlab decimation (fast-simplification stopped at {len(faces)} faces)",
            error=error,
            inputs={"vertices": vertices, "faces": faces},
        )
        _, vertices, faces = meshes[0]
        if len(faces) > target_faces:
            raise error(f"pymeshlab stopped at {len(faces)} faces")
    if len(faces) == 0:
        raise error("the decimation left no faces")
    return vertices / scale + centre, faces


def _fast_simplify(
    vertices: np.ndarray,
    faces: np.ndarray,
    target_faces: int,
    timeout_s: float,
    error: Callable[[str], MeshError],
) -> tuple[np.ndarray, np.ndarray]:
    """fast-simplification's quadric edge collapse in a child process, with the native
    readers' time and memory limits (:mod:`workbench.io._loader_runner`);
    ``(vertices (k, 3) float64, faces (m, 3) int64)``, ``m`` possibly above the target."""
    if importlib.util.find_spec("fast_simplification") is None:
        raise error("fast-simplification is not installed: pip install fast-simplification")
    arrays = {"vertices": np.ascontiguousarray(vertices, dtype=np.float64),
              "faces": np.ascontiguousarray(faces, dtype=np.int64)}

    def read(out: str, _output: str) -> tuple[np.ndarray, np.ndarray]:
        with np.load(out, allow_pickle=False) as data:
            return data["vertices_0"], data["faces_0"].astype(np.int64)

    return _loader_runner.run_job(
        {"op": "simplify", "target_faces": int(target_faces),
         "aggression": float(DECIMATE_AGGRESSION)},
        read,
        timeout_s=timeout_s,
        memory_limit_bytes=LOAD_MEMORY_LIMIT_MB * 2**20,
        what="fast-simplification decimation",
        error=error,
        write_inputs=lambda path: np.savez(path, **arrays),
    )


def file_sha256(path: os.PathLike | str) -> str:
    """The SHA-256 of a file as lowercase hex, read in 1 MiB blocks.

    Layout files record it so that a changed product file is noticed on reload.

    Raises
    ------
    MeshError
        If the file cannot be read; the message names it.
    """
    digest = hashlib.sha256()
    try:
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
    except OSError as exc:
        raise _error(path, f"cannot be read: {exc.strerror or exc}") from exc
    return digest.hexdigest()
