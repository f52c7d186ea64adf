"""Start :mod:`workbench.io._loader_worker` in a child process and read its answer.

Every native reader that can crash (cascadio for STEP and IGES, pymeshlab) runs through
here. The child may crash, hang, print anything or allocate without end; this side only
ever raises the caller's error (a ``MeshError`` naming the file) or hands the result file
to the caller's reader. On Linux the child is forked by the *standing worker*
(``_loader_worker.py --serve``, started at the first job and ended with this process),
which has imported numpy and the readers once: that saves the 0.3-0.5 s an interpreter
and its imports cost each job. Elsewhere, or if the standing worker was killed, a job
runs in a process of its own, as the worker's protocol is the same. Three limits bound a
child:

- a wall-clock timeout enforced with :func:`subprocess.run`, which kills the child when
  it expires, so a hung reader costs at most ``timeout_s`` and never the application;
- an address-space limit (``RLIMIT_AS``) the worker sets on itself before it imports the
  library, so a runaway reader fails an allocation instead of exhausting the machine;
- a CPU-time limit (``RLIMIT_CPU``) a few times the timeout, which ends a child whose
  parent died before it could stop it.

A native library often does not survive a failed allocation: OpenCASCADE segfaults when
its memory runs out under the limit rather than raising. So while it waits, this side
reads the child's address-space high-water mark (``VmPeak`` in ``/proc``) every
:data:`_POLL_S`; a child that dies of a signal after reaching
:data:`_NEAR_LIMIT` of its limit is reported as out of memory, not as a crash.

The child's stdout and stderr go to a file in the job's temporary folder (OpenCASCADE
prints its parse statistics to stdout): never to the application's own output.
"""

from __future__ import annotations

import atexit
import contextlib
import json
import math
import os
import pathlib
import queue
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from typing import Protocol, TypeVar

from workbench.io import _loader_worker as _protocol

_WORKER = pathlib.Path(__file__).with_name("_loader_worker.py")

#: How many characters of the child's output go into an error message.
_OUTPUT_TAIL = 400
#: How much of the end of the child's output is searched for an allocation failure.
_OUTPUT_SEARCHED = 8192
#: What a native library prints when an allocation fails under the limit (lower case).
_OUT_OF_MEMORY_MARKERS = (
    "bad_alloc",
    "memoryerror",
    "cannot allocate memory",
    "out of memory",
    "outofmemory",
    "failed to map segment",
)
#: CPU seconds a child may use per second of its timeout: parallel meshing keeps
#: several cores busy, so the CPU limit only ever catches an orphaned child.
_CPU_SECONDS_PER_TIMEOUT_SECOND = 4
#: How often the child's memory is read while waiting for it (s).
_POLL_S = 0.05
#: Share of its limit a crashed child must have reached to count as out of memory: a
#: runaway reader grows for seconds, so its last reading is close to the limit, while
#: the bundled files peak at 15 % of the default one (0.6 of 4 GB).
_NEAR_LIMIT = 0.8

T = TypeVar("T")


def _standard_argv(job_file: str) -> list[str]:
    return [sys.executable, str(_WORKER), job_file]


def _worker_argv(job_file: str) -> list[str]:
    """The command that runs one job; a function so tests can swap in another child."""
    return _standard_argv(job_file)


def describe_memory(limit_bytes: int) -> str:
    """A memory limit as a person reads it: ``"512 MB"``, ``"4 GB"``."""
    mb = limit_bytes / 2**20
    return f"{mb / 1024:g} GB" if mb >= 1024 else f"{mb:g} MB"


def _signal_name(code: int) -> str:
    try:
        return signal.Signals(-code).name
    except ValueError:
        return f"signal {-code}"


def run_job(
    job: dict,
    read: Callable[[str, str], T],
    *,
    timeout_s: float,
    memory_limit_bytes: int,
    what: str,
    error: Callable[[str], Exception],
    write_inputs: Callable[[str], None] | None = None,
) -> T:
    """Run one worker job and return what ``read`` makes of its result file.

    Parameters
    ----------
    job : dict
        The op and its fields (see :mod:`workbench.io._loader_worker`); ``out``, the
        limits and, with ``write_inputs``, ``in`` are filled in here.
    read : callable
        Turns the result file's path and the end of the child's output (its last
        8 KB, for the messages a library prints while it succeeds) into the return
        value; called while the file still exists.
    timeout_s : float
        Wall-clock limit for the child, in seconds.
    memory_limit_bytes : int
        Address-space limit for the child (it includes the library's own code and the
        threads' stacks, so allow a few hundred MB beyond the data).
    what : str
        Names the job in messages, e.g. ``"pymeshlab 3DS loader"``.
    error : callable
        Builds the exception to raise from a problem description; the caller's closure
        prefixes the file or part name, so every message says what it was about.
    write_inputs : callable, optional
        Writes the job's input file at the path it is given (``job["in"]``).
    """
    with tempfile.TemporaryDirectory(prefix="workbench-loader-") as tmp:
        out = os.path.join(tmp, "out")
        job = {
            **job,
            "out": out,
            "memory_limit_bytes": int(memory_limit_bytes),
            "cpu_limit_s": max(10, math.ceil(timeout_s * _CPU_SECONDS_PER_TIMEOUT_SECOND)),
        }
        if write_inputs is not None:
            job["in"] = os.path.join(tmp, "in.npz")
            write_inputs(job["in"])
        job_file = os.path.join(tmp, "job.json")
        with open(job_file, "w", encoding="utf-8") as f:
            json.dump(job, f)
        log_file = os.path.join(tmp, "output.txt")
        try:
            code, peak = _wait(job_file, log_file, timeout_s)
        except subprocess.TimeoutExpired:
            raise error(
                f"the {what} did not finish within {timeout_s:g} s and was stopped; the "
                "file may be corrupt or very large (raise timeout_s to wait longer)"
            ) from None
        except OSError as exc:
            raise error(f"could not start the {what} process: {exc}") from exc
        if code == 0 and os.path.exists(out):
            try:
                return read(out, _output_tail(log_file))
            except (OSError, ValueError, KeyError) as exc:
                raise error(f"the {what}'s result could not be read: {exc}") from exc
        near_limit = peak >= _NEAR_LIMIT * memory_limit_bytes
        problem = _problem(code, out, _output_tail(log_file), what, memory_limit_bytes, near_limit)
        raise error(problem)


def _peak_bytes(pid: int) -> int:
    """The child's address-space high-water mark so far, or 0 where /proc cannot say."""
    try:
        with open(f"/proc/{pid}/status", "rb") as f:
            for line in f:
                if line.startswith(b"VmPeak:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return 0


def _wait(job_file: str, log_file: str, timeout_s: float) -> tuple[int, int]:
    """Run the job's child to its end or its timeout; return its exit status and peak memory.

    Raises ``subprocess.TimeoutExpired`` after killing a child that ran out of time.
    """
    deadline = time.monotonic() + timeout_s
    peak = 0
    child = _start(job_file, log_file)
    try:
        while True:
            peak = max(peak, _peak_bytes(child.pid))
            code = child.wait(max(0.0, min(_POLL_S, deadline - time.monotonic())))
            if code is not None:
                return code, peak
            if time.monotonic() >= deadline:
                child.kill()
                child.wait(None)
                raise subprocess.TimeoutExpired(job_file, timeout_s)
    finally:
        child.close()


def _start(job_file: str, log_file: str) -> _Child:
    """The job's child: forked by the standing worker for the worker's own jobs, or a
    process of its own for a child a test swapped in."""
    argv = _worker_argv(job_file)
    if argv == _standard_argv(job_file) and (standing := _standing_worker()) is not None:
        try:
            return standing.start(job_file, log_file)
        except _WorkerLost:
            pass  # it died (or was killed): this job runs in a process of its own
    return _Process(argv, log_file)


class _Child(Protocol):
    pid: int

    def wait(self, timeout: float | None) -> int | None:
        """The exit status (negative: the signal), or None if still running after ``timeout``."""

    def kill(self) -> None: ...

    def close(self) -> None: ...


class _Process:
    """A child started as a process of its own."""

    def __init__(self, argv: list[str], log_file: str) -> None:
        with open(log_file, "wb") as log:
            self._popen = subprocess.Popen(
                argv, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT
            )
        self.pid = self._popen.pid

    def wait(self, timeout: float | None) -> int | None:
        try:
            return self._popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def kill(self) -> None:
        self._popen.kill()

    def close(self) -> None:
        if self._popen.poll() is None:
            self._popen.kill()
        self._popen.wait()


class _WorkerLost(Exception):
    """The standing worker ended, so it cannot start or report a child."""


class _Forked:
    """A child the standing worker forked; the worker reports its exit status."""

    def __init__(self, worker: _StandingWorker, pid: int) -> None:
        self._worker = worker
        self.pid = pid
        self._code: int | None = None

    def wait(self, timeout: float | None) -> int | None:
        if self._code is None:
            self._code = self._worker.exit_code(self.pid, timeout)
        return self._code

    def kill(self) -> None:
        if self._code is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGKILL)

    def close(self) -> None:
        if self.wait(0) is None:
            self.kill()
            self.wait(None)


class _StandingWorker:
    """``_loader_worker.py --serve``: the libraries imported once, a child forked per job.

    Thread-safe: jobs from several threads share it. It ends when this process does (its
    stdin closes), and kills any child still running then.
    """

    def __init__(self) -> None:
        self._process = subprocess.Popen(
            [*_standard_argv("--serve")],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            start_new_session=True,  # Ctrl+C in a terminal stops the job, not the worker
        )
        self._owner = os.getpid()
        self._lock = threading.Lock()
        self._changed = threading.Condition()
        self._started: queue.SimpleQueue[int | str | None] = queue.SimpleQueue()
        self._exits: dict[int, int] = {}
        self._alive = True
        threading.Thread(target=self._read, name="loader-worker", daemon=True).start()

    @property
    def usable(self) -> bool:
        return self._alive and self._owner == os.getpid() and self._process.poll() is None

    def start(self, job_file: str, log_file: str) -> _Forked:
        with self._lock:
            if not self._alive:
                raise _WorkerLost
            try:
                self._process.stdin.write((json.dumps([job_file, log_file]) + "\n").encode())
                self._process.stdin.flush()
            except OSError:
                raise _WorkerLost from None
            started = self._started.get()
        if started is None:
            raise _WorkerLost
        if isinstance(started, str):
            raise OSError(started)
        return _Forked(self, started)

    def exit_code(self, pid: int, timeout: float | None) -> int | None:
        with self._changed:
            self._changed.wait_for(lambda: pid in self._exits or not self._alive, timeout)
            if pid in self._exits:
                return self._exits.pop(pid)
            if not self._alive:  # its children died with it (or run on, CPU-limited)
                with contextlib.suppress(ProcessLookupError):
                    os.kill(pid, signal.SIGKILL)
                return -signal.SIGKILL
            return None

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self._process.stdin.close()
        try:
            self._process.wait(timeout=2)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.wait()

    def _read(self) -> None:
        for line in self._process.stdout:
            kind, _, rest = line.decode().strip().partition(" ")
            if kind == "started":
                self._started.put(int(rest))
            elif kind == "failed":
                self._started.put(f"could not fork a loader: {rest}")
            elif kind == "exit":
                pid, code = rest.split()
                with self._changed:
                    self._exits[int(pid)] = int(code)
                    self._changed.notify_all()
        with self._changed:
            self._alive = False
            self._changed.notify_all()
        self._started.put(None)


_standing: _StandingWorker | None = None
_standing_lock = threading.Lock()


def _standing_worker() -> _StandingWorker | None:
    """The process's standing worker, started at its first job; None off Linux (fork
    beside other platforms' system libraries is not safe), or where it cannot start."""
    global _standing
    if not sys.platform.startswith("linux"):
        return None
    with _standing_lock:
        if _standing is None or not _standing.usable:
            try:
                _standing = _StandingWorker()
            except OSError:
                return None
            atexit.register(_standing.close)
        return _standing


def _output_tail(log_file: str) -> str:
    with open(log_file, "rb") as f:
        f.seek(max(0, os.path.getsize(log_file) - _OUTPUT_SEARCHED))
        return f.read().decode("utf-8", "replace").strip()


def _problem(
    code: int, out: str, output: str, what: str, memory_limit_bytes: int, near_limit: bool
) -> str:
    """Say why the child failed, from its exit status, its error file, its output and
    whether it died of a signal with its memory near the limit."""
    reported = None
    if os.path.exists(out + ".error.json"):
        with open(out + ".error.json", encoding="utf-8") as f:
            reported = json.load(f)["message"]
    out_of_memory = (
        code == _protocol.EXIT_OUT_OF_MEMORY
        or (code < 0 and near_limit)
        or (code != 0 and any(marker in output.lower() for marker in _OUT_OF_MEMORY_MARKERS))
    )
    if out_of_memory:
        return (
            f"the {what} ran out of its {describe_memory(memory_limit_bytes)} memory limit "
            "and was stopped; the file may be corrupt or very large (raise memory_limit_mb "
            "to allow more)"
        )
    if code == -getattr(signal, "SIGXCPU", 0):
        return (
            f"the {what} used up its CPU time limit and was stopped; the file may be corrupt "
            "or very large (raise timeout_s to wait longer)"
        )
    if reported is not None and code in (_protocol.EXIT_LOADER_ERROR, _protocol.EXIT_NO_BACKEND):
        return f"the {what} reported: {reported}"
    if code < 0:
        return (
            f"the {what} crashed ({_signal_name(code)}) reading it; the file is probably "
            "corrupt or a variant it cannot read"
        )
    tail = output[-_OUTPUT_TAIL:]
    return f"the {what} failed with exit status {code}: {tail or 'no message'}"
