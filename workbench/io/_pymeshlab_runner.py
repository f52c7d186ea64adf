"""pymeshlab jobs (loading a file, decimating a mesh) in a child process.

A thin layer over :mod:`workbench.io._loader_runner`, which runs every native reader:
it checks that pymeshlab is installed before a child is started, hands the arrays over
through ``.npz`` files and adds the hint pymeshlab's most confusing failure needs.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable

import numpy as np

from workbench.io import _loader_runner

#: Default address-space limit of a pymeshlab child (bytes). Its import maps 0.35 GB;
#: reading a 1.3M-face STL peaked at 1.0 GB, decimating it to 100k faces at 0.9 GB.
MEMORY_LIMIT_BYTES = 4 * 2**30


def _read_meshes(out: str, output: str) -> list[tuple[str, np.ndarray, np.ndarray]]:
    with np.load(out, allow_pickle=False) as data:
        labels = [str(s) for s in data["labels"]]
        return [
            (label, data[f"vertices_{i}"], data[f"faces_{i}"]) for i, label in enumerate(labels)
        ]


def run_job(
    job: dict,
    *,
    timeout_s: float,
    what: str,
    error: Callable[[str], Exception],
    inputs: dict[str, np.ndarray] | None = None,
    memory_limit_bytes: int = MEMORY_LIMIT_BYTES,
) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """Run one pymeshlab job and return its meshes as ``(label, vertices, faces)``.

    Parameters
    ----------
    job : dict
        ``{"op": "load", "path": ...}`` or ``{"op": "decimate", "target_faces": ...}``.
    timeout_s : float
        Wall-clock limit for the child, in seconds.
    what : str
        Names the job in messages, e.g. ``"pymeshlab loader"``.
    error : callable
        Builds the exception to raise from a problem description; the caller's closure
        prefixes the file or part name, so every message says what it was about.
    inputs : dict of str to ndarray, optional
        Arrays handed to the child through an ``.npz`` file.
    memory_limit_bytes : int
        Address-space limit for the child.

    Returns
    -------
    list of (str, (n, 3) float64, (m, 3) int64)
    """
    if importlib.util.find_spec("pymeshlab") is None:
        raise error("pymeshlab is not installed, which this format needs: pip install pymeshlab")

    def explained(problem: str) -> Exception:
        if "Unknown format for load" in problem:
            problem += (
                " (pymeshlab loses some loaders when libopengl0 is missing; "
                "on Debian/Ubuntu apt-get install libopengl0)"
            )
        elif "Unable to open file" in problem:
            problem += " (pymeshlab says so of a file it cannot parse: it is probably damaged)"
        return error(problem)

    return _loader_runner.run_job(
        job,
        _read_meshes,
        timeout_s=timeout_s,
        memory_limit_bytes=memory_limit_bytes,
        what=what,
        error=explained,
        write_inputs=None if inputs is None else (lambda path: np.savez(path, **inputs)),
    )
