"""The standing loader worker: one process imports the native readers once and forks a
child per job (``workbench.io._loader_runner``). A crashed, hung or killed child, or a
killed worker, never costs more than that one job, and jobs from several threads each get
their own answer."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from workbench.io import _loader_runner, _mesh_backends
from workbench.io.meshes import MeshError, load_mesh

DATA = Path(__file__).resolve().parents[1] / "data" / "meshes"
BOTTLE_STEP = DATA / "bottle_with_cap.step"  # 2 parts
PANEL_STEP = DATA / "operation_panel.step"

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="the standing worker forks: Linux only"
)


def _faces(path: Path) -> list[int]:
    return [len(part.faces) for part in load_mesh(path).parts]


def _standing_pid() -> int:
    worker = _loader_runner._standing_worker()
    assert worker is not None and worker.usable
    return worker._process.pid


def _running(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, ended but not yet reaped, does not)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as f:
            return f.read().rpartition(")")[2].split()[0] != "Z"
    except FileNotFoundError:
        return False


def _crashing_step(tmp_path: Path) -> Path:
    # One changed letter: OpenCASCADE segfaults on the unknown entity type.
    path = tmp_path / "vec7or.step"
    path.write_bytes(BOTTLE_STEP.read_bytes().replace(b"#716 = VECTOR(", b"#716 = VEC7OR(", 1))
    return path


def test_a_crashed_reader_costs_its_job_and_leaves_the_worker_serving(tmp_path, monkeypatch):
    before = _faces(BOTTLE_STEP)
    worker = _standing_pid()
    monkeypatch.setattr(_mesh_backends, "_step_vocabulary", lambda: None)  # let it crash
    with pytest.raises(MeshError, match=r"vec7or\.step: the OpenCASCADE STEP reader crashed"):
        load_mesh(_crashing_step(tmp_path))
    assert _standing_pid() == worker
    assert _faces(BOTTLE_STEP) == before


def test_a_killed_worker_is_replaced_at_the_next_job():
    before = _faces(BOTTLE_STEP)
    worker = _loader_runner._standing_worker()
    os.kill(worker._process.pid, signal.SIGKILL)
    worker._process.wait(timeout=30)
    assert _faces(BOTTLE_STEP) == before
    assert _standing_pid() != worker._process.pid


def test_the_output_of_a_forked_reader_reaches_its_job(tmp_path):
    # OpenCASCADE reports a dropped entity only on its stdout; the forked child's output
    # must reach the runner (it is read to refuse the file) and nothing else.
    path = tmp_path / "syntax.step"
    path.write_bytes(
        BOTTLE_STEP.read_bytes().replace(
            b"#717 = DIRECTION('',(1.,0.));", b"#717 = DIRECTION('',(1.,0.);", 1
        )
    )
    with pytest.raises(MeshError, match=r"syntax\.step: OpenCASCADE found it damaged"):
        load_mesh(path)


def test_jobs_from_several_threads_each_get_their_own_answer(tmp_path, monkeypatch):
    expected = {BOTTLE_STEP: _faces(BOTTLE_STEP), PANEL_STEP: _faces(PANEL_STEP)}
    monkeypatch.setattr(_mesh_backends, "_step_vocabulary", lambda: None)
    crashing = _crashing_step(tmp_path)

    def outcome(path: Path):
        try:
            return _faces(path)
        except MeshError as exc:
            return str(exc)

    paths = [BOTTLE_STEP, PANEL_STEP, crashing] * 3
    with ThreadPoolExecutor(max_workers=3) as pool:
        outcomes = list(pool.map(outcome, paths))
    for path, got in zip(paths, outcomes, strict=True):
        if path == crashing:
            assert "crashed" in got, got
        else:
            assert got == expected[path]


def test_the_worker_ends_with_the_application():
    code = (
        "from workbench.io import _loader_runner\n"
        "from workbench.io.meshes import load_mesh\n"
        f"load_mesh({str(BOTTLE_STEP)!r})\n"
        "print(_loader_runner._standing_worker()._process.pid)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    pid = int(out.stdout.split()[-1])
    # It exits as soon as its stdin closes; the bound only keeps a failure from hanging.
    for _ in range(600):
        if not _running(pid):
            return
        time.sleep(0.05)
    pytest.fail(f"the standing worker {pid} outlived its application")
