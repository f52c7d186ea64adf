"""Keep numba's cache of the posture kernels consistent across their source files.

numba caches each compiled kernel keyed by the timestamp of the file it is defined in, not
of the files whose kernels it calls and compiles in: a kernel of ``freedom.py`` that calls
``swivel._inside`` keeps the old ``_inside`` after ``swivel.py`` changes (a pull, an edit),
and gives wrong answers with no error. So the caches of all the kernel modules are dropped
together whenever any of their sources changes: a stamp of their contents sits beside the
cache files, and a mismatch on import deletes the cache files of those modules (they are
compiled again, once, on first use).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

#: The modules of compiled kernels that call each other, and the modules whose constants
#: they compile in (numba freezes a global's value into the kernel) or whose structures
#: they take (``arm.ArmKernel``: the machine code reads its fields by position, and the
#: cache tells one layout from another by the fields' types alone).
KERNEL_MODULES = ("arm_kernels", "adjustment", "swivel", "freedom_search", "freedom",
                  "swivel_steps")
CONSTANT_MODULES = ("arm", "hand_freedom")
_HERE = Path(__file__).resolve().parent
_STAMP = "workbench-kernels.sha256"


def _cache_dirs() -> list[Path]:
    dirs = [_HERE / "__pycache__"]
    if os.environ.get("NUMBA_CACHE_DIR"):
        dirs.append(Path(os.environ["NUMBA_CACHE_DIR"]))
    return dirs


def sources_digest() -> str:
    """SHA-256 of the kernel modules' sources and of those they take constants from."""
    h = hashlib.sha256()
    for name in (*KERNEL_MODULES, *CONSTANT_MODULES):
        path = _HERE / f"{name}.py"
        h.update(name.encode())
        h.update(path.read_bytes() if path.exists() else b"")
    return h.hexdigest()


def drop_stale_caches() -> bool:
    """Delete the kernel modules' numba cache files where their stamp is not the current
    sources'; returns whether anything was dropped. Never raises (a read-only install keeps
    what it has)."""
    digest = sources_digest()
    dropped = False
    for folder in _cache_dirs():
        try:
            stamp = folder / _STAMP
            if stamp.exists() and stamp.read_text().strip() == digest:
                continue
            if folder.is_dir():
                for f in folder.iterdir():
                    if f.suffix in (".nbi", ".nbc") and f.name.split(".", 1)[0] in KERNEL_MODULES:
                        f.unlink(missing_ok=True)
                        dropped = True
            folder.mkdir(parents=True, exist_ok=True)
            stamp.write_text(digest + "\n")
        except OSError:
            continue
    return dropped
