"""STEP and IGES files as designers' CAD exports them: parts named after their products and
the assemblies they sit in, and the unit the file declares, which OpenCASCADE applies.

The assemblies are written by ``step_assembly`` (box solids, Fusion 360's instance names
``Knob:1``) into ``tmp_path``; the bottle is the shipped ``tests/data/meshes`` copy, and
its inch and centimetre variants are that file with its unit entities rewritten.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from step_assembly import Instance, Product, key, step_text, write_step
from test_meshes import write_iges_plate

from workbench.io._assembly_names import Level, part_names
from workbench.io._cad_text import step_declared_units, step_instance_products, step_string
from workbench.io.meshes import MeshError, cad_units, load_mesh

DATA = Path(__file__).resolve().parents[1] / "data" / "meshes"
BOTTLE_STEP = DATA / "bottle_with_cap.step"
MM = 1e-3


# --------------------------------------------------------------------------------------
# A panel as a designer's CAD exports it


def _panel() -> Product:
    """A front plate, two knobs of one product, two encoder assemblies with the same
    encoder and cap in each, and two switches of one product with two components each."""
    plate = Product("Front plate", bodies=[((0, 0, 0), (300, 4, 200))])
    knob = Product("Knob", bodies=[key(10, (0, -10, 0))])
    encoder = Product("EC12E-200 v1", bodies=[key(6, (2, -6, 2))])
    cap = Product("Knob cap", bodies=[key(8, (1, -14, 1))])
    volume = Product("Volume", children=[Instance(encoder, "EC12E-200 v1:1"),
                                         Instance(cap, "Knob cap:1")])
    speed = Product("Speed", children=[Instance(encoder, "EC12E-200 v1:1"),
                                       Instance(cap, "Knob cap:1")])
    housing = Product("Component1", bodies=[key(5, (0, -5, 0))])
    stem = Product("Component2", bodies=[key(2, (1.5, -7, 1.5))])
    switch = Product("Switch", children=[Instance(housing, "Component1:1"),
                                         Instance(stem, "Component2:1")])
    return Product("Panel", children=[
        Instance(plate, "Front plate:1"),
        Instance(knob, "Knob:1", (20, 0, 150)), Instance(knob, "Knob:2", (60, 0, 150)),
        Instance(volume, "Volume:1", (120, 0, 150)), Instance(speed, "Speed:1", (160, 0, 150)),
        Instance(switch, "Switch:1", (20, 0, 50)), Instance(switch, "Switch:2", (60, 0, 50)),
    ])


#: The panel's parts as the loader names them, and where each box's minimum corner is (mm).
PANEL_PARTS = {
    "Front plate": (0, 0, 0),
    "Knob (1)": (20, -10, 150),
    "Knob (2)": (60, -10, 150),
    "Volume / EC12E-200 v1": (122, -6, 152),
    "Volume / Knob cap": (121, -14, 151),
    "Speed / EC12E-200 v1": (162, -6, 152),
    "Speed / Knob cap": (161, -14, 151),
    "Switch (1) / Component1": (20, -5, 50),
    "Switch (1) / Component2": (21.5, -7, 51.5),
    "Switch (2) / Component1": (60, -5, 50),
    "Switch (2) / Component2": (61.5, -7, 51.5),
}


@pytest.fixture(scope="module")
def panel_mm(tmp_path_factory) -> Path:
    return write_step(tmp_path_factory.mktemp("step") / "panel.step", _panel(), "mm")


def test_parts_are_named_after_their_products_and_assemblies(panel_mm):
    """Not ``Knob:1`` or ``Component1:1_1``: the product, after the assembly it is in where
    the product alone is shared (the encoder of the volume knob), and the instance's own
    number at the level where two parts of the same assemblies differ (switch 2)."""
    loaded = load_mesh(panel_mm)
    assert sorted(loaded.part_names) == sorted(PANEL_PARTS)
    for part in loaded.parts:  # every instance transform applied, two levels deep
        np.testing.assert_allclose(part.bounds[0], np.array(PANEL_PARTS[part.name]) * MM,
                                   atol=1e-9, err_msg=part.name)
    assert not any(":" in name for name in loaded.part_names)


def test_the_names_are_the_same_on_every_read_and_keep_when_a_part_is_added(panel_mm,
                                                                           tmp_path):
    first, again = load_mesh(panel_mm), load_mesh(panel_mm)
    assert first.part_names == again.part_names
    grown = _panel()
    grown.children.append(Instance(grown.children[1].product, "Knob:3", (100, 0, 150)))
    names = set(load_mesh(write_step(tmp_path / "grown.step", grown)).part_names)
    assert names == set(PANEL_PARTS) | {"Knob (3)"}  # the CAD's own numbers: none renamed


def test_a_flat_assembly_keeps_its_product_names():
    """The shipped files name products and instances alike (OpenCASCADE's export)."""
    assert load_mesh(BOTTLE_STEP).part_names == ("bottle", "cap")


def test_instance_and_product_names_as_the_step_says_them(panel_mm):
    products = step_instance_products(panel_mm.read_bytes())
    assert products["Knob:2"] == "Knob"
    assert products["Switch:2"] == "Switch"
    assert products["EC12E-200 v1:1"] == "EC12E-200 v1"
    text = step_text(Product("Root", children=[
        Instance(Product("Caf\\X2\\00E9\\X0\\ knob", bodies=[key(1)]), ""),
        Instance(Product("", bodies=[key(1, (5, 0, 0))]), "odd:1"),
    ]))
    products = step_instance_products(text.encode())
    # An unnamed instance goes by its id, as OpenCASCADE names its node; an unnamed
    # product by its id; STEP's escapes decoded.
    assert products == {"1": "Café knob", "odd:1": ""}
    assert step_string(b"it''s \\X\\E9 \\X2\\00D800B0\\X0\\") == "it's é Ø°"


# --------------------------------------------------------------------------------------
# The naming rule, on its own


def _levels(*path: str) -> list[Level]:
    """``"Switch:2"`` -> the level of product ``Switch``, instance ``Switch:2``."""
    return [Level(p.split(":")[0], p) for p in path]


@pytest.mark.parametrize(("paths", "expected"), [
    ([["Knob:1"], ["Lever:1"]], ["Knob", "Lever"]),
    ([["Knob:2"], ["Knob:5"]], ["Knob (2)", "Knob (5)"]),  # the CAD's own numbers
    ([["Knob"], ["Knob"]], ["Knob (1)", "Knob (2)"]),  # no numbers: the file's order
    ([["A:1", "Knob:1"], ["B:1", "Knob:1"]], ["A / Knob", "B / Knob"]),
    ([["Knob:1"], ["A:1", "Knob:1"]], ["Knob", "A / Knob"]),
    ([["S:1", "C:1"], ["S:1", "C:2"], ["S:2", "C:1"]],
     ["S (1) / C (1)", "S (1) / C (2)", "S (2) / C"]),
    ([["Switch:1", "Component1:1"], ["Switch:1", "Component1:1"]],  # the same instance twice
     ["Switch / Component1 (1)", "Switch / Component1 (2)"]),
    ([["X:1", "S:1", "C:1"], ["Y:1", "S:1", "C:1"]], ["X / S / C", "Y / S / C"]),
])  # fmt: skip
def test_names_are_qualified_only_as_far_as_they_must_be(paths, expected):
    names = part_names([_levels(*p) for p in paths])
    assert names == expected
    assert len(set(names)) == len(names)


def test_numbers_that_repeat_give_way_to_the_files_order():
    # "Knob:1" in two assemblies of one product: the numbers do not tell them apart.
    names = part_names([_levels("Row:1", "Knob:1"), _levels("Row:1", "Knob:1"),
                        [Level("Knob", "Left knob")], [Level("Knob", "Right knob")]])
    assert names == ["Row / Knob (1)", "Row / Knob (2)", "Knob (1)", "Knob (2)"]


# --------------------------------------------------------------------------------------
# The unit the file declares


def _bottle_in(tmp_path: Path, unit: str) -> Path:
    """The shipped bottle with its three unit contexts' millimetre rewritten: inches as a
    conversion-based unit of the millimetre (as CAD tools write them), or centimetres."""
    text = BOTTLE_STEP.read_text()
    mm = "( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) )"
    assert text.count(mm) == 3
    if unit == "cm":
        text = text.replace(mm, mm.replace(".MILLI.", ".CENTI."))
    else:
        text = text.replace(mm, "( CONVERSION_BASED_UNIT('INCH',#9002) LENGTH_UNIT() "
                                "NAMED_UNIT(#9003) )")
        extra = (f"#9001 = {mm};\n#9002 = LENGTH_MEASURE_WITH_UNIT(LENGTH_MEASURE(25.4),#9001);\n"
                 "#9003 = DIMENSIONAL_EXPONENTS(1.,0.,0.,0.,0.,0.,0.);\n")
        text = text.replace("ENDSEC;\nEND-ISO-10303-21;", extra + "ENDSEC;\nEND-ISO-10303-21;")
    path = tmp_path / f"bottle_{unit}.step"
    path.write_text(text)
    return path


def test_the_shipped_bottle_declares_millimetres():
    header = BOTTLE_STEP.read_text()
    assert "SI_UNIT(.MILLI.,.METRE.)" in header
    (unit,) = step_declared_units(BOTTLE_STEP.read_bytes())
    assert unit.name == "mm" and unit.describe() == "millimetres (SI_UNIT(.MILLI.,.METRE.))"
    for units, why in ((None, "the file declares millimetres"),
                       ("mm", "as asked, and as the file declares: millimetres")):
        loaded = load_mesh(BOTTLE_STEP, units=units)
        assert loaded.units == "mm"
        np.testing.assert_allclose(loaded.bounds[1, 2], 0.202, atol=1e-6)
        assert any(line.startswith(f"coordinates in mm: {why}") for line in loaded.report)


@pytest.mark.parametrize(("unit", "scale", "spelled"), [
    # 25.4 times the bottle tessellates for 30 s: cascadio's chord tolerance is absolute.
    pytest.param("in", 25.4, "inches (CONVERSION_BASED_UNIT('INCH'))", marks=pytest.mark.slow),
    ("cm", 10.0, "centimetres (SI_UNIT(.CENTI.,.METRE.))"),
])  # fmt: skip
def test_a_step_is_read_in_the_unit_it_declares(tmp_path, unit, scale, spelled):
    variant = _bottle_in(tmp_path, unit)
    assert [u.describe() for u in step_declared_units(variant.read_bytes())] == [spelled]
    loaded = load_mesh(variant, units=unit)
    assert loaded.units == unit
    # The same shape, tessellated within 0.01 of the file's unit along its surface.
    np.testing.assert_allclose(loaded.bounds, load_mesh(BOTTLE_STEP).bounds * scale,
                               atol=5e-5 * scale)
    assert cad_units(variant).verdict == "agrees"
    assert cad_units(variant, "m").verdict == "reader"  # OpenCASCADE's, as layouts said
    with pytest.raises(MeshError) as caught:
        load_mesh(variant, units="mm")  # refused before OpenCASCADE starts
    message = str(caught.value)
    assert message.startswith(f"{variant}: units='mm' contradicts the file, which declares ")
    assert spelled in message and f"say {unit!r}" in message


def test_the_verdicts_on_a_cad_files_units(tmp_path, panel_mm):
    inches = write_step(tmp_path / "panel_in.step", _panel(), "in")
    assert cad_units(panel_mm, "mm").verdict == "agrees"
    assert cad_units(panel_mm).verdict == "agrees"
    assert cad_units(panel_mm, "m").verdict == "reader"
    assert cad_units(inches, "in").verdict == "agrees"
    verdict = cad_units(inches, "mm")
    assert (verdict.verdict, verdict.unit, verdict.write) == ("contradicts", "in", "in")
    assert cad_units(tmp_path / "a.stl", "mm") is None  # not a CAD file: nothing to judge
    np.testing.assert_allclose(load_mesh(inches).bounds[1], [300 * 25.4e-3, 4 * 25.4e-3,
                                                             200 * 25.4e-3], rtol=1e-6)


def test_a_step_of_a_unit_no_layout_names_takes_only_the_readers(tmp_path):
    text = BOTTLE_STEP.read_text().replace("SI_UNIT(.MILLI.,.METRE.)", "SI_UNIT(.MICRO.,.METRE.)")
    micro = tmp_path / "bottle_um.step"
    micro.write_text(text)
    verdict = cad_units(micro, "mm")
    assert verdict.verdict == "contradicts" and verdict.unit is None and verdict.write == "m"
    assert "a unit of 1e-06 m (SI_UNIT(.MICRO.,.METRE.))" in verdict.declared
    assert cad_units(micro, "m").verdict == "reader"


def test_a_step_without_a_unit_is_taken_as_read(tmp_path):
    """Nothing to contradict: OpenCASCADE's reading is taken (and the report says so)."""
    bare = tmp_path / "no_unit.step"
    bare.write_text(re.sub(r"GLOBAL_UNIT_ASSIGNED_CONTEXT\s*\(\s*\([^)]*\)\s*\)", "",
                           BOTTLE_STEP.read_text()))
    verdict = cad_units(bare, "in")
    assert (verdict.verdict, verdict.declared, verdict.unit) == ("unread", "", None)


@pytest.mark.parametrize(("flag", "name", "unit"), [
    (2, "MM", "mm"), (1, "IN", "in"), (6, "M", "m"), (10, "CM", "cm"), (3, "INCH", "in"),
])  # fmt: skip
def test_an_iges_declares_its_unit_in_its_global_section(tmp_path, flag, name, unit):
    plate = write_iges_plate(tmp_path / "plate.igs", flag, name, 1.0, 2.0)
    verdict = cad_units(plate, unit)
    assert (verdict.verdict, verdict.unit) == ("agrees", unit)
    assert cad_units(plate, "mm").verdict == ("agrees" if unit == "mm" else "reader")
    assert cad_units(plate, "cm" if unit != "cm" else "in").verdict == "contradicts"


def test_damaged_step_text_never_breaks_the_text_readers(panel_mm):
    """The unit and the product names are read in the workbench's process from any file:
    mutated copies of a real STEP give an answer, never an exception."""
    import random

    rng = random.Random(14)
    seeds = [panel_mm.read_bytes(), BOTTLE_STEP.read_bytes()]
    for _ in range(300):
        data = bytearray(rng.choice(seeds))
        for _ in range(rng.randint(1, 20)):
            i = rng.randrange(len(data))
            j = min(len(data), i + rng.randint(1, 50))
            roll = rng.random()
            if roll < 0.3:
                del data[i:j]
            elif roll < 0.6:
                data[i:i] = data[rng.randrange(len(data)):][:rng.randint(1, 50)]
            else:
                data[i] = rng.choice(b"#'\\();,=XS2401.$*ACDEILMNOPRSTU_ \n")
        units = step_declared_units(bytes(data))
        assert all(u.describe() for u in units)
        assert all(isinstance(v, str) for v in step_instance_products(bytes(data)).values())
