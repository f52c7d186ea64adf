"""Run native loader jobs in throw-away processes: ``python _loader_worker.py job.json``,
or ``python _loader_worker.py --serve`` for the standing worker that forks one per job.

The native readers crash the whole interpreter on broken input: OpenCASCADE (through
cascadio) segfaults on a STEP with one misspelt entity name, pymeshlab segfaults, aborts
or hangs on other formats (``docs/stack.md``), and both can loop or allocate without end
on absurd coordinates. So the workbench never calls them in its own process:
:mod:`workbench.io._loader_runner` starts this script with a wall-clock timeout and turns
its exit status into a ``MeshError``.

This file is run by path, not imported: it needs only the standard library, numpy (for
pymeshlab's arrays) and the one library its job names, never the workbench, so a broken
workbench install cannot be mistaken for a broken mesh file. It limits its own address
space (``RLIMIT_AS``) and CPU time (``RLIMIT_CPU``) before it imports that library, so a
runaway reader fails an allocation instead of exhausting the machine.

Protocol
--------
``job.json`` holds ``op``, ``out`` (the result file), optional ``memory_limit_bytes`` and
``cpu_limit_s``, and the op's own fields:

- ``{"op": "cascadio", "path": ..., "file_type": "step" | "iges"}``: the file
  tessellated by OpenCASCADE, written to ``out`` as GLB bytes;
- ``{"op": "load", "path": ...}``: the meshes pymeshlab reads from the file;
- ``{"op": "decimate", "in": ..., "target_faces": ...}``: the mesh in the ``.npz`` file
  ``in`` reduced by pymeshlab's quadric edge collapse;
- ``{"op": "simplify", "in": ..., "target_faces": ..., "aggression": ...}``: the same by
  fast-simplification (faster; it may stop above the target).

The standing worker
-------------------
Starting an interpreter and importing numpy and the library costs 0.3-0.5 s a job, as
much as reading a STEP part. So the runner keeps one *standing worker* (``--serve``):
it imports the libraries once, without running any of them, and forks a fresh child
per job, which sets its limits, runs the job as above and exits. A child that crashes
or is killed takes nothing with it; the standing worker itself never reads a file. Its
protocol is a line per message on its stdin and stdout:

- in: ``["<job.json path>", "<output file path>"]`` (JSON), one line per job;
- out: ``started <pid>`` for each job in the order received (or ``failed <why>`` when
  no child could be forked), and ``exit <pid> <code>`` when that child ends, ``code``
  as :mod:`subprocess` gives it (negative: the signal that ended it).

It exits, killing its running children, when its stdin closes (the application ended).

Mesh results are an ``.npz`` with ``vertices_<i>``, ``faces_<i>`` and ``labels``.
On success the worker exits 0. A problem the library reports is written as JSON
``{"message": ...}`` to ``out + ".error.json"`` with exit status
:data:`EXIT_LOADER_ERROR`; a missing or crippled library exits :data:`EXIT_NO_BACKEND`;
a failed allocation (Python's ``MemoryError``, or a shared library that cannot be mapped
under the limit) exits :data:`EXIT_OUT_OF_MEMORY`. The library's own chatter (OpenCASCADE
prints its parse statistics to stdout) goes to the runner, which captures it.
"""

from __future__ import annotations

import json
import os
import select
import signal
import sys

EXIT_LOADER_ERROR = 3
EXIT_NO_BACKEND = 4
EXIT_OUT_OF_MEMORY = 5

_DECIMATE = "meshing_decimation_quadric_edge_collapse"

#: What the C library says when mmap or malloc fails under RLIMIT_AS.
_ALLOCATION_FAILURES = ("failed to map segment", "cannot allocate memory", "bad_alloc")


class _NoBackend(Exception):
    """The job's library is missing or lacks what the job needs."""


def _fail(out: str, message: str, code: int) -> None:
    with open(out + ".error.json", "w", encoding="utf-8") as f:
        json.dump({"message": message}, f)
    sys.exit(code)


def _address_space_bytes() -> int | None:
    """This process's address space now (``VmSize``), or None where /proc cannot say."""
    try:
        with open("/proc/self/status", "rb") as f:
            for line in f:
                if line.startswith(b"VmSize:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _limit_resources(job: dict) -> None:
    """Cap this process's address space and CPU time as the job says, before any import."""
    try:
        import resource
    except ImportError:  # not on this platform (Windows): the wall-clock timeout remains
        return
    for name, key in (("RLIMIT_AS", "memory_limit_bytes"), ("RLIMIT_CPU", "cpu_limit_s")):
        value = job.get(key)
        if value is not None and hasattr(resource, name):
            limit = getattr(resource, name)
            _, hard = resource.getrlimit(limit)
            value = int(value)
            if hard != resource.RLIM_INFINITY:
                value = min(value, hard)
            resource.setrlimit(limit, (value, hard))


def _cascadio_core():
    """cascadio's compiled module, without the package's ``__init__``.

    ``import cascadio`` imports trimesh and scipy for its trimesh extension (about 2 s
    of a child's start); the reader itself is only ``cascadio._core``.
    """
    import importlib.util
    import pathlib

    spec = importlib.util.find_spec("cascadio")
    if spec is None or not spec.submodule_search_locations:
        raise _NoBackend("cascadio is not installed; pip install cascadio")
    folder = pathlib.Path(next(iter(spec.submodule_search_locations)))
    compiled = sorted(folder.glob("_core*.so")) + sorted(folder.glob("_core*.pyd"))
    if not compiled:
        raise _NoBackend(f"cascadio has no compiled _core module in {folder}")
    core_spec = importlib.util.spec_from_file_location("cascadio._core", compiled[0])
    core = importlib.util.module_from_spec(core_spec)
    core_spec.loader.exec_module(core)
    return core


def _cascadio(job: dict) -> None:
    core = _cascadio_core()
    file_type = core.FileType.IGES if job["file_type"] == "iges" else core.FileType.STEP
    with open(job["path"], "rb") as f:
        data = f.read()
    # cascadio.load's defaults, spelt out because its wrapper is bypassed.
    glb = core.to_glb_bytes(
        data=data,
        file_type=file_type,
        tol_linear=0.01,
        tol_angular=0.5,
        tol_relative=False,
        merge_primitives=True,
        use_parallel=True,
        include_brep=False,
        brep_types=set(),
        include_materials=False,
    )
    if not glb:
        raise ValueError(
            "cascadio returned nothing; the file is corrupt, truncated or holds no shapes"
        )
    with open(job["out"], "wb") as f:
        f.write(glb)


def _pymeshlab_set():
    try:
        import pymeshlab
    except ImportError as exc:
        raise _NoBackend(f"pymeshlab is not installed ({exc}); pip install pymeshlab") from exc
    return pymeshlab.MeshSet()


def _save(out: str, meshes: list[tuple[str, object, object]]) -> None:
    import numpy as np

    arrays = {"labels": np.array([label for label, _, _ in meshes], dtype=str)}
    for i, (_, vertices, faces) in enumerate(meshes):
        arrays[f"vertices_{i}"] = np.asarray(vertices, dtype=np.float64)
        arrays[f"faces_{i}"] = np.asarray(faces, dtype=np.int64)
    with open(out, "wb") as f:  # a file object: np.savez would append ".npz" to a name
        np.savez(f, **arrays)


def _load(job: dict) -> None:
    ms = _pymeshlab_set()
    ms.load_new_mesh(job["path"])
    meshes = [
        (ms.mesh(i).label(), ms.mesh(i).vertex_matrix(), ms.mesh(i).face_matrix())
        for i in range(ms.mesh_number())
    ]
    _save(job["out"], meshes)


def _decimate(job: dict) -> None:
    import numpy as np

    ms = _pymeshlab_set()
    import pymeshlab

    if not hasattr(ms, _DECIMATE):
        raise _NoBackend(
            f"this pymeshlab has no {_DECIMATE} filter: its plugins did not load "
            "(on Debian/Ubuntu install libopengl0)"
        )
    data = np.load(job["in"])
    ms.add_mesh(pymeshlab.Mesh(vertex_matrix=data["vertices"], face_matrix=data["faces"]))
    target = int(job["target_faces"])
    # Keep open outlines first; if that blocks the reduction (scans, sheet parts), let the
    # boundary go too, because the caller's contract is "at most target_faces".
    for preserve_boundary in (True, False):
        getattr(ms, _DECIMATE)(
            targetfacenum=target,
            preserveboundary=preserve_boundary,
            preservenormal=True,
            preservetopology=False,
            optimalplacement=True,
            # Planar quadrics keep flat CAD faces from folding (docs/stack.md).
            planarquadric=True,
            autoclean=True,
        )
        if ms.current_mesh().face_number() <= target:
            break
    m = ms.current_mesh()
    _save(job["out"], [(m.label(), m.vertex_matrix(), m.face_matrix())])


def _simplify(job: dict) -> None:
    """fast-simplification's quadric edge collapse (it may stop above the target)."""
    import numpy as np

    try:
        import fast_simplification
    except ImportError as exc:
        raise _NoBackend(
            f"fast-simplification is not installed ({exc}); pip install fast-simplification"
        ) from exc
    with np.load(job["in"], allow_pickle=False) as data:
        vertices, faces = data["vertices"], data["faces"]
    vertices, faces = fast_simplification.simplify(
        vertices, faces, target_count=int(job["target_faces"]), agg=float(job["aggression"])
    )
    _save(job["out"], [("simplified", vertices, faces)])


_OPS = {"cascadio": _cascadio, "load": _load, "decimate": _decimate, "simplify": _simplify}


def run(job_file: str) -> None:
    """Run the job in ``job_file`` in this process, which it may end (``sys.exit``)."""
    with open(job_file, encoding="utf-8") as f:
        job = json.load(f)
    out = job["out"]
    limit = job.get("memory_limit_bytes")
    in_use = _address_space_bytes()
    if limit is not None and in_use is not None and in_use >= int(limit):
        # Forked from the standing worker, the libraries are mapped already: a limit below
        # them would fail the first allocation at random, often as a segfault.
        _fail(out, f"the reader's libraries alone take {in_use >> 20} MB of address space, "
                   "more than the limit", EXIT_OUT_OF_MEMORY)
    _limit_resources(job)
    try:
        _OPS[job["op"]](job)
    except MemoryError:
        _fail(out, "an allocation failed", EXIT_OUT_OF_MEMORY)
    except _NoBackend as exc:
        _fail(out, str(exc), EXIT_NO_BACKEND)
    except Exception as exc:  # PyMeshLabException, RuntimeError, OSError and friends
        message = " ".join(str(exc).split())
        if any(marker in message.lower() for marker in _ALLOCATION_FAILURES):
            _fail(out, message, EXIT_OUT_OF_MEMORY)
        if isinstance(exc, ImportError):
            _fail(out, f"the library is installed but broken: {message}", EXIT_NO_BACKEND)
        _fail(out, message or type(exc).__name__, EXIT_LOADER_ERROR)


# --------------------------------------------------------------------------------------
# The standing worker


def _preload() -> None:
    """Import what the jobs use, so each forked child starts with it loaded.

    Only imports: a library that starts threads or reads files must not run here, since a
    forked child has none of its parent's threads. A library that cannot be imported is
    left for the job to report, with its own message.
    """
    import importlib

    loaders = [lambda: importlib.import_module("numpy"), _cascadio_core]
    loaders += [lambda name=name: importlib.import_module(name)
                for name in ("pymeshlab", "fast_simplification")]  # fmt: skip
    for load in loaders:
        try:
            load()
        except Exception:  # the job that needs it says what is wrong
            pass


def _child(job_file: str, output_file: str, inherited: list[int]) -> None:
    """The forked child: output to ``output_file``, the job run, then exit, never return."""
    code = 1
    try:
        log = os.open(output_file, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
        null = os.open(os.devnull, os.O_RDONLY)
        os.dup2(null, 0)  # over the worker's request pipe
        os.dup2(log, 1)  # over its answer pipe
        os.dup2(log, 2)
        for fd in {log, null, *inherited} - {0, 1, 2}:
            os.close(fd)
        run(job_file)
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:  # a child must end here, whatever happened
        code = 1
    finally:
        _flush_c_output()
        os._exit(code)


def _flush_c_output() -> None:
    """Flush C stdio: ``os._exit`` does not, and OpenCASCADE reports damage on stdout."""
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except Exception:  # nothing more to save
        pass


def serve() -> None:
    """The standing worker's loop (see the module's docstring for the protocol)."""
    _preload()
    requests, answers = sys.stdin.fileno(), sys.stdout.fileno()
    watch = hasattr(os, "pidfd_open")
    running: dict[int, int] = {}  # pid -> its pidfd (or -1 where there are none)
    pending = b""

    def pidfds(running: dict[int, int]) -> list[int]:
        return [fd for fd in running.values() if fd >= 0]

    def say(line: str) -> None:
        os.write(answers, (line + "\n").encode())

    def reap(pid: int) -> None:
        fd = running.pop(pid)
        if fd >= 0:
            os.close(fd)
        _, status = os.waitpid(pid, 0)
        say(f"exit {pid} {os.waitstatus_to_exitcode(status)}")

    while True:
        fds = [requests, *pidfds(running)]
        timeout = 0.01 if running and not watch else None
        ready, _, _ = select.select(fds, [], [], timeout)
        if not watch:  # no pidfds on this platform: look at each child
            for pid in list(running):
                done, status = os.waitpid(pid, os.WNOHANG)
                if done:
                    running.pop(pid)
                    say(f"exit {pid} {os.waitstatus_to_exitcode(status)}")
        for pid, fd in list(running.items()):
            if fd in ready:
                reap(pid)
        if requests not in ready:
            continue
        data = os.read(requests, 65536)
        if not data:
            break
        pending += data
        *lines, pending = pending.split(b"\n")
        for line in lines:
            job_file, output_file = json.loads(line)
            try:
                pid = os.fork()
            except OSError as exc:
                say(f"failed {exc}")
                continue
            if pid == 0:
                _child(job_file, output_file, [requests, answers, *pidfds(running)])
            running[pid] = os.pidfd_open(pid) if watch else -1
            say(f"started {pid}")
    for pid in running:
        os.kill(pid, signal.SIGKILL)


def main(argv: list[str]) -> None:
    if argv[1:] == ["--serve"]:
        serve()
    else:
        run(argv[1])


if __name__ == "__main__":
    main(sys.argv)
