"""Fixtures of the io tests: for the layout-file tests (``test_layout_file.py``,
``test_layout_file_save.py``, ``test_layout_file_versions.py``) the rich layout of
``layout_fixture`` over its meshes in ``tmp_path``, and that layout saved; for the mesh tests
(``test_meshes.py``, ``test_mesh_hostile.py``) a shipped knob in every format."""

from __future__ import annotations

import pytest
from layout_fixture import listing, rich_layout, write_meshes

from workbench.io.layout_file import save_layout


@pytest.fixture
def meshes(tmp_path):
    return write_meshes(tmp_path / "assets")


@pytest.fixture
def layout(meshes):
    return rich_layout(meshes)


@pytest.fixture
def saved(tmp_path, layout):
    path = tmp_path / "bench.json"
    save_layout(layout, path)
    return path, path.read_bytes(), listing(tmp_path)


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    """The Heathkit knob in every format the workbench reads, plus the panel as glTF/OBJ
    (``test_meshes.convert_formats``), once a test module."""
    from test_meshes import convert_formats

    return convert_formats(tmp_path_factory.mktemp("converted"))
