"""Tests of workbench.io.meshes: every format, units, cleaning, splitting and failures.

Real files come from ``tests/data/meshes`` (see its README for sources and licences).
Formats with no shipped file are made here from a shipped mesh, by trimesh export or, for
the formats only pymeshlab writes, by pymeshlab in a child process, and checked by round
trip: face count, bounding box in metres and part names.
"""

from __future__ import annotations

import hashlib
import shutil
import struct
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from mesh_measures import enclosed_volume, is_closed, surface_area

from workbench.io import _mesh_backends, meshes
from workbench.io import _mesh_clean as clean
from workbench.io.meshes import (
    SUPPORTED_SUFFIXES,
    LoadedMesh,
    MeshError,
    MeshPart,
    canonical_units,
    decimate,
    file_sha256,
    load_mesh,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "meshes"
KNOB_STL = DATA / "heathkit_knob_medium_concentric.stl"  # ASCII, mm, 2,730 triangles
G1000_STL = DATA / "g1000_inner_knob_std.stl"  # binary, mm, 16,834 triangles
MUSTARD_OBJ = DATA / "ycb_mustard_bottle_simple.obj"  # metres
PANEL = {ext: DATA / f"operation_panel.{ext}" for ext in ("step", "glb", "3mf")}
BOTTLE_STEP = DATA / "bottle_with_cap.step"

PANEL_PARTS = (
    "panel",
    "knob_tuning",
    "knob_volume",
    "knob_small",
    "toggle_power",
    "button_start",
    "handle_left",
    "visor",
)


def stl_facet_count(path: Path) -> int:
    """Triangles stored in an STL file, read from the file itself (not through a loader):
    the facets of an ASCII STL, the header count of a binary one."""
    data = path.read_bytes()
    if data[:5].lower() == b"solid" and b"facet" in data[:1000]:
        return data.count(b"facet normal")
    return struct.unpack_from("<I", data, 80)[0]


def obj_triangle_count(path: Path) -> int:
    """Triangles of an OBJ's faces (an n-gon is n - 2 triangles), counted from its text."""
    return sum(len(line.split()) - 3 for line in path.read_text().splitlines()
               if line.startswith("f "))


KNOB_FACES = stl_facet_count(KNOB_STL)  # 2,730
#: Bounding-box agreement between formats and with the data README: 0.01 mm.
TOL_M = 1e-5


def knob_bounds_m() -> np.ndarray:
    return np.array([[-14.35, -14.35, 0.0], [14.35, 14.35, 14.2]]) * 1e-3


# --------------------------------------------------------------------------------------
# Fixtures made at test time


def _hollerith(text: str) -> str:
    return f"{len(text)}H{text}"


def write_iges_plate(path: Path, unit_flag: int, unit_name: str, w: float, h: float) -> Path:
    """Write a minimal IGES file: one bilinear B-spline surface (entity 128), w x h.

    Hand-made because nothing installed writes IGES; the Global section's unit flag
    (2 mm, 1 inch, 6 m) is what the unit tests vary.
    """
    global_params = ",".join(
        [
            "1H,", "1H;", _hollerith("workbench"), _hollerith(path.name), _hollerith("tests"),
            _hollerith("1"), "32", "38", "6", "308", "15", _hollerith("workbench"), "1.0",
            str(unit_flag), _hollerith(unit_name), "1", "1.0", _hollerith("20240101.000000"),
            "1.0E-6", "1000.0", _hollerith("workbench"), _hollerith("workbench"), "11", "0",
            _hollerith("20240101.000000"),
        ]
    ) + ";"  # fmt: skip
    surface = [128, 1, 1, 1, 1, 0, 0, 1, 0, 0]  # K1 K2 M1 M2, open, polynomial
    surface += [0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]  # knots, weights
    surface += [0.0, 0.0, 0.0, w, 0.0, 0.0, 0.0, h, 0.0, w, h, 0.0]  # control points
    surface += [0.0, 1.0, 0.0, 1.0]  # parameter ranges
    params = ",".join(str(x) for x in surface) + ";"
    g_lines = [global_params[i : i + 72] for i in range(0, len(global_params), 72)]
    p_lines = [params[i : i + 64] for i in range(0, len(params), 64)]
    de1 = "".join(f"{x:>8}" for x in (128, 1, 0, 0, 0, 0, 0, 0, "00000000"))
    de2 = "".join(f"{x:>8}" for x in (128, 0, 0, len(p_lines), 0, "", "", "PLATE", 0))
    lines = [f"{'workbench test plate':72}S{1:7d}"]
    lines += [f"{line:72}G{i + 1:7d}" for i, line in enumerate(g_lines)]
    lines += [f"{de1:72}D{1:7d}", f"{de2:72}D{2:7d}"]
    lines += [f"{line:64}{1:8d}P{i + 1:7d}" for i, line in enumerate(p_lines)]
    lines.append(f"S{1:7d}G{len(g_lines):7d}D{2:7d}P{len(p_lines):7d}{'':40}T{1:7d}")
    path.write_text("\n".join(lines) + "\n")
    return path


def write_x3dv(path: Path, vertices_mm: np.ndarray, faces: np.ndarray) -> Path:
    """Write an X3D classic-encoding file by hand (pymeshlab reads x3dv but cannot write it)."""
    points = ", ".join(" ".join(repr(float(c)) for c in v) for v in vertices_mm)
    index = ", ".join(f"{a} {b} {c} -1" for a, b, c in faces)
    path.write_text(
        "#X3D V3.0 utf8\nPROFILE Interchange\n"
        f"Shape {{ geometry IndexedFaceSet {{ coord Coordinate {{ point [ {points} ] }}\n"
        f"coordIndex [ {index} ] }} }}\n"
    )
    return path


_PYMESHLAB_SAVE = textwrap.dedent(
    """
    import sys, pymeshlab
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(sys.argv[1])
    for target in sys.argv[2:]:
        ms.save_current_mesh(target)
    """
)

PYMESHLAB_WRITTEN = ("3ds", "dae", "wrl", "x3d", "ctm")


def convert_formats(out: Path) -> dict[str, Path]:
    """The Heathkit knob in every format the workbench reads, plus the panel as glTF/OBJ,
    written into ``out`` (the ``converted`` fixture of ``conftest.py``)."""
    import trimesh

    files: dict[str, Path] = {}
    targets = [out / f"knob.{ext}" for ext in PYMESHLAB_WRITTEN]
    subprocess.run(
        [sys.executable, "-c", _PYMESHLAB_SAVE, str(KNOB_STL), *map(str, targets)],
        check=True,
        capture_output=True,
        timeout=600,
    )
    files.update({ext: out / f"knob.{ext}" for ext in PYMESHLAB_WRITTEN})
    knob = trimesh.load(KNOB_STL)
    for ext, kwargs in {"ply": {}, "off": {}, "obj": {}, "stl": {"file_type": "stl"}}.items():
        target = out / f"knob.{ext}"
        knob.export(target, **kwargs)  # "stl" is trimesh's binary STL
        files[ext] = target
    files["x3dv"] = write_x3dv(out / "knob.x3dv", knob.vertices, knob.faces)
    files["stp"] = shutil.copyfile(PANEL["step"], out / "operation_panel.stp")
    files["igs"] = write_iges_plate(out / "plate_mm.igs", 2, "MM", 10.0, 20.0)
    files["iges"] = write_iges_plate(out / "plate_in.iges", 1, "IN", 1.0, 2.0)
    files["iges_m"] = write_iges_plate(out / "plate_m.iges", 6, "M", 0.01, 0.02)
    # The panel scene (named nodes with instance transforms) written by trimesh.
    scene = trimesh.load_scene(PANEL["glb"])
    gltf_dir = out / "gltf"
    gltf_dir.mkdir()
    for name, data in scene.export(file_type="gltf").items():
        (gltf_dir / name).write_bytes(data)
    files["gltf"] = gltf_dir / "model.gltf"
    files["panel_obj"] = out / "operation_panel.obj"
    scene.export(files["panel_obj"])
    return files


# --------------------------------------------------------------------------------------
# Every format loads, with the right unit


def test_registry_names_a_backend_for_every_suffix():
    assert set(SUPPORTED_SUFFIXES.values()) == {"trimesh", "cascadio", "pymeshlab"}
    assert all(s.startswith(".") and s == s.lower() for s in SUPPORTED_SUFFIXES)


def test_every_suffix_has_a_format_name_and_a_loader():
    """One table says, per suffix, what the format is called and who reads it: the names the
    load report gives and the suffixes load_mesh accepts cannot part."""
    assert list(SUPPORTED_SUFFIXES) == list(meshes.MESH_FORMATS)
    for suffix, fmt in meshes.MESH_FORMATS.items():
        assert fmt.name and SUPPORTED_SUFFIXES[suffix] == fmt.backend, suffix
        assert fmt.backend in _mesh_backends._LOADERS, suffix


def test_ascii_stl_is_millimetres_by_default():
    loaded = load_mesh(KNOB_STL)
    assert loaded.units == "mm"
    assert loaded.part_names == ("heathkit_knob_medium_concentric",)
    part = loaded.parts[0]
    assert part.faces.shape == (KNOB_FACES, 3)
    size = np.ptp(part.vertices, axis=0)
    assert size[0] == pytest.approx(0.0287, abs=1e-6)  # the 28.7 mm knob
    np.testing.assert_allclose(part.bounds, knob_bounds_m(), atol=1e-9)
    assert any("merged" in line and "duplicate" in line for line in loaded.report)
    assert any("no unit" in line for line in loaded.report)


def test_binary_stl_loads():
    loaded = load_mesh(G1000_STL)
    part = loaded.parts[0]
    assert len(part.faces) == stl_facet_count(G1000_STL) == 16834
    assert np.ptp(part.vertices, axis=0)[2] == pytest.approx(0.019, abs=1e-6)
    assert np.ptp(part.vertices, axis=0)[0] == pytest.approx(0.0119, abs=1e-4)


def test_ycb_obj_is_metres_when_told():
    loaded = load_mesh(MUSTARD_OBJ, units="m")
    assert loaded.units == "m"
    size = np.ptp(loaded.parts[0].vertices, axis=0)
    np.testing.assert_allclose(size, [0.0964, 0.0581, 0.1915], atol=5e-4)
    assert len(loaded.parts[0].faces) == obj_triangle_count(MUSTARD_OBJ)
    # Read with the CAD default the bottle would be 0.19 mm tall: the unit is the caller's.
    assert np.ptp(load_mesh(MUSTARD_OBJ).parts[0].vertices[:, 2]) == pytest.approx(1.915e-4, 1e-3)


@pytest.fixture(scope="module")
def panels() -> dict[str, LoadedMesh]:
    return {ext: load_mesh(path) for ext, path in PANEL.items()}


def test_panel_step_glb_3mf_agree_in_metres(panels):
    """The three files of one panel give the same parts, in the same places, of the same
    volume and area. Not the same triangles: STEP is tessellated by OpenCASCADE at load, and
    its triangulation may change with cascadio's release."""
    assert panels["step"].units == "mm"  # what the file declares (cascadio hands over m)
    assert panels["glb"].units == "m"
    assert panels["3mf"].units == "mm"
    reference = panels["glb"]
    for ext, loaded in panels.items():
        assert loaded.part_names == PANEL_PARTS, ext
        for part, ref in zip(loaded.parts, reference.parts, strict=True):
            np.testing.assert_allclose(part.bounds, ref.bounds, atol=TOL_M, err_msg=ext)
            # Curved faces are tessellated within a chord tolerance: 1 % of volume and area.
            assert enclosed_volume(part.vertices, part.faces) == pytest.approx(
                enclosed_volume(ref.vertices, ref.faces), rel=0.01), (ext, part.name)
            assert surface_area(part.vertices, part.faces) == pytest.approx(
                surface_area(ref.vertices, ref.faces), rel=0.01), (ext, part.name)
        np.testing.assert_allclose(
            loaded.bounds, [[-0.2, -0.06, 0.0], [0.2, 0.008, 0.25]], atol=TOL_M
        )
        tuning = loaded.parts[PANEL_PARTS.index("knob_tuning")]
        np.testing.assert_allclose(
            tuning.bounds, [[-0.109995, -0.025, 0.140001], [-0.07, 0.0, 0.179999]], atol=TOL_M
        )


def test_step_tessellation_is_closed_by_merging(panels):
    import trimesh

    step = panels["step"]
    assert any(line.startswith("merged") for line in step.report)
    for part in step.parts:
        assert trimesh.Trimesh(part.vertices, part.faces, process=False).is_watertight, part.name
        assert is_closed(part.faces), part.name


def test_colours_come_through_from_step_and_glb(panels):
    grey = np.array([67, 73, 81, 255]) / 255
    np.testing.assert_allclose(panels["step"].parts[0].colour, grey)
    np.testing.assert_allclose(panels["glb"].parts[0].colour, grey)
    assert panels["3mf"].parts[0].colour is None


def test_step_assembly_parts_and_stp_suffix(converted):
    bottle = load_mesh(BOTTLE_STEP)
    assert bottle.part_names == ("bottle", "cap")
    np.testing.assert_allclose(
        bottle.parts[1].bounds, [[-0.016, -0.015995, 0.182], [0.016, 0.015995, 0.202]], atol=TOL_M
    )
    stp = load_mesh(converted["stp"])
    assert stp.part_names == PANEL_PARTS


def test_step_takes_the_unit_it_declares_and_refuses_another():
    """The panel declares SI_UNIT(.MILLI.,.METRE.): "mm" says so, "m" is what OpenCASCADE
    hands over (what layouts had to say before), "in" contradicts the file."""
    as_declared = load_mesh(PANEL["step"], units="millimetres")
    assert as_declared.units == "mm"
    assert load_mesh(PANEL["step"], units="m").units == "m"
    with pytest.raises(MeshError, match=r"operation_panel\.step: units='in' contradicts the "
                                        r"file, which declares millimetres \(SI_UNIT\(\.MILLI"):
        load_mesh(PANEL["step"], units="in")


@pytest.mark.parametrize(
    ("key", "unit", "size_m"),
    [("igs", "mm", (0.010, 0.020)), ("iges", "in", (0.0254, 0.0508)),
     ("iges_m", "m", (0.010, 0.020))],
)  # fmt: skip
def test_iges_is_read_in_the_files_own_unit(converted, key, unit, size_m):
    # cascadio 0.1.1 hands IGES over in millimetres (not metres like STEP) whatever the
    # file declares; this pins that measured behaviour. The unit recorded is the file's.
    loaded = load_mesh(converted[key])
    assert loaded.units == unit
    np.testing.assert_allclose(np.ptp(loaded.parts[0].vertices, axis=0), [*size_m, 0], atol=1e-9)
    assert load_mesh(converted[key], units=unit).units == unit
    with pytest.raises(MeshError, match=r"units='cm' contradicts the file, which declares "):
        load_mesh(converted[key], units="cm")


@pytest.mark.parametrize("ext", ["ply", "off", "obj", "stl", *PYMESHLAB_WRITTEN, "x3dv"])
def test_knob_round_trips_through_every_format(converted, ext):
    loaded = load_mesh(converted[ext])
    assert loaded.units == "mm"
    assert loaded.part_names == ("knob",)
    assert len(loaded.parts[0].faces) == KNOB_FACES
    # OpenCTM stores positions with lossy precision; the rest are exact to float32.
    np.testing.assert_allclose(loaded.parts[0].bounds, knob_bounds_m(), atol=1e-6)


@pytest.mark.parametrize("key", ["gltf", "panel_obj"])
def test_named_parts_round_trip(converted, panels, key):
    loaded = load_mesh(converted[key], units="m")  # trimesh wrote the GLB's metres
    assert sorted(loaded.part_names) == sorted(PANEL_PARTS)
    by_name = {p.name: p for p in loaded.parts}
    for ref in panels["glb"].parts:
        np.testing.assert_allclose(by_name[ref.name].bounds, ref.bounds, atol=TOL_M)
        assert len(by_name[ref.name].faces) == len(ref.faces)


def test_collada_unit_is_applied(converted, tmp_path):
    dae = converted["dae"].read_text()
    assert "<unit" not in dae  # MeshLab writes none: then the CAD default applies
    inch = tmp_path / "knob_inch.dae"
    inch.write_text(dae.replace("<up_axis>", '<unit name="inch" meter="0.0254"/><up_axis>', 1))
    loaded = load_mesh(inch)
    assert loaded.units == "in"
    np.testing.assert_allclose(loaded.parts[0].bounds, knob_bounds_m() * 25.4, atol=1e-6)
    assert any("up_axis Y_UP" in line for line in loaded.report)
    odd = tmp_path / "knob_dm.dae"
    odd.write_text(dae.replace("<up_axis>", '<unit name="dm" meter="0.1"/><up_axis>', 1))
    with pytest.raises(MeshError, match=r"knob_dm\.dae.*0\.1 m per unit.*units="):
        load_mesh(odd)


def test_a_collada_declaring_an_unknown_encoding_loads_or_fails_with_its_message(converted,
                                                                               tmp_path):
    """The mesh campaign's seed 98, case 1493: a digit inserted into the XML declaration
    (``encoding="UTF-8-0"``) made the unit sniffing raise LookupError out of load_mesh. The
    file is read (pymeshlab's own XML reader) or refused with a MeshError naming it."""
    dae = converted["dae"].read_text()
    odd = tmp_path / "knob_encoding.dae"
    odd.write_text(dae.replace('encoding="UTF-8"', 'encoding="UTF-8-0"', 1)
                   if 'encoding="UTF-8"' in dae else
                   '<?xml version="1.0" encoding="UTF-8-0"?>\n' + dae.split("?>", 1)[-1])
    assert 'encoding="UTF-8-0"' in odd.read_text()
    try:
        loaded = load_mesh(odd)
    except MeshError as exc:
        assert str(exc).startswith(str(odd))
    else:
        assert len(loaded.parts[0].faces) == KNOB_FACES


@pytest.mark.parametrize(
    ("spelling", "canonical"),
    [("mm", "mm"), ("Millimetres", "mm"), ("millimeters", "mm"), ("CM", "cm"),
     ("metre", "m"), ("meters", "m"), ("inches", "in"), ("inch", "in")],
)  # fmt: skip
def test_unit_spellings(spelling, canonical):
    assert canonical_units(spelling) == canonical


def test_units_scale_knowingly(panels):
    inches = load_mesh(KNOB_STL, units="inches")
    assert inches.units == "in"
    np.testing.assert_allclose(inches.parts[0].bounds, knob_bounds_m() * 25.4, atol=1e-6)
    overridden = load_mesh(PANEL["3mf"], units="m")
    np.testing.assert_allclose(overridden.bounds, panels["3mf"].bounds * 1000, atol=1e-6)
    assert any("although the file says mm" in line for line in overridden.report)
    with pytest.raises(MeshError, match=r"heathkit_knob_medium_concentric\.stl.*'furlong'"):
        load_mesh(KNOB_STL, units="furlong")


# --------------------------------------------------------------------------------------
# Splitting, placement, combining


def test_split_modes(panels):
    one = load_mesh(PANEL["glb"], split="none")
    assert one.part_names == ("operation_panel",)
    assert len(one.parts[0].faces) == sum(len(p.faces) for p in panels["glb"].parts)
    components = load_mesh(PANEL["step"], split="components")
    # In reading order on the panel's front (thinnest along y: up is +z, right +x): the
    # visor on top, the two big knobs (z 160), the panel and the handle (centres z 125 and
    # 110, each within the other's height), the button (z 101-119: the panel's centre is
    # above it), the small knob and the toggle (centres z 75 and 72).
    named = {tuple(np.round(p.bounds, 9).ravel()): p.name for p in panels["step"].parts}
    order = [named[tuple(np.round(c.bounds, 9).ravel())] for c in components.parts]
    assert order == ["visor", "knob_tuning", "knob_volume", "handle_left", "panel",
                     "button_start", "knob_small", "toggle_power"]
    assert components.part_names[:4] == ("operation_panel row 1 #1", "operation_panel row 2 #1",
                                         "operation_panel row 2 #2", "operation_panel row 3 #1")
    knob = load_mesh(KNOB_STL, split="components")
    assert knob.part_names == ("heathkit_knob_medium_concentric 1",)
    with pytest.raises(MeshError, match=r"heathkit_knob_medium_concentric\.stl.*split"):
        load_mesh(KNOB_STL, split="parts")


def test_combined_concatenates_all_parts(panels):
    combined = panels["glb"].combined()
    assert combined.name == "operation_panel"
    assert len(combined.faces) == sum(len(p.faces) for p in panels["glb"].parts)
    assert len(combined.vertices) == sum(len(p.vertices) for p in panels["glb"].parts)
    np.testing.assert_allclose(combined.bounds, panels["glb"].bounds)


def test_placement_is_applied_after_units():
    placement = np.eye(4)
    placement[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # Rz(90 deg)
    placement[:3, 3] = [1.0, 2.0, 3.0]
    placed = load_mesh(KNOB_STL, placement=placement)
    np.testing.assert_allclose(
        placed.parts[0].bounds, knob_bounds_m() + np.array([1.0, 2.0, 3.0]), atol=1e-9
    )
    for bad, why in [
        (np.eye(3), "4x4"),
        (np.diag([2.0, 2, 2, 1]), "rigid"),
        (np.diag([-1.0, 1, 1, 1]), "mirror"),
        (np.full((4, 4), np.nan), "finite"),
    ]:
        with pytest.raises(MeshError, match=rf"heathkit_knob_medium_concentric\.stl.*{why}"):
            load_mesh(KNOB_STL, placement=bad)


def test_the_loader_refuses_a_placement_exactly_when_the_layout_does():
    """One rule for a rigid placement (core.transforms.check_transform): a placement the
    layout's MeshRef takes, the loader takes, and the other way round."""
    from workbench.core.scene import MeshRef

    tilted = np.eye(4)
    tilted[:3, :3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 5e-7], [0.0, -5e-7, 1.0]]  # within 1e-6
    near_row = np.eye(4)
    near_row[3, 0] = 1e-12  # not a rigid transform's last row, however small
    sheared = np.eye(4)
    sheared[0, 1] = 1e-4
    for placement, rigid in [(tilted, True), (near_row, False), (sheared, False),
                             (np.diag([1.0, -1, 1, 1]), False)]:
        if rigid:
            MeshRef("knob.stl", placement=placement)
            assert load_mesh(KNOB_STL, placement=placement).parts
            continue
        with pytest.raises(ValueError, match=r"^placement: "):
            MeshRef("knob.stl", placement=placement)
        with pytest.raises(MeshError, match=r"concentric\.stl: placement: "):
            load_mesh(KNOB_STL, placement=placement)


# --------------------------------------------------------------------------------------
# Cleaning


def test_nan_and_inf_vertices_are_rejected(tmp_path):
    path = tmp_path / "nan.off"
    path.write_text("OFF\n5 2 0\n0 0 0\n1 0 0\nnan 1 0\n0 inf 0\n0 0 1\n3 0 1 2\n3 0 1 4\n")
    with pytest.raises(MeshError, match=r"nan\.off: 2 vertices have NaN or infinite"):
        load_mesh(path)


def test_cleaning_is_reported(tmp_path):
    path = tmp_path / "dirty.off"
    path.write_text(
        textwrap.dedent(
            """\
            OFF
            7 4 0
            0 0 0
            10 0 0
            0 10 0
            10 0 0
            20 0 0
            5 5 5
            0 0 10
            3 0 1 2
            3 0 3 4
            3 0 1 3
            3 0 2 6
            """
        )
    )
    loaded = load_mesh(path)
    part = loaded.parts[0]
    assert part.faces.shape == (2, 3)
    assert len(part.vertices) == 4
    assert "merged 1 duplicate vertex" in loaded.report
    assert "dropped 2 degenerate (zero-area) faces" in loaded.report  # collinear + collapsed
    assert "removed 2 unreferenced vertices" in loaded.report  # (5,5,5) and (20,0,0)


def test_clean_functions_keep_order_and_thin_triangles():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [3, 2, 0]])
    merged, new_faces, n = clean.merge_duplicate_vertices(vertices, faces)
    assert n == 1
    np.testing.assert_array_equal(merged, vertices[:3])
    np.testing.assert_array_equal(new_faces, [[0, 1, 2], [1, 2, 0]])
    # A sliver 1 micrometre high on a 1 m edge is thin, not degenerate.
    sliver = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1e-6, 0], [0.5, 1e-10, 0]])
    mask = clean.degenerate_face_mask(sliver, np.array([[0, 1, 2], [0, 1, 3]]))
    np.testing.assert_array_equal(mask, [False, True])
    count, labels = clean.face_components(np.array([[3, 4, 5], [0, 1, 2], [2, 1, 0]]), 6)
    assert count == 2
    np.testing.assert_array_equal(labels, [0, 1, 1])


def test_mesh_part_is_immutable_and_checked():
    part = load_mesh(KNOB_STL).parts[0]
    with pytest.raises(ValueError, match="read-only"):
        part.vertices[0, 0] = 1.0
    assert part.vertices.dtype == np.float64
    assert part.faces.dtype == np.int64
    with pytest.raises(ValueError, match="face indices"):
        MeshPart("bad", np.zeros((3, 3)), [[0, 1, 3]])
    with pytest.raises(ValueError, match=r"shape \(n, 3\)"):
        MeshPart("bad", np.zeros((3, 2)), [[0, 1, 2]])


# --------------------------------------------------------------------------------------
# Decimation and hashing


def test_decimate_reaches_the_target_and_keeps_the_shape():
    part = load_mesh(G1000_STL).parts[0]
    before = part.vertices.copy()
    small = decimate(part, 2000)
    assert len(small.faces) <= 2000
    assert small.name == part.name
    np.testing.assert_allclose(small.bounds, part.bounds, atol=2e-4)  # 0.2 mm on a 19 mm knob
    np.testing.assert_array_equal(part.vertices, before)
    assert decimate(small, 5000) is small


def test_decimate_flat_cad_faces(panels):
    handle = panels["step"].parts[PANEL_PARTS.index("handle_left")]
    small = decimate(handle, 500)
    assert len(small.faces) <= 500
    np.testing.assert_allclose(small.bounds, handle.bounds, atol=1e-3)
    with pytest.raises(MeshError, match=r"handle_left.*at least 4"):
        decimate(handle, 2)


def test_file_sha256():
    expected = "7a296617dfb6d7e6c6ccc0e6e4e053d037dde2978882426ec0b7f4911fcb6c86"
    assert file_sha256(KNOB_STL) == expected == hashlib.sha256(KNOB_STL.read_bytes()).hexdigest()
    with pytest.raises(MeshError, match=r"missing\.stl: cannot be read"):
        file_sha256(DATA / "missing.stl")


def test_repeated_node_names_are_numbered():
    from workbench.io.meshes import _unique_names

    assert _unique_names(["a_2", "a", "a", ""]) == ["a_2", "a", "a_3", "part"]
