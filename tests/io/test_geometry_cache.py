"""GeometryCache: moving a control must not read its CAD file again."""

from __future__ import annotations

import dataclasses
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from workbench.core.scene import moved_control
from workbench.io.geometry import GeometryCache, load_layout_geometry
from workbench.io.layout_file import load_layout

PANEL = Path(__file__).resolve().parents[2] / "layouts" / "operation_panel.json"


@pytest.fixture(scope="module")
def panel():
    layout = load_layout(PANEL)
    return layout, load_layout_geometry(layout)


def moved_layout(layout, part_id, t):
    new = layout.copy()
    part, points = moved_control(layout, part_id, t)
    new.replace_part(part)
    for p in points:
        new.replace_point(p)
    return new


def test_first_call_equals_load_layout_geometry(panel):
    layout, reference = panel
    cache = GeometryCache()
    got = cache.geometry(layout)
    assert cache.reads == 1  # one file shared by the 14 parts
    assert list(got) == list(reference)
    for pid, (v, f) in got.items():
        assert np.array_equal(v, reference[pid][0]) and np.array_equal(f, reference[pid][1])
        assert not v.flags.writeable  # shared between calls: read-only
    cache.geometry(layout)
    assert cache.reads == 1


def test_moving_a_control_reuses_the_cached_vertices(panel):
    layout, reference = panel
    cache = GeometryCache()
    cache.geometry(layout)
    t = np.array([0.05, -0.01, 0.2])
    moved = moved_layout(layout, "knob_speed", t)
    got = cache.geometry(moved)
    assert cache.reads == 1  # not read again
    assert np.allclose(got["knob_speed"][0], reference["knob_speed"][0] + t, atol=1e-12)
    assert np.array_equal(got["knob_speed"][1], reference["knob_speed"][1])
    for pid in reference:
        if pid != "knob_speed":
            assert np.array_equal(got[pid][0], reference[pid][0])
    # The same as reading the file with the new placement.
    fresh = load_layout_geometry(moved)
    assert np.allclose(got["knob_speed"][0], fresh["knob_speed"][0], atol=1e-12)
    # Moving back gives the first copy again, not an accumulation of moves.
    twice = cache.geometry(moved_layout(moved, "knob_speed", -t))
    assert np.allclose(twice["knob_speed"][0], reference["knob_speed"][0], atol=1e-12)
    assert cache.reads == 1


def test_a_changed_file_is_read_again(panel, tmp_path):
    layout, _ = panel
    src = Path(layout.part("knob_speed").mesh.path)
    copy = tmp_path / src.name
    shutil.copy(src, copy)
    new = layout.copy()
    for part in layout.parts:
        new.replace_part(dataclasses.replace(
            part, mesh=dataclasses.replace(part.mesh, path=str(copy), sha256=None)))
    cache = GeometryCache()
    cache.geometry(new)
    cache.geometry(new)
    assert cache.reads == 1
    st = os.stat(copy)
    os.utime(copy, ns=(st.st_atime_ns, st.st_mtime_ns + 1_000_000_000))
    cache.geometry(new)
    assert cache.reads == 2
    cache.clear()
    cache.geometry(new)
    assert cache.reads == 3
