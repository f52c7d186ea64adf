"""Cheap structural checks of mesh files, run before a library parses them.

Some libraries accept broken files without complaint: trimesh returns an empty scene for a
truncated ASCII STL, pymeshlab loads the first part of a truncated 3DS and OpenCASCADE the
first part of a STEP cut in half. Formats that state their own length, counts or end
marker can be checked cheaply, turning a silent half-mesh into a clear error; the same
checks bound the work a parser is asked to do (a header's counts must fit the file, a
zip's entries must fit a limit). Each function returns a problem description, or None when
the file looks whole; the caller adds the file name.
"""

from __future__ import annotations

import json
import math
import pathlib
import re
import stat
import struct
import urllib.parse
import xml.etree.ElementTree as ET
import zipfile
import zlib

#: How far from either end of a file to look for a header or an end marker (bytes).
_PEEK = 4096


def _head_tail(path: pathlib.Path) -> tuple[bytes, bytes, int]:
    size = path.stat().st_size
    with path.open("rb") as f:
        head = f.read(_PEEK)
        f.seek(max(0, size - _PEEK))
        tail = f.read()
    return head, tail, size


def check_stl(path: pathlib.Path) -> str | None:
    """Check that an STL is a complete binary STL or a complete ASCII STL.

    A binary STL's size is fixed by its triangle count (84 + 50 n bytes); an ASCII STL
    ends with ``endsolid``. Binary files whose 80-byte header happens to start with
    ``solid`` (SolidWorks writes such) are recognised by the size first.
    """
    head, tail, size = _head_tail(path)
    if size >= 84:
        (n,) = struct.unpack_from("<I", head, 80)
        if size >= 84 + 50 * n:
            return None
        binary_problem = (
            f"as binary STL its header promises {n} triangles ({84 + 50 * n} bytes) "
            f"but the file has {size} bytes"
        )
    else:
        binary_problem = f"it has {size} bytes, fewer than the 84 of an empty binary STL"
    if head.lstrip()[:5].lower() == b"solid":
        if b"endsolid" in tail.lower():
            return None
        return f"truncated ASCII STL: it does not end with 'endsolid' ({binary_problem})"
    return f"not an STL file: it does not start with 'solid' and {binary_problem}"


#: A STEP string and a comment: '#12' inside either is no reference. An escaped quote
#: ('') splits a string into two matches, which removes the same text.
_STEP_STRING = re.compile(rb"'[^']*'")
_STEP_COMMENT = re.compile(rb"/\*.*?\*/", re.S)
_STEP_DEFINITION = re.compile(rb"#(\d+)\s*=")
_STEP_REFERENCE = re.compile(rb"#(\d+)")


#: An entity instance's type: ``#12 = CARTESIAN_POINT(``. Complex instances
#: (``#12 = ( A() B() )``) are not checked.
_STEP_INSTANCE_TYPE = re.compile(rb"#\d+\s*=\s*([^\s(#;=]+)\s*\(")
_STEP_NAME = re.compile(rb"[A-Z][A-Z0-9_]*")
#: The type names in a reader's binary: upper-case runs ending in a NUL.
_BINARY_NAME = re.compile(rb"[A-Z][A-Z0-9_]{2,}(?=\x00)")


def step_vocabulary(libraries: list[pathlib.Path]) -> bytes | None:
    """The entity type names a STEP reader's libraries hold, as one NUL-separated blob:
    ``b"NAME\\0" in blob`` says the reader knows ``NAME``. The linker merges a string
    into the tail of a longer one (``LINE`` is the end of ``POLYLINE``), so the test is
    "ends one of the strings", which the blob's substring search gives. ``None`` when no
    library is found (the check is then skipped)."""
    chunks = []
    for library in libraries:
        try:
            chunks.extend(_BINARY_NAME.findall(library.read_bytes()))
        except OSError:
            continue
    return b"\x00" + b"\x00".join(chunks) + b"\x00" if chunks else None


def _unknown_step_type(body: bytes, vocabulary: bytes) -> str | None:
    """The first entity type of a DATA section the reader does not know, or None."""
    seen: set[bytes] = set()
    for match in _STEP_INSTANCE_TYPE.finditer(body):
        name = match.group(1)
        if name in seen:
            continue
        seen.add(name)
        if not _STEP_NAME.fullmatch(name) or name + b"\x00" not in vocabulary:
            return name.decode("ascii", "backslashreplace")
    return None


def check_step(path: pathlib.Path, vocabulary: bytes | None = None) -> str | None:
    """Check the ISO 10303-21 header, the end marker, that every reference is defined and,
    given the reader's ``vocabulary`` (:func:`step_vocabulary`), that it knows every
    entity type.

    A STEP cut short and given its end marker back (an interrupted copy, an editor that
    saved half) still reads: OpenCASCADE drops whatever refers to the missing entities
    and hands over the rest without a word (half of the bundled bottle loads as one part
    of 5,300 faces instead of two of 31,448). Writers define every entity they refer to,
    so one reference to an entity the file never defines is a sure sign of a damaged
    file. An entity of a type the reader does not know (one changed letter:
    ``ADVQNCED_FACE``) is skipped just as silently, with the face or the solid it was:
    a type missing from the reader's vocabulary is a misspelling, or a schema the reader
    cannot read. The scan is regular expressions over the DATA section: 2 ms for the
    bundled bottle, 2-3 s for a 43 MB assembly that takes a minute to tessellate.
    """
    head, tail, _ = _head_tail(path)
    if b"ISO-10303-21" not in head:
        return "not a STEP file: no ISO-10303-21 header at its start"
    if b"END-ISO-10303-21" not in tail:
        return "truncated STEP file: it does not end with END-ISO-10303-21"
    data = path.read_bytes()
    start = data.find(b"DATA;")
    if start < 0:
        return "not a STEP file: it has no DATA section"
    body = _STEP_STRING.sub(b"", data[start:])
    if b"/*" in body:
        body = _STEP_COMMENT.sub(b"", body)
    defined = set(_STEP_DEFINITION.findall(body))
    missing = set(_STEP_REFERENCE.findall(body)) - defined
    if missing:  # compared as numbers too: #012 and #12 are the same entity
        missing = {int(n) for n in missing} - {int(n) for n in defined}
    if missing:
        first = min(missing)
        others = f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""
        return (
            f"the file refers to entity #{first}{others}, which it never defines: it looks "
            "truncated or damaged, and reading it would silently lose the shapes that use it"
        )
    if vocabulary is not None and (unknown := _unknown_step_type(body, vocabulary)):
        return (
            f"it has an entity of type {unknown!r}, which the STEP reader does not know: a "
            "misspelt or damaged entity, and reading it would silently lose the shape it "
            "belongs to"
        )
    return None


def _iges_records(data: bytes) -> list[bytes]:
    lines = [line.rstrip(b"\r") for line in data.split(b"\n")]
    if len(lines) == 1 and len(data) > 80:  # fixed 80-byte records without newlines
        lines = [data[i : i + 80] for i in range(0, len(data), 80)]
    return [line for line in lines if line.strip()]


def check_iges(path: pathlib.Path) -> str | None:
    """Check that an IGES file starts with a Start record and ends with its Terminate one.

    IGES records are 80 columns with the section letter in column 73 (S, G, D, P, T).
    """
    head, tail, _ = _head_tail(path)
    first = _iges_records(head)[:1]
    if not first or len(first[0]) < 73 or first[0][72:73] not in (b"S", b"F", b"C"):
        return "not an IGES file: its first record has no S in column 73"
    last = _iges_records(tail)[-1:]
    if not last or len(last[0]) < 73 or last[0][72:73] != b"T":
        return "truncated IGES file: its last record is not the Terminate (T) section"
    return None


def _counts_fit(promised: list[tuple[str, int, int]], available: int) -> str | None:
    """Compare what a header promises with the bytes that follow it.

    ``promised`` holds (what, count, least bytes each). Returns a problem or None.
    """
    needed = sum(count * each for _, count, each in promised)
    if needed <= available:
        return None
    listed = " and ".join(f"{count} {what}" for what, count, _ in promised)
    return (
        f"its header promises {listed}, which take at least {needed} bytes, but only "
        f"{available} follow the header: the file is truncated or its header is wrong"
    )


def check_off(path: pathlib.Path) -> str | None:
    """Check that the counts an OFF header promises fit the file.

    In text, a vertex takes at least 6 bytes (three numbers and their separators) and a
    triangle at least 8 (``3 a b c``), so a header promising more than the file can hold
    is refused before the parser sees it.
    """
    counts = off_counts(path)
    if counts is None:
        return None
    n_vertices, n_faces = counts
    if n_vertices < 0 or n_faces < 0:
        return f"its header promises negative counts ({n_vertices} vertices, {n_faces} faces)"
    size = path.stat().st_size
    return _counts_fit([("vertices", n_vertices, 6), ("faces", n_faces, 8)], size)


def off_counts(path: pathlib.Path) -> tuple[int, int] | None:
    """The vertex and face counts an OFF header promises, or None if it cannot be read.

    trimesh reads a truncated OFF without complaint, so the loader compares what it got
    with these. The counts follow the ``OFF`` keyword (``COFF``, ``NOFF``... too), on the
    same line or the next one that is not a comment.
    """
    head, _, _ = _head_tail(path)
    tokens: list[bytes] = []
    for line in head.splitlines():
        line = line.split(b"#", 1)[0].strip()
        if line:
            tokens += line.split()
        if len(tokens) >= 3:
            break
    if not tokens or not tokens[0].upper().endswith(b"OFF"):
        return None
    try:
        return int(tokens[1]), int(tokens[2])
    except (IndexError, ValueError):
        return None


#: Bytes of one PLY scalar by type name (the PLY specification's names and numpy-style ones).
_PLY_SIZES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1,
    "short": 2, "ushort": 2, "int16": 2, "uint16": 2,
    "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}  # fmt: skip
#: How far into a PLY file its ``end_header`` line must come (bytes).
_PLY_HEADER_MAX = 1 << 16


def check_ply(path: pathlib.Path) -> str | None:
    """Check that the element counts a PLY header promises fit the file.

    A binary element takes at least the bytes of its scalar properties plus the count of
    each list; a text element at least two bytes (a digit and a separator) per property.
    trimesh reads binary PLY by those counts, so this bounds its work by the file size.
    """
    with path.open("rb") as f:
        head = f.read(_PLY_HEADER_MAX)
    if not head.startswith(b"ply"):
        return "not a PLY file: it does not start with 'ply'"
    end = head.find(b"end_header")
    if end < 0:
        return f"not a complete PLY file: no end_header line in its first {_PLY_HEADER_MAX} bytes"
    body_start = head.find(b"\n", end)
    body_start = len(head) if body_start < 0 else body_start + 1
    binary, elements = True, []
    for line in head[:end].decode("ascii", "replace").splitlines():
        words = line.split()
        if not words:
            continue
        if words[0] == "format" and len(words) > 1:
            binary = words[1] != "ascii"
        elif words[0] == "element" and len(words) == 3:
            try:
                elements.append([words[1], int(words[2]), 0])
            except ValueError:
                return f"its header gives element {words[1]!r} the count {words[2]!r}"
            if elements[-1][1] < 0:
                return f"its header gives element {words[1]!r} a negative count"
        elif words[0] == "property" and elements and len(words) >= 3:
            scalar = words[2] if words[1] == "list" else words[1]
            elements[-1][2] += _PLY_SIZES.get(scalar, 1) if binary else 2
    available = path.stat().st_size - body_start
    return _counts_fit([(f"{name} elements", count, each) for name, count, each in elements],
                       max(available, 0))  # fmt: skip


#: How much of a zip entry is decompressed at a time while checking it (bytes).
_ZIP_CHUNK = 1 << 20


def _mb(n_bytes: int) -> str:
    return f"{n_bytes / 2**20:,.1f} MB"


def check_zip_sizes(path: pathlib.Path, limit_bytes: int) -> str | None:
    """Check a zip container's (3MF) entries before the parser decompresses them.

    The declared sizes (the central directory's) must stay within ``limit_bytes``, each
    and in all. That alone does not bound the work: :mod:`zipfile` stops *returning* an
    entry's bytes at its declared size, but a one-call ``read()`` (what trimesh does)
    first decompresses all the compressed data behind it (measured: an entry declaring
    1,000 bytes with 100 MB behind it peaked at 220 MB before its CRC check failed).
    So each entry is also decompressed here, 1 MB at a time, which stops at the
    declared size and checks the CRC: 0.5 s for the 116 MB of XML of 1.3M triangles.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            entries = archive.infolist()
            total = 0
            for info in entries:
                if info.file_size > limit_bytes:
                    return (
                        f"its entry {info.filename!r} decompresses to {_mb(info.file_size)}, "
                        f"more than the {_mb(limit_bytes)} allowed (a damaged file or a zip bomb)"
                    )
                total += info.file_size
            if total > limit_bytes:
                return (
                    f"its {len(entries)} entries decompress to {_mb(total)} in all, more than "
                    f"the {_mb(limit_bytes)} allowed (a damaged file or a zip bomb)"
                )
            for info in entries:
                with archive.open(info) as entry:
                    while entry.read(_ZIP_CHUNK):
                        pass
    except (zipfile.BadZipFile, zipfile.LargeZipFile, NotImplementedError) as exc:
        return f"not a readable 3MF file: its zip archive is damaged ({exc})"
    except (OSError, ValueError, EOFError, RuntimeError, zlib.error) as exc:
        return (
            f"not a readable 3MF file: its zip archive cannot be read ({type(exc).__name__}: {exc})"
        )
    return None


def _gltf_json(path: pathlib.Path) -> dict | str | None:
    """The JSON of a glTF or GLB file, a problem if it is no JSON object, or None when
    the GLB's binary header is broken (trimesh says how)."""
    with path.open("rb") as f:
        if path.suffix.lower() == ".glb":
            head = f.read(20)
            if len(head) < 20 or head[:4] != b"glTF":
                return None
            (length,) = struct.unpack_from("<I", head, 12)
            text, where = f.read(length), "its JSON chunk"
        else:
            text, where = f.read(), "its text"
    try:
        tree = json.loads(text)
    except UnicodeDecodeError as exc:
        return f"not a glTF file: {where} is not UTF-8 ({exc.reason} at byte {exc.start})"
    except ValueError as exc:
        return f"not a glTF file: {where} is not valid JSON ({exc})"
    if not isinstance(tree, dict):
        return f"not a glTF file: {where} is JSON but not an object"
    return tree


def _resolved_like_trimesh(folder: pathlib.Path, uri: str) -> pathlib.Path | None:
    """The file trimesh's resolver would open for ``uri``, or None if it opens none.

    trimesh tries the name, the name without a leading slash and its last component,
    each resolved (symbolic links too) inside the file's folder, and takes the first
    that exists; names escaping the folder are refused.
    """
    name = uri.strip()
    for candidate in (name, name.lstrip("/"), name.replace("\\", "/").rsplit("/", 1)[-1]):
        try:
            target = (folder / candidate).resolve()
            if target.is_relative_to(folder) and target.exists():
                return target
        except (OSError, ValueError):  # a name too long, or with a NUL: no file
            continue
    return None


def check_gltf_resources(path: pathlib.Path, limit_bytes: int) -> str | None:
    """Check a glTF's JSON and the files it refers to (buffers, images) before trimesh.

    JSON that does not parse is reported as such (trimesh's own message for it is a
    ``FileNotFoundError`` naming a ``model.gltf`` that nobody asked for).

    Each must be a regular file: a named pipe in the folder would block the reader
    forever. All of them together must stay within ``limit_bytes``. Data URIs are part
    of the file and bounded by its size; names trimesh will not open are its problem.
    """
    tree = _gltf_json(path)
    if not isinstance(tree, dict):
        return tree
    folder = path.resolve().parent
    total = 0
    for kind in ("buffers", "images"):
        items = tree.get(kind)
        for i, item in enumerate(items if isinstance(items, list) else []):
            uri = item.get("uri") if isinstance(item, dict) else None
            if not isinstance(uri, str) or uri.startswith("data:"):
                continue
            targets = {_resolved_like_trimesh(folder, u) for u in (uri, urllib.parse.unquote(uri))}
            for target in targets - {None}:
                where = f"its {kind[:-1]} {i} refers to {uri!r}"
                try:
                    info = target.stat()
                except OSError as exc:
                    return f"{where}, which cannot be read: {exc.strerror or exc}"
                if not stat.S_ISREG(info.st_mode):
                    return f"{where}, which is not a regular file"
                total += info.st_size
    if total > limit_bytes:
        return f"the files it refers to hold {_mb(total)}, more than the {_mb(limit_bytes)} allowed"
    return None


def check_3ds(path: pathlib.Path) -> str | None:
    """Check the 3DS main chunk (id 0x4D4D) and that the file holds all the bytes it claims."""
    head, _, size = _head_tail(path)
    if len(head) < 6:
        return "not a 3DS file: shorter than a chunk header"
    chunk_id, length = struct.unpack_from("<HI", head, 0)
    if chunk_id != 0x4D4D:
        return f"not a 3DS file: it starts with chunk 0x{chunk_id:04X}, not the main chunk 0x4D4D"
    if length > size:
        return f"truncated 3DS file: its main chunk claims {length} bytes but the file has {size}"
    return None


def check_ctm(path: pathlib.Path) -> str | None:
    """Check the OpenCTM magic number (pymeshlab reads garbage as an empty mesh)."""
    head, _, _ = _head_tail(path)
    if head[:4] != b"OCTM":
        return "not an OpenCTM file: it does not start with 'OCTM'"
    return None


#: COLLADA ``<unit meter=...>`` values the workbench names, metres per unit.
_COLLADA_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0, "in": 0.0254}


def collada_asset(path: pathlib.Path) -> tuple[float | None, str | None]:
    """Read ``<asset><unit meter=...>`` and ``<up_axis>`` from a COLLADA file.

    pymeshlab ignores both, so the loader applies the unit itself and reports the axis.
    Parsing stops at the end of ``<asset>``, which comes first, so big files cost nothing.

    Returns
    -------
    metres_per_unit : float or None
        None when the file has no ``<unit>`` (or is not readable XML, or its declaration
        names an encoding Python does not know: pymeshlab will then report the real
        problem).
    up_axis : str or None
        ``"Y_UP"``, ``"Z_UP"`` or ``"X_UP"`` when stated.
    """
    meter: float | None = None
    up_axis: str | None = None
    try:
        for _, element in ET.iterparse(path, events=("end",)):
            tag = element.tag.rsplit("}", 1)[-1]
            if tag == "unit" and element.get("meter") is not None:
                meter = float(element.get("meter"))
            elif tag == "up_axis" and element.text:
                up_axis = element.text.strip()
            elif tag == "asset":
                break
    except (ET.ParseError, ValueError, LookupError):  # LookupError: an unknown encoding
        return None, None
    return meter, up_axis


def collada_unit_name(metres_per_unit: float) -> str | None:
    """Name a COLLADA unit scale as one of ``mm``, ``cm``, ``m``, ``in``, or None."""
    for name, scale in _COLLADA_UNITS.items():
        if math.isclose(metres_per_unit, scale, rel_tol=1e-6):
            return name
    return None
