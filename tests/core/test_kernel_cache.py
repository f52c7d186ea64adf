"""The compiled kernels' cache is dropped as one (``core._kernel_cache``): numba keys a
cached kernel by its own file's time stamp, so a kernel that calls another module's
kept the old callee after that module changed, and answered wrong without an error."""

from __future__ import annotations

import re
from pathlib import Path

from workbench.core import _kernel_cache

CORE = Path(_kernel_cache.__file__).resolve().parent


def test_every_module_whose_kernels_numba_caches_is_dropped_with_the_others():
    cached = {p.stem for p in CORE.glob("*.py")
              if re.search(r"njit\([^)]*cache=", p.read_text(encoding="utf-8"))}
    assert {"swivel", "freedom", "swivel_steps"} <= cached  # the scan sees them
    outside = cached - set(_kernel_cache.KERNEL_MODULES)
    assert not outside, f"cached kernels outside KERNEL_MODULES: {sorted(outside)}"
