"""The store of meshes read before (``workbench.io.mesh_store``): a file read again comes
back as its reader made it, without the reader; anything that could change the reading
reads the file anew; a damaged store never makes a reading fail."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from workbench.io import mesh_store, meshes
from workbench.io.mesh_formats import SUPPORTED_SUFFIXES


def _two_blocks(path, shift=0.0):
    """An STL in millimetres of two separate blocks (a 40 mm and a 20 mm cube)."""
    a = trimesh.creation.box((40.0, 40.0, 40.0))
    b = trimesh.creation.box((20.0, 20.0, 20.0))
    b.apply_translation((100.0 + shift, 0.0, 0.0))
    trimesh.util.concatenate([a, b]).export(path)
    return path


@pytest.fixture
def store(tmp_path, monkeypatch):
    folder = tmp_path / "store"
    monkeypatch.setenv(mesh_store.CACHE_ENV, str(folder))
    return folder


@pytest.fixture
def reads(monkeypatch):
    """How many times the STL reader ran."""
    key = SUPPORTED_SUFFIXES[".stl"]
    reader = meshes._LOADERS[key]
    count = [0]

    def counted(*args):
        count[0] += 1
        return reader(*args)

    monkeypatch.setitem(meshes._LOADERS, key, counted)
    return count


def _same(a, b):
    assert a.units == b.units
    assert [p.name for p in a.parts] == [p.name for p in b.parts]
    for p, q in zip(a.parts, b.parts, strict=True):
        np.testing.assert_array_equal(p.vertices, q.vertices)
        np.testing.assert_array_equal(p.faces, q.faces)


def test_a_file_read_again_comes_back_as_it_was_read_without_its_reader(
        tmp_path, store, reads):
    path = _two_blocks(tmp_path / "blocks.stl")
    first = meshes.load_mesh(path, split="components")
    assert reads[0] == 1 and len(list(store.glob("*.npz"))) == 1
    again = meshes.load_mesh(path, split="components")
    assert reads[0] == 1  # the reader did not run
    _same(first, again)
    assert [p.name for p in again.parts] == ["blocks 1", "blocks 2"]
    assert np.ptp(again.parts[0].vertices, axis=0) == pytest.approx([0.04] * 3)  # metres
    # the account says what the reading did, and where it came from this time
    assert again.report[:len(first.report)] == first.report
    assert "store of meshes read before" in again.report[-1]
    # a placement is the layout's, applied to the reading as kept
    t = np.eye(4)
    t[:3, 3] = (0.5, 0.0, 0.25)
    placed = meshes.load_mesh(path, split="components", placement=t)
    assert reads[0] == 1
    np.testing.assert_allclose(placed.parts[1].vertices, first.parts[1].vertices + t[:3, 3])


def test_a_changed_file_name_or_option_is_read_anew(tmp_path, store, reads):
    path = _two_blocks(tmp_path / "blocks.stl")
    mm = meshes.load_mesh(path)
    metres = meshes.load_mesh(path, units="m")  # another unit: another reading
    assert reads[0] == 2
    np.testing.assert_allclose(metres.parts[0].vertices, 1000.0 * mm.parts[0].vertices)
    split = meshes.load_mesh(path, split="components")
    assert reads[0] == 3 and len(split.parts) == 2 and len(mm.parts) == 1
    copy = tmp_path / "panel.stl"  # the same bytes under another name: named after it
    copy.write_bytes(path.read_bytes())
    assert [p.name for p in meshes.load_mesh(copy).parts] == ["panel"]
    assert reads[0] == 4
    _two_blocks(path, shift=10.0)  # the file edited: its new shape, not the kept one
    moved = meshes.load_mesh(path)
    assert reads[0] == 5
    assert moved.parts[0].vertices[:, 0].max() == pytest.approx(0.12)


def test_a_damaged_entry_is_dropped_and_the_file_read(tmp_path, store, reads):
    path = _two_blocks(tmp_path / "blocks.stl")
    first = meshes.load_mesh(path)
    (entry,) = store.glob("*.npz")
    entry.write_bytes(entry.read_bytes()[:200])  # truncated
    again = meshes.load_mesh(path)
    assert reads[0] == 2
    _same(first, again)
    assert not any("store" in line for line in again.report)
    meshes.load_mesh(path)  # and kept again, whole
    assert reads[0] == 2


def test_the_store_keeps_the_most_recently_used_within_its_limit(
        tmp_path, store, reads, monkeypatch):
    monkeypatch.setattr(mesh_store, "MAX_ENTRIES", 2)
    paths = [_two_blocks(tmp_path / f"b{i}.stl", shift=i) for i in range(3)]
    for p in paths:
        meshes.load_mesh(p)
    assert reads[0] == 3 and len(list(store.glob("*.npz"))) == 2
    meshes.load_mesh(paths[2])  # kept
    meshes.load_mesh(paths[0])  # the least recently used went
    assert reads[0] == 4


def test_turned_off_every_reading_runs_its_reader(tmp_path, monkeypatch, reads):
    monkeypatch.setenv(mesh_store.CACHE_ENV, "off")
    path = _two_blocks(tmp_path / "blocks.stl")
    meshes.load_mesh(path)
    meshes.load_mesh(path)
    assert reads[0] == 2
    assert mesh_store.cache_dir() is None


def test_a_store_that_cannot_be_written_does_not_stop_a_reading(tmp_path, monkeypatch,
                                                                 reads):
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("a file where the store's folder would be")
    monkeypatch.setenv(mesh_store.CACHE_ENV, str(blocker / "meshes"))
    path = _two_blocks(tmp_path / "blocks.stl")
    assert len(meshes.load_mesh(path).parts) == 1
    assert len(meshes.load_mesh(path).parts) == 1
    assert reads[0] == 2
