"""Fuzzing the mesh loaders: whatever a file holds, a LoadedMesh or a clean MeshError.

The seeds are real files (``tests/data/meshes``, see its README) and formats made from
them at test time: the Heathkit knob as ASCII and binary STL, OBJ, binary and text PLY and
OFF (trimesh export) and as 3DS, COLLADA, VRML, X3D and OpenCTM (pymeshlab), the operation
panel as GLB, glTF (one file, a data URI) and 3MF, the bottle as STEP, and a small IGES
plate. They are mutated the ways files break: bytes flipped, cut short, digits inserted
into numbers, a slice repeated, and format-aware damage: a header's counts changed (binary
STL, PLY, OFF, the GLB chunk lengths, glTF accessor counts and buffer lengths, 3DS chunk
lengths and list counts), the 3MF's XML damaged and re-zipped, a STEP entity renamed or
pointed at an entity that does not exist. The contract
(``workbench.io.meshes.load_mesh``): it returns a :class:`LoadedMesh` or raises a
:class:`MeshError` whose message starts with the file's path; never another exception, never
a hang (an alarm turns one into a failure here), never the death of this process.

The mutator draws from a :class:`random.Random`, so the same code serves hypothesis here (a
few derandomized examples per format; those read in a child process, 0.5-1 s a case, are
marked slow) and ``tests/bench/fuzz_meshes.py`` (a long seeded campaign that also
counts hangs and crashes of the loading process).
"""

from __future__ import annotations

import io
import random
import re
import shutil
import signal
import struct
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from workbench.io.meshes import LoadedMesh, MeshError, load_mesh

DATA = Path(__file__).resolve().parents[1] / "data" / "meshes"

#: Wall-clock limit given to the child-process readers while fuzzing (s): the bundled
#: bottle takes about 1 s, so a case that reaches this is a hang the timeout stopped.
CHILD_TIMEOUT_S = 10.0
#: A load in this process that takes longer than this is a hang (s).
HANG_S = 60


# --------------------------------------------------------------------------------------
# Seeds


def _iges_plate(path: Path) -> Path:
    """A 10 x 20 mm IGES plate (test_meshes.write_iges_plate, millimetres)."""
    from test_meshes import write_iges_plate

    return write_iges_plate(path, 2, "MM", 10.0, 20.0)


#: The formats only pymeshlab writes, made from the knob by pymeshlab (in a child).
PYMESHLAB_FORMATS = ("3ds", "dae", "wrl", "x3d", "ctm")


def seed_files(folder: Path) -> dict[str, Path]:
    """One real file per fuzzed format, written into ``folder`` (trimesh and pymeshlab
    make the ones not shipped)."""
    import subprocess
    import sys

    import trimesh
    from test_meshes import _PYMESHLAB_SAVE

    knob = trimesh.load(DATA / "heathkit_knob_medium_concentric.stl")
    seeds = {
        "stl_ascii": shutil.copyfile(
            DATA / "heathkit_knob_medium_concentric.stl", folder / "knob_ascii.stl"
        ),
        "stl_binary": folder / "knob_binary.stl",
        "obj": folder / "knob.obj",
        "ply_binary": folder / "knob_binary.ply",
        "ply_ascii": folder / "knob_ascii.ply",
        "off": folder / "knob.off",
        "glb": shutil.copyfile(DATA / "operation_panel.glb", folder / "panel.glb"),
        "3mf": shutil.copyfile(DATA / "operation_panel.3mf", folder / "panel.3mf"),
        "step": shutil.copyfile(DATA / "bottle_with_cap.step", folder / "bottle.step"),
        "iges": _iges_plate(folder / "plate.igs"),
    }
    knob.export(seeds["stl_binary"], file_type="stl")
    knob.export(seeds["obj"])
    knob.export(seeds["ply_binary"], encoding="binary")
    knob.export(seeds["ply_ascii"], encoding="ascii")
    knob.export(seeds["off"])
    seeds["gltf"] = folder / "panel.gltf"  # one file, its buffer a data URI
    gltf = trimesh.load_scene(DATA / "operation_panel.glb").export(
        file_type="gltf", embed_buffers=True
    )
    seeds["gltf"].write_bytes(gltf["model.gltf"])
    made = [folder / f"knob.{ext}" for ext in PYMESHLAB_FORMATS]
    subprocess.run(
        [sys.executable, "-c", _PYMESHLAB_SAVE, str(seeds["stl_ascii"]), *map(str, made)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    seeds.update(zip(PYMESHLAB_FORMATS, made, strict=True))
    return seeds


#: Formats whose reader runs in a child process (0.5-1 s a case).
CHILD_FORMATS = ("step", "iges", *PYMESHLAB_FORMATS)


# --------------------------------------------------------------------------------------
# Mutations


def _count_values(rng: random.Random, n: int) -> int:
    """A count to put where ``n`` was: off by one, multiplied, or the largest there is
    (capped at 32 bits, what the binary headers hold)."""
    value = rng.choice([0, 1, max(n - 1, 0), n + 1, 2 * n, 1000 * n, 2**31 - 1, 2**32 - 1])
    return min(value, 2**32 - 1)


def flip_bytes(rng: random.Random, data: bytes, fmt: str) -> bytes:
    out = bytearray(data)
    for _ in range(rng.randint(1, 8)):
        out[rng.randrange(len(out))] = rng.randrange(256)
    return bytes(out)


def truncate(rng: random.Random, data: bytes, fmt: str) -> bytes:
    return data[: rng.randrange(1, len(data))] if len(data) > 1 else data


def insert_digits(rng: random.Random, data: bytes, fmt: str) -> bytes:
    """Lengthen a number (text formats) or insert digits anywhere (binary ones)."""
    digits = rng.choice([b"9" * rng.randint(1, 25), b"1799999999999999999999", b"-0", b"e308"])
    numbers = [m.end() for m in re.finditer(rb"\d", data[:200_000])]
    at = rng.choice(numbers) if numbers else rng.randrange(len(data))
    return data[:at] + digits + data[at:]


def repeat_slice(rng: random.Random, data: bytes, fmt: str) -> bytes:
    start = rng.randrange(len(data))
    piece = data[start : start + rng.randint(1, 4096)]
    at = rng.randrange(len(data))
    return data[:at] + piece * rng.randint(1, 4) + data[at:]


def _replace_number(rng: random.Random, data: bytes, pattern: bytes) -> bytes:
    matches = list(re.finditer(pattern, data[:65536]))
    if not matches:
        return flip_bytes(rng, data, "")
    m = rng.choice(matches)
    value = _count_values(rng, int(m[2]))
    return data[: m.start(2)] + str(value).encode() + data[m.end(2) :]


def change_counts(rng: random.Random, data: bytes, fmt: str) -> bytes:
    """Change what a header promises, or point an index or reference outside the file."""
    if fmt == "stl_binary" and len(data) >= 84:
        out = bytearray(data)
        struct.pack_into("<I", out, 80, _count_values(rng, struct.unpack_from("<I", data, 80)[0]))
        return bytes(out)
    if fmt in ("ply_binary", "ply_ascii"):
        return _replace_number(rng, data, rb"(element \w+ )(\d+)")
    if fmt == "off":
        return _replace_number(rng, data, rb"(OFF\s+(?:\d+\s+)?)(\d+)")
    if fmt == "obj":
        return _replace_number(rng, data, rb"(\nf \d+ \d+ )(\d+)")
    if fmt == "stl_ascii":
        return _replace_number(rng, data, rb"(vertex )(\d+)")
    if fmt == "gltf":
        return _replace_number(rng, data, rb'("(?:count|byteLength|byteOffset)":\s*)(\d+)')
    if fmt == "3ds" and len(data) >= 6:
        # The main chunk's length, or the count after a vertex (0x4110) or face (0x4120)
        # list's chunk header (the pattern may also match elsewhere: damage all the same).
        out = bytearray(data)
        lists = [m.start() + 6 for m in re.finditer(rb"[\x10\x20]\x41", data)]
        lists = [at for at in lists if at + 2 <= len(out)]
        if lists and rng.random() < 0.7:
            struct.pack_into("<H", out, rng.choice(lists), rng.choice([0, 1, 65535]))
        else:
            struct.pack_into("<I", out, 2, _count_values(rng, struct.unpack_from("<I", out, 2)[0]))
        return bytes(out)
    if fmt == "glb" and len(data) >= 20:
        out = bytearray(data)
        at = rng.choice([8, 12, 20 + (struct.unpack_from("<I", data, 12)[0] + 3) // 4 * 4])
        if at + 4 <= len(out):
            value = _count_values(rng, struct.unpack_from("<I", out, at)[0])
            struct.pack_into("<I", out, at, value)
            return bytes(out)
        return _replace_number(rng, data, rb'("count":)(\d+)')
    if fmt == "3mf":
        return _damage_3mf(rng, data)
    if fmt == "step":
        if rng.random() < 0.5:
            return _replace_number(rng, data, rb"(,#)(\d+)")
        names = list(re.finditer(rb"= ([A-Z_]+)\(", data))
        if not names:
            return flip_bytes(rng, data, fmt)
        m = rng.choice(names)
        name = bytearray(m[1])
        name[rng.randrange(len(name))] = rng.choice(b"ABCDEFGHIJKLMNOPQRSTUVWXYZ_7")
        return data[: m.start(1)] + bytes(name) + data[m.end(1) :]
    return insert_digits(rng, data, fmt)


def _damage_3mf(rng: random.Random, data: bytes) -> bytes:
    """Damage the 3MF's model XML (a count, an index, a flipped byte) and zip it again."""
    name = "3D/3dmodel.model"
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            entries = {info.filename: archive.read(info) for info in archive.infolist()}
        model = entries[name]
    except (zipfile.BadZipFile, zlib.error, KeyError, ValueError, EOFError, OSError):
        return flip_bytes(rng, data, "3mf")  # an earlier mutation broke the zip already
    choice = rng.randrange(3)
    if choice == 0:
        model = _replace_number(rng, model, rb'(v[123]=")(\d+)')
    elif choice == 1:
        model = flip_bytes(rng, model, "3mf")
    else:
        model = insert_digits(rng, model, "3mf")
    entries[name] = model
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        for entry, content in entries.items():
            archive.writestr(entry, content)
    return out.getvalue()


MUTATIONS: tuple[Callable[[random.Random, bytes, str], bytes], ...] = (
    flip_bytes,
    truncate,
    insert_digits,
    repeat_slice,
    change_counts,
)


def mutate(rng: random.Random, data: bytes, fmt: str) -> tuple[str, bytes]:
    """One or two mutations of ``data``; returns their names and the result."""
    names, out = [], data
    for _ in range(rng.choice([1, 1, 1, 2])):
        if len(out) < 2:
            break
        mutation = rng.choice(MUTATIONS)
        names.append(mutation.__name__)
        out = mutation(rng, out, fmt) or out[:1]
    return "+".join(names), out


# --------------------------------------------------------------------------------------
# The contract


class Hang(Exception):
    """A load in this process ran past :data:`HANG_S`."""


def _alarm(signum, frame):
    raise Hang(f"load_mesh ran past {HANG_S} s")


def check_one(path: Path, fmt: str) -> str:
    """Load ``path``; return ``"ok"`` or the MeshError's message without the path.

    Raises AssertionError when the contract is broken: another exception, a message that
    does not start with the path, or a hang in this process.
    """
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_S)
    try:
        loaded = load_mesh(path, timeout_s=CHILD_TIMEOUT_S)
    except MeshError as exc:
        message = str(exc)
        assert message.startswith(f"{path}: "), message
        return message[len(f"{path}: ") :]
    except Hang as exc:
        raise AssertionError(f"{fmt}: {exc}") from None
    except Exception as exc:
        raise AssertionError(f"{fmt}: {type(exc).__name__} escaped load_mesh: {exc}") from exc
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    assert isinstance(loaded, LoadedMesh)
    assert loaded.parts and all(len(part.faces) for part in loaded.parts)
    return "ok"


# --------------------------------------------------------------------------------------
# The suite's budget: deterministic, a few seconds per in-process format


@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> dict[str, Path]:
    return seed_files(tmp_path_factory.mktemp("seeds"))


def _fuzz(seeds: dict[str, Path], tmp_path: Path, fmt: str, rng: random.Random) -> None:
    source = seeds[fmt]
    _, data = mutate(rng, source.read_bytes(), fmt)
    path = tmp_path / f"case{source.suffix}"
    path.write_bytes(data)
    check_one(path, fmt)


_FAST = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
_CHILD = settings(
    max_examples=4,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


@pytest.mark.parametrize(
    "fmt",
    ["stl_ascii", "stl_binary", "obj", "ply_binary", "ply_ascii", "off", "glb", "gltf", "3mf"],
)
@_FAST
@given(rng=st.randoms(use_true_random=False))
def test_in_process_formats_load_or_fail_cleanly(seeds, tmp_path, fmt, rng):
    _fuzz(seeds, tmp_path, fmt, rng)


@pytest.mark.slow
@pytest.mark.parametrize("fmt", CHILD_FORMATS)
@_CHILD
@given(rng=st.randoms(use_true_random=False))
def test_child_process_formats_load_or_fail_cleanly(seeds, tmp_path, fmt, rng):
    _fuzz(seeds, tmp_path, fmt, rng)


def test_the_seeds_themselves_load(seeds, tmp_path):
    # Otherwise every case would fail for the seed's sake and the fuzzing test nothing.
    for fmt, path in seeds.items():
        assert check_one(path, fmt) == "ok", fmt
