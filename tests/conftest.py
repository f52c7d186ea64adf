"""What every test shares: the store of meshes read before (``workbench.io.mesh_store``)
in a folder of this run's own, so that no test takes a reading an earlier run or the user
left there, and the commands the tests run in subprocesses use the same one."""

from __future__ import annotations

import pytest

from workbench.io.mesh_store import CACHE_ENV


@pytest.fixture(autouse=True, scope="session")
def _mesh_store_of_this_run(tmp_path_factory):
    patch = pytest.MonkeyPatch()
    patch.setenv(CACHE_ENV, str(tmp_path_factory.mktemp("mesh-store")))
    yield
    patch.undo()
