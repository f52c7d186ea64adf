"""Start :mod:`workbench.io._loader_worker` in a child process and read its answer.

Every native reader that can crash (cascadio for STEP and IGES, pymeshlab) runs through
here. The child may crash, hang, print anything or allocate without end; this side only
ever raises the caller's error (a ``MeshError`` naming the file) or hands the result file
to the caller's reader. Three limits bound a child:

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

import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from typing import TypeVar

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


def _worker_argv(job_file: str) -> list[str]:
    """The command that runs one job; a function so tests can swap in another child."""
    return [sys.executable, str(_WORKER), job_file]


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
            with open(log_file, "wb") as log:
                code, peak = _wait(_worker_argv(job_file), log, timeout_s)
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


def _wait(argv: list[str], log, timeout_s: float) -> tuple[int, int]:
    """Run the child to its end or its timeout; return its exit status and peak memory.

    Raises ``subprocess.TimeoutExpired`` after killing a child that ran out of time.
    """
    deadline = time.monotonic() + timeout_s
    peak = 0
    with subprocess.Popen(
        argv, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT
    ) as child:
        while True:
            peak = max(peak, _peak_bytes(child.pid))
            try:
                return child.wait(timeout=max(0.0, min(_POLL_S, deadline - time.monotonic()))), peak
            except subprocess.TimeoutExpired:
                if time.monotonic() >= deadline:
                    child.kill()
                    child.wait()
                    raise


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
