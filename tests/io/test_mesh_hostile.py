"""Broken and hostile mesh files: every one a MeshError naming the file, never a crash,
a hang, a library traceback or an unbounded allocation of the workbench's process (issue 11).

The native readers run in children (``workbench.io._loader_runner``); these tests break
files the ways the fuzz campaign and the reliability issue found, one reproduction each.
Shared files and fixtures come from ``test_meshes``.
"""

from __future__ import annotations

import importlib.util
import os
import random
import re
import shutil
import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from test_meshes import BOTTLE_STEP, DATA, G1000_STL, KNOB_FACES, KNOB_STL, PANEL

from workbench.io import _loader_runner, _mesh_backends, mesh_store, meshes
from workbench.io import _mesh_sniff as sniff
from workbench.io.meshes import (
    SUPPORTED_SUFFIXES,
    MeshError,
    load_mesh,
)


@pytest.fixture(autouse=True)
def _every_reading_runs_its_reader(monkeypatch):
    """These are tests of the readers: none may be skipped by a file's reading kept from
    an earlier test (``io.mesh_store``)."""
    monkeypatch.setenv(mesh_store.CACHE_ENV, "off")


# --------------------------------------------------------------------------------------
# Broken input: always a MeshError naming the file, never a library traceback


def _source_for(suffix: str, converted: dict[str, Path]) -> Path:
    shipped = {".stl": KNOB_STL, ".step": PANEL["step"], ".glb": PANEL["glb"], ".3mf": PANEL["3mf"]}
    return shipped.get(suffix) or converted[suffix[1:]]


@pytest.mark.parametrize("suffix", sorted(SUPPORTED_SUFFIXES))
def test_empty_file(tmp_path, suffix):
    path = tmp_path / f"empty{suffix}"
    path.write_bytes(b"")
    with pytest.raises(MeshError, match=rf"empty\{suffix}: the file is empty"):
        load_mesh(path)


#: pymeshlab's text formats all fail inside pymeshlab the same way (one child process
#: each, about 0.5 s): X3D stands for COLLADA, VRML and X3D classic here.
_SLOW_TWINS = {".dae", ".wrl", ".x3dv"}


@pytest.mark.parametrize("suffix", sorted(set(SUPPORTED_SUFFIXES) - _SLOW_TWINS))
def test_garbage_bytes(tmp_path, suffix):
    path = tmp_path / f"garbage{suffix}"
    path.write_bytes(random.Random(suffix).randbytes(3000))
    with pytest.raises(MeshError, match=rf"garbage\{suffix}: "):
        load_mesh(path)


@pytest.mark.parametrize(
    "suffix", [".stl", ".stl_binary", ".glb", ".3mf", ".ply", ".off", ".step", ".igs", ".3ds",
               ".x3d"],
)  # fmt: skip
def test_truncated_file(tmp_path, converted, suffix):
    source = G1000_STL if suffix == ".stl_binary" else _source_for(suffix, converted)
    data = source.read_bytes()
    path = tmp_path / f"truncated{source.suffix}"
    path.write_bytes(data[: len(data) * 2 // 3])
    with pytest.raises(MeshError, match=rf"truncated\{source.suffix}: ") as info:
        load_mesh(path)
    assert "Traceback" not in str(info.value)


def test_missing_file_directory_and_unknown_suffix(tmp_path):
    with pytest.raises(MeshError, match=r"nothing\.stl: no such file"):
        load_mesh(tmp_path / "nothing.stl")
    folder = tmp_path / "folder.stl"
    folder.mkdir()
    with pytest.raises(MeshError, match=r"folder\.stl: not a regular file"):
        load_mesh(folder)
    unknown = tmp_path / "model.fbx"
    unknown.write_bytes(b"Kaydara FBX Binary")
    with pytest.raises(MeshError, match=r"model\.fbx: unsupported file type '\.fbx'.*\.stl"):
        load_mesh(unknown)
    upper = tmp_path / "KNOB.STL"
    shutil.copyfile(KNOB_STL, upper)
    assert len(load_mesh(upper).parts[0].faces) == KNOB_FACES


def _corrupt_3ds_face_indices(data: bytes) -> bytes:
    """Point every face of the 3DS at vertex 65000+: pymeshlab's loader segfaults."""
    out = bytearray(data)
    i, end, containers = 6, len(out), {0x3D3D, 0x4000, 0x4100}
    while i + 6 <= end:
        chunk_id, length = struct.unpack_from("<HI", out, i)
        if chunk_id == 0x4120:  # FACE_ARRAY: count, then (a, b, c, flags) uint16
            (count,) = struct.unpack_from("<H", out, i + 6)
            for k in range(count):
                struct.pack_into("<HHH", out, i + 8 + 8 * k, 65000, 65001, 65002)
            return bytes(out)
        if chunk_id in containers:
            i += 6 if chunk_id != 0x4000 else out.index(b"\0", i + 6) + 1 - i
        else:
            i += length
    raise AssertionError("no FACE_ARRAY chunk")


def test_crashing_pymeshlab_loader_is_an_error_not_a_dead_process(converted, tmp_path):
    path = tmp_path / "crash.3ds"
    path.write_bytes(_corrupt_3ds_face_indices(converted["3ds"].read_bytes()))
    # The message tells a crash from a timeout: no clock needed to know which happened.
    with pytest.raises(MeshError, match=r"crash\.3ds: the pymeshlab 3DS loader crashed \(SIG"):
        load_mesh(path, timeout_s=600)


def test_hanging_loader_is_stopped_at_the_timeout(converted, monkeypatch):
    def hang(job_file):
        return [sys.executable, "-c", "import time; time.sleep(60)"]

    monkeypatch.setattr(_loader_runner, "_worker_argv", hang)
    # Only the timeout gives this message (the child would end after 60 s with no result,
    # which is another message): no clock needed.
    with pytest.raises(MeshError, match=r"knob\.x3d: the pymeshlab X3D loader did not finish"):
        load_mesh(converted["x3d"], timeout_s=0.5)


@pytest.mark.parametrize(
    ("suffix", "module", "install"),
    [(".step", "cascadio", "pip install cascadio"), (".3ds", "pymeshlab", "pip install pymeshlab"),
     (".3mf", "lxml", "pip install lxml"), (".stl", "trimesh", "pip install trimesh")],
)  # fmt: skip
def test_missing_backend_names_what_to_install(converted, monkeypatch, suffix, module, install):
    real = importlib.util.find_spec

    def find_spec(name, *args, **kwargs):
        return None if name == module else real(name, *args, **kwargs)

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    path = _source_for(suffix, converted)
    with pytest.raises(MeshError, match=rf"{path.name}.*{install}"):
        load_mesh(path)


def test_importing_the_loader_pulls_in_no_backend_or_gui():
    code = (
        "import sys, workbench.io.meshes\n"
        "heavy = ('pymeshlab', 'cascadio', 'trimesh', 'PySide6', 'vtk', 'vtkmodules')\n"
        "print([m for m in heavy if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.stdout.strip() == "[]", out.stderr


# --------------------------------------------------------------------------------------
# Crashes, hangs and runaway memory (issue 11): every one costs a MeshError naming the
# file, and the process goes on. The broken files are the shipped bottle with one change.


def _bottle_with(tmp_path: Path, name: str, old: bytes, new: bytes) -> Path:
    data = BOTTLE_STEP.read_bytes()
    assert data.count(old) == 1, old
    path = tmp_path / name
    path.write_bytes(data.replace(old, new))
    return path


def test_step_that_crashes_opencascade_is_an_error_and_the_process_lives(tmp_path, monkeypatch):
    # One changed letter: OpenCASCADE segfaults on the unknown entity type. The reader's
    # vocabulary would refuse it first (below); without one (a platform where its
    # libraries are not found), the crash is still only an error.
    monkeypatch.setattr(_mesh_backends, "_step_vocabulary", lambda: None)
    path = _bottle_with(tmp_path, "vec7or.step", b"#716 = VECTOR(", b"#716 = VEC7OR(")
    with pytest.raises(MeshError, match=r"vec7or\.step: the OpenCASCADE STEP reader crashed \(SIG"):
        load_mesh(path)
    assert len(load_mesh(BOTTLE_STEP).parts) == 2  # this process is still here and well


@pytest.mark.parametrize("old, new", [(b"= ADVANCED_FACE(", b"= ADVQNCED_FACE("),
                                      (b"= MANIFOLD_SOLID_BREP(", b"= MANIFOLD_SOLID_BREQ(")])
def test_step_with_a_misspelt_entity_type_is_refused_not_read_in_part(tmp_path, monkeypatch,
                                                                      old, new):
    """OpenCASCADE skips an entity of a type it does not know, and the face or the solid
    it was with it, without a word: the misspelt face loads as 24,860 faces instead of
    26,992, the misspelt solid as one part instead of two. The reader's vocabulary
    refuses both, naming the type."""
    data = BOTTLE_STEP.read_bytes()
    path = tmp_path / "misspelt.step"
    path.write_bytes(data.replace(old, new, 1))
    with pytest.raises(MeshError, match=r"misspelt\.step: .*type '" + new[2:-1].decode()
                       + "', which the STEP reader does not know"):
        load_mesh(path)
    monkeypatch.setattr(_mesh_backends, "_step_vocabulary", lambda: None)
    whole, part = load_mesh(BOTTLE_STEP), load_mesh(path)  # what the check prevents
    assert sum(map(len, (p.faces for p in part.parts))) < sum(
        map(len, (p.faces for p in whole.parts)))


def test_the_step_readers_vocabulary_knows_every_type_of_the_shipped_steps():
    vocabulary = _mesh_backends._step_vocabulary()
    assert vocabulary is not None  # the test machines are Linux, with cascadio's libraries
    for path in [*sorted(DATA.glob("*.step")), BOTTLE_STEP]:
        assert sniff.check_step(path, vocabulary) is None, path


def test_step_that_never_finishes_is_stopped_at_the_timeout(tmp_path):
    # One coordinate made absurd: OpenCASCADE loops for minutes (past 400 s measured).
    path = _bottle_with(
        tmp_path, "huge.step", b"#79 = CARTESIAN_POINT('',(22.164177523777,29.509453365515,",
        b"#79 = CARTESIAN_POINT('',(22.164177523777,1799999999999999999999.,",
    )  # fmt: skip
    with pytest.raises(MeshError, match=r"huge\.step: the OpenCASCADE STEP reader did not finish"):
        load_mesh(path, timeout_s=3)


def test_reader_over_its_memory_limit_names_the_limit():
    # OpenCASCADE's libraries alone need more than 64 MB of address space.
    with pytest.raises(
        MeshError,
        match=r"bottle_with_cap\.step: the OpenCASCADE STEP reader ran out of its 64 MB memory",
    ):
        load_mesh(BOTTLE_STEP, memory_limit_mb=64)


_GROW_AND_CRASH = textwrap.dedent(
    """
    import json, os, resource, sys, time
    limit = json.load(open(sys.argv[1]))["memory_limit_bytes"]
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    held = []
    try:
        while True:
            held.append(bytearray(8 << 20))
    except MemoryError:
        time.sleep(1)  # a native reader stays at its limit a while before it gives up
        os.abort()     # and dies of a signal, as OpenCASCADE does, saying nothing
    """
)


def test_reader_that_crashes_at_its_memory_limit_is_out_of_memory_not_a_crash(monkeypatch):
    monkeypatch.setattr(
        _loader_runner, "_worker_argv", lambda job: [sys.executable, "-c", _GROW_AND_CRASH, job]
    )
    with pytest.raises(MeshError, match=r"ran out of its 256 MB memory limit") as info:
        load_mesh(BOTTLE_STEP, memory_limit_mb=256)
    assert "crashed" not in str(info.value)


def test_opencascade_chatter_stays_out_of_our_output(tmp_path):
    # A missing parenthesis: OpenCASCADE prints "**** ERR StepFile : Incorrect Syntax" to
    # its process's stdout (C stdio, flushed at exit: so a fresh interpreter, not capfd)
    # and reads the rest.
    path = _bottle_with(
        tmp_path, "syntax.step", b"#717 = DIRECTION('',(1.,0.));", b"#717 = DIRECTION('',(1.,0.);"
    )
    code = (
        "import sys\n"
        "from workbench.io.meshes import MeshError, load_mesh\n"
        "try:\n"
        f"    load_mesh({str(path)!r})\n"
        "except MeshError:\n"
        "    pass\n"
        "print('done')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.stdout.strip() == "done", out.stdout + out.stderr
    assert "StepFile" not in out.stderr


def test_step_opencascade_reads_only_in_part_is_refused(tmp_path):
    # The missing parenthesis again: OpenCASCADE drops the entity and what uses it, and
    # says so only on its stdout; the loader reads that and refuses.
    path = _bottle_with(
        tmp_path, "syntax.step", b"#717 = DIRECTION('',(1.,0.));", b"#717 = DIRECTION('',(1.,0.);"
    )
    with pytest.raises(
        MeshError, match=r"syntax\.step: OpenCASCADE found it damaged \(incorrect syntax in \d+ pl"
    ):
        load_mesh(path)


def test_loader_worker_needs_no_workbench():
    """The worker runs by path in a bare interpreter: a broken workbench install must not
    look like a broken mesh file."""
    import ast

    source = Path(_loader_runner.__file__).with_name("_loader_worker.py").read_text()
    imported = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            imported |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module.split(".")[0])
    assert "workbench" not in imported
    assert imported <= {"__future__", "json", "os", "select", "signal", "sys", "resource",
                        "importlib", "pathlib", "ctypes",
                        "numpy", "pymeshlab", "fast_simplification"}  # fmt: skip


def _cut_in_half(path: Path, target: Path) -> Path:
    lines = path.read_text().splitlines()
    target.write_text("\n".join([*lines[: len(lines) // 2], "ENDSEC;", "END-ISO-10303-21;"]))
    return target


def test_step_cut_in_half_is_refused_not_read_in_part(tmp_path):
    # Read as it is, OpenCASCADE returns 1 part of 5,300 faces instead of 2 of 31,448.
    path = _cut_in_half(BOTTLE_STEP, tmp_path / "half.step")
    with pytest.raises(MeshError, match=r"half\.step: the file refers to entity #\d+ .*truncated"):
        load_mesh(path)


def test_whole_steps_have_no_dangling_references():
    steps = sorted(DATA.glob("*.step"))
    assert len(steps) == 2
    for path in steps:
        assert sniff.check_step(path) is None, path


def test_step_reference_check_ignores_names_and_comments(tmp_path):
    path = tmp_path / "names.step"
    path.write_text(
        "ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\n/* see #99 */\n"
        "#1 = PRODUCT('Part #7','it''s #8','',(#2));\n#2 = PRODUCT_CONTEXT('',#1,'m');\n"
        "ENDSEC;\nEND-ISO-10303-21;\n"
    )
    assert sniff.check_step(path) is None
    path.write_text(path.read_text().replace("(#2)", "(#3)"))
    assert "#3," in sniff.check_step(path)


def _zip_3mf(path: Path, model: bytes) -> Path:
    import zipfile

    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED) as archive:
        with zipfile.ZipFile(PANEL["3mf"]) as panel:
            for name in panel.namelist():
                if name != "3D/3dmodel.model":
                    archive.writestr(name, panel.read(name))
        with archive.open("3D/3dmodel.model", "w") as f:
            f.write(model)
    return path


def _import_3mf_readers() -> None:
    import lxml.etree  # noqa: F401
    import networkx  # noqa: F401
    import trimesh  # noqa: F401


def test_3mf_zip_bomb_is_refused_before_it_is_decompressed(tmp_path):
    import tracemalloc

    header = b'<?xml version="1.0"?>\n<model unit="millimeter"><!-- '
    path = _zip_3mf(tmp_path / "bomb.3mf", header + b" " * (300 << 20) + b"--></model>")
    assert path.stat().st_size < 1 << 20  # 300 MB of XML in under 1 MB
    _import_3mf_readers()  # their imports are not what is measured
    tracemalloc.start()
    try:
        with pytest.raises(
            MeshError,
            match=r"bomb\.3mf: its entry '3D/3dmodel\.model' decompresses to 300\.0 MB, more th",
        ):
            load_mesh(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 20 << 20


def test_3mf_entry_that_lies_about_its_size_is_refused_unexpanded(tmp_path):
    """A small declared size with a bomb behind it: zipfile's one-call read() would expand
    it all (220 MB here) before its CRC check fails; the check reads 1 MB at a time."""
    import tracemalloc

    path = _zip_3mf(tmp_path / "liar.3mf", b"<model>" + b" " * (100 << 20) + b"</model>")
    data = bytearray(path.read_bytes())
    central = data.rindex(b"PK\x01\x02")  # the model is the last entry written
    assert data[central + 46 : central + 46 + 16] == b"3D/3dmodel.model"
    struct.pack_into("<I", data, central + 24, 1000)  # its uncompressed size
    path.write_bytes(bytes(data))
    _import_3mf_readers()  # their imports are not what is measured
    tracemalloc.start()
    try:
        with pytest.raises(MeshError, match=r"liar\.3mf: not a readable 3MF file: .*CRC"):
            load_mesh(path)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 20 << 20


def test_file_over_the_size_limit_is_refused_unread(tmp_path, monkeypatch):

    monkeypatch.setattr(meshes, "MAX_FILE_MB", 0.1)
    with pytest.raises(MeshError, match=r"g1000_inner_knob_std\.stl: the file has 1 MB, more than"):
        load_mesh(G1000_STL)


@pytest.mark.parametrize("suffix", [".ply", ".off"])
def test_header_counts_the_file_cannot_hold_are_refused(tmp_path, converted, suffix):
    # Promise a thousand times the vertices: "element vertex N" (PLY), "N faces 0" (OFF).
    count_line = rb"(element vertex )(\d+)" if suffix == ".ply" else rb"(OFF\s+)(\d+)"
    forged, n = re.subn(
        count_line,
        lambda m: m[1] + str(int(m[2]) * 1000).encode(),
        converted[suffix[1:]].read_bytes(),
        count=1,
    )
    assert n == 1
    path = tmp_path / f"forged{suffix}"
    path.write_bytes(forged)
    with pytest.raises(MeshError, match=rf"forged\{suffix}: its header promises \d+ vert"):
        load_mesh(path)


def test_gltf_buffer_that_is_a_named_pipe_is_refused_not_waited_for(tmp_path, converted):
    import json

    folder = tmp_path / "gltf"
    shutil.copytree(converted["gltf"].parent, folder)
    model = folder / "model.gltf"
    tree = json.loads(model.read_text())
    os.mkfifo(folder / "pipe.bin")
    tree["buffers"][0]["uri"] = "pipe.bin"
    model.write_text(json.dumps(tree))
    with pytest.raises(MeshError, match=r"model\.gltf: its buffer 0 refers to 'pipe\.bin', which"):
        load_mesh(model)


def test_gltf_buffer_name_too_long_for_the_file_system_is_an_error(tmp_path, converted):
    # Found by the fuzzer: a damaged data URI became a 2 kB file name (ENAMETOOLONG).
    import json

    model = tmp_path / "model.gltf"
    tree = json.loads(converted["gltf"].read_text())
    tree["buffers"][0]["uri"] = "A" * 2000
    model.write_text(json.dumps(tree))
    with pytest.raises(MeshError, match=r"model\.gltf: "):
        load_mesh(model)


