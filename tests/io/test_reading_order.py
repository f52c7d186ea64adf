"""One mesh file of many controls (``split="components"``): every body a part, named as a
person reads the product, rows top to bottom and each row left to right.

The meshes are trimesh boxes and cylinders written as STL into ``tmp_path``, their bodies in
a shuffled order: the names must not depend on the order an exporter wrote them in.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

from workbench.io._reading_order import reading_names, reading_order
from workbench.io.meshes import load_mesh

MM = 1e-3


def write_bodies(path: Path, bodies: list[trimesh.Trimesh], seed: int = 7) -> Path:
    """One STL of all the bodies, in a shuffled order."""
    order = np.random.default_rng(seed).permutation(len(bodies))
    trimesh.util.concatenate([bodies[i] for i in order]).export(path)
    return path


def keypad(rows=(5, 4, 3), pitch=19.0, stagger=5.0) -> list[trimesh.Trimesh]:
    """Key caps 18 x 18 x 8 mm lying on a desk (z up), the first row farthest from the
    person (+y), each row shifted right by ``stagger`` like a keyboard's."""
    keys = []
    for r, n in enumerate(rows):
        for k in range(n):
            cap = trimesh.creation.box(extents=(18.0, 18.0, 8.0))
            cap.apply_translation((k * pitch + r * stagger, -r * pitch, 4.0))
            keys.append(cap)
    return keys


def centres_mm(loaded) -> dict[str, np.ndarray]:
    return {p.name: np.round(p.bounds.mean(axis=0) / MM, 6) for p in loaded.parts}


def test_a_keypad_reads_row_by_row_from_the_far_row(tmp_path):
    loaded = load_mesh(write_bodies(tmp_path / "keypad.stl", keypad()), split="components")
    assert loaded.part_names == (
        *(f"keypad row 1 #{k}" for k in range(1, 6)),
        *(f"keypad row 2 #{k}" for k in range(1, 5)),
        *(f"keypad row 3 #{k}" for k in range(1, 4)),
    )
    centres = centres_mm(loaded)
    np.testing.assert_allclose(centres["keypad row 1 #1"], [0, 0, 4])
    np.testing.assert_allclose(centres["keypad row 2 #3"], [2 * 19 + 5, -19, 4])
    np.testing.assert_allclose(centres["keypad row 3 #3"], [2 * 19 + 10, -38, 4])
    assert any(line == "split into 12 connected components" for line in loaded.report)


def test_the_names_do_not_depend_on_the_order_of_the_bodies_in_the_file(tmp_path):
    first = load_mesh(write_bodies(tmp_path / "a.stl", keypad(), seed=1), split="components")
    other = load_mesh(write_bodies(tmp_path / "a2.stl", keypad(), seed=2), split="components")
    assert [n.replace("a2", "a") for n in other.part_names] == list(first.part_names)
    for a, b in zip(first.parts, other.parts, strict=True):
        np.testing.assert_allclose(a.bounds, b.bounds)


def test_a_panel_standing_before_the_person_reads_top_down(tmp_path):
    """Knobs of two sizes on a panel in the xz plane (thinnest along y): up is +z, right
    +x; a small knob beside a big one is in its row (each centre within the other)."""
    knobs = []
    for x, z, radius in [(0, 300, 20), (80, 296, 10), (160, 300, 20),  # the top row
                         (40, 200, 15), (120, 200, 15)]:
        knob = trimesh.creation.cylinder(radius=radius, height=20.0, sections=24)
        knob.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
        knob.apply_translation((x, -10.0, z))
        knobs.append(knob)
    loaded = load_mesh(write_bodies(tmp_path / "knobs.stl", knobs), split="components")
    centres = centres_mm(loaded)
    assert [tuple(centres[n][[0, 2]]) for n in loaded.part_names] == [
        (0, 300), (80, 296), (160, 300), (40, 200), (120, 200)]
    assert loaded.part_names[3] == "knobs row 2 #1"


def test_one_row_is_numbered_left_to_right(tmp_path):
    knobs = [trimesh.creation.box(extents=(10, 10, 10)) for _ in range(4)]
    for i, knob in enumerate(knobs):
        knob.apply_translation((i * 30.0, 0.0, 0.0))
    loaded = load_mesh(write_bodies(tmp_path / "set.stl", knobs), split="components")
    assert loaded.part_names == ("set 1", "set 2", "set 3", "set 4")
    assert [centres_mm(loaded)[n][0] for n in loaded.part_names] == [0, 30, 60, 90]


@pytest.mark.parametrize(("thin", "up", "right"), [(2, 1, 0), (1, 2, 0), (0, 2, 1)])
def test_up_and_right_follow_the_product_frame(thin, up, right):
    """2 rows of 2 bodies in the plane across the thinnest axis."""
    low, high = [], []
    for level in (1.0, 0.0):  # the upper row first
        for place in (0.0, 1.0):
            corner = np.zeros(3)
            corner[up], corner[right] = level * 2, place * 2
            low.append(corner)
            size = np.ones(3)
            size[thin] = 0.1
            high.append(corner + size)
    order = reading_order(np.array(low), np.array(high))
    assert order == [(0, 1, 1), (1, 1, 2), (2, 2, 1), (3, 2, 2)]
    assert reading_names("pad", order) == ["pad row 1 #1", "pad row 1 #2", "pad row 2 #1",
                                           "pad row 2 #2"]
