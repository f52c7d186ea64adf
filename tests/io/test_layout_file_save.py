"""Writing layout and session files: exact round trips, atomic saves that leave the old file
whole, and sessions with their results and view.

Reading and its refusals: ``test_layout_file.py``; versions and migrations:
``test_layout_file_versions.py``. Meshes are small trimesh exports written into ``tmp_path``
(``layout_fixture``, ``conftest``); nothing here reads /work/shared.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import stat

import numpy as np
import pytest
from jsonschema import Draft202012Validator
from layout_fixture import good_doc, listing, minimal_doc, write_json
from results_fixture import build_results

from workbench.core.primitives import Cylinder
from workbench.core.scene import InteractionPoint, Layout, MeshRef, Part, default_manikins
from workbench.io import layout_file as lf
from workbench.io.layout_file import (
    LAYOUT_FORMAT,
    SESSION_FORMAT,
    LayoutFileError,
    Session,
    layout_from_dict,
    layout_to_dict,
    load_layout,
    load_session,
    save_layout,
    save_session,
    validate_file,
)
from workbench.io.layout_schema import LAYOUT_SCHEMA, SESSION_SCHEMA


# ---------------------------------------------------------------------------------------
# Round trips
# ---------------------------------------------------------------------------------------
def test_save_and_load_round_trip_exactly(tmp_path, layout):
    path = tmp_path / "layouts" / "bench.json"
    path.parent.mkdir()
    save_layout(layout, path)
    loaded = load_layout(path)
    assert loaded == layout
    assert loaded.warnings == ()
    # Bit for bit where the model is exact (placements compare within 1e-12 by design).
    assert loaded.point("knob").primitive.centre[0] == 0.1 / 3
    assert loaded.part("body").mesh.placement[0, 3] == 0.1 + 0.2
    assert loaded.manikin("full").anthropometry == layout.manikin("full").anthropometry
    assert loaded.point("cap").left == layout.point("cap").left
    save_layout(loaded, tmp_path / "layouts" / "again.json")
    assert (tmp_path / "layouts" / "again.json").read_bytes() == path.read_bytes()


def test_the_file_is_in_millimetres_and_degrees_with_relative_posix_paths(tmp_path, layout):
    path = tmp_path / "layouts" / "bench.json"
    path.parent.mkdir()
    save_layout(layout, path)
    text = path.read_text(encoding="utf-8")
    doc = json.loads(text)
    assert doc["format"] == LAYOUT_FORMAT and doc["version"] == 3
    assert doc["units"] == {"length": "mm", "angle": "deg"}
    assert [m["path"] for m in doc["meshes"]] == ["../assets/panel.stl", "../assets/bottle.obj"]
    assert len(doc["meshes"]) == 2  # one entry per mesh file, shared by its parts
    placement = doc["meshes"][0]["placement"]
    assert placement["position_mm"] == [300.00000000000004, 450, 800]
    assert placement["rotation_deg"] == [10, -35.5, 123.25]  # short, as typed
    knob = doc["points"][0]["primitive"]
    assert knob["radius_mm"] == 17.5 and knob["length_mm"] == 20
    assert doc["points"][1]["task"] == {"kind": "push", "distance_mm": 12,
                                        "direction": [0.0, 0.0, -1.0]}
    by_id = {m["id"]: m for m in doc["manikins"]}
    assert by_id["5F"]["preset"] == "5F"
    assert by_id["tall"]["custom"] == {"stature_mm": 1930, "sex": "male",
                                       "name": "custom 1930 mm male"}
    assert by_id["full"]["anthropometry"]["upper_arm_mm"] == 371
    assert by_id["tall"]["heading_deg"] == -12.5 and by_id["tall"]["position_mm"][2] == 470
    assert "\u00e9" in text  # UTF-8, not \\u escapes
    assert '"centre_mm": [' in text  # vectors on one line, for people
    assert not validate_file(path)
    Draft202012Validator(LAYOUT_SCHEMA).validate(doc)


def test_a_loaded_layout_holds_absolute_paths_and_can_be_saved_anywhere(tmp_path, layout):
    first = tmp_path / "a" / "bench.json"
    first.parent.mkdir()
    save_layout(layout, first)
    loaded = load_layout(first)
    assert all(os.path.isabs(p.mesh.path) for p in loaded.parts)
    deeper = tmp_path / "b" / "c" / "bench.json"
    deeper.parent.mkdir(parents=True)
    save_layout(loaded, deeper)
    assert json.loads(deeper.read_text())["meshes"][0]["path"] == "../../assets/panel.stl"
    assert load_layout(deeper) == loaded


def test_relative_model_paths_are_written_as_given_and_the_tree_can_move(tmp_path, meshes):
    folder = tmp_path / "project"
    (folder / "layouts").mkdir(parents=True)
    shutil.copytree(meshes["panel"].parent, folder / "assets")
    ref = MeshRef("../assets/panel.stl", "mm")
    layout = Layout("rel", parts=[Part("p", "P", ref)])
    save_layout(layout, folder / "layouts" / "rel.json")
    assert json.loads((folder / "layouts" / "rel.json").read_text())["meshes"][0]["path"] == (
        "../assets/panel.stl")
    moved = tmp_path / "moved"
    shutil.move(folder, moved)
    loaded = load_layout(moved / "layouts" / "rel.json")
    assert loaded.part("p").mesh.path == (moved / "assets" / "panel.stl").as_posix()


def test_layout_to_dict_is_plain_json_and_reads_back(tmp_path, layout):
    """Through plain floats in mm the round trip is exact for metre values of up to 15
    significant digits (what people type) and within one rounding otherwise; the file path
    (save/load) is exact always."""
    doc = layout_to_dict(layout, tmp_path)
    again = layout_from_dict(json.loads(json.dumps(doc)), tmp_path)  # plain floats: JSON-able
    for a, b in zip(again.points, layout.points, strict=True):
        assert a.id == b.id and a.task == b.task and a.left == b.left
        for name, value in b.primitive.to_dict().items():
            if name != "kind":
                    assert np.allclose(a.primitive.to_dict()[name], value, rtol=1e-15, atol=0)
    assert again.parts == layout.parts
    for a, b in zip(again.manikins, layout.manikins, strict=True):
        assert (a.id, a.posture, a.heading_deg) == (b.id, b.posture, b.heading_deg)
        assert np.array_equal(a.position, b.position)
        for name, value in b.anthropometry.to_dict().items():
            got = getattr(a.anthropometry, name)
            assert got == value if isinstance(value, str) else got == pytest.approx(value,
                                                                                    rel=1e-15)
    typed = Layout("typed", points=[InteractionPoint(
        "k", "", Cylinder((0.1, 0.452, 1.0375), (0, 0, 1), 0.0125, 0.02), "cylindrical")],
        manikins=default_manikins(position=(0.0, -0.35, 0.0)))
    assert layout_from_dict(layout_to_dict(typed, tmp_path), tmp_path) == typed


def test_layout_from_dict_checks_and_names_its_source(tmp_path):
    with pytest.raises(LayoutFileError) as info:
        layout_from_dict(minimal_doc(name=5), tmp_path, source="builder")
    assert str(info.value) == "builder: name: must be a string, got 5"
    with pytest.raises(LayoutFileError, match=r"^<dict>: expected a JSON object"):
        layout_from_dict([1, 2], tmp_path)
    assert layout_from_dict(minimal_doc(), tmp_path) == Layout()


def test_a_minimal_file_gets_the_documented_defaults(tmp_path, meshes):
    path = write_json(meshes["panel"].parent / "min.json", good_doc())
    loaded = load_layout(path)
    point = loaded.point("k")
    assert point.hand == "either" and point.task is None and point.left is None
    assert loaded.part("body").mesh.placement.tolist() == np.eye(4).tolist()
    m = loaded.manikin("5F")
    assert (m.posture, m.position.tolist(), m.heading_deg) == ("standing", [0, 0, 0], 0.0)
    assert loaded.description == ""


# ---------------------------------------------------------------------------------------
# Atomic saves
# ---------------------------------------------------------------------------------------
def test_a_model_that_cannot_be_serialised_leaves_the_old_file(tmp_path, layout, saved):
    path, before, files = saved
    broken = layout.copy()
    point = broken.point("knob")
    object.__setattr__(point.primitive, "radius", float("nan"))  # behind the validation
    with pytest.raises(LayoutFileError) as info:
        save_layout(broken, path)
    assert str(info.value) == (f"{path}: cannot be saved: points[0].primitive.radius_mm: NaN is "
                               "not a JSON number (NaN or infinite)")
    assert path.read_bytes() == before and listing(tmp_path) == files
    with pytest.raises(LayoutFileError, match="expected a Layout, got dict"):
        save_layout({"name": "x"}, path)
    assert path.read_bytes() == before and listing(tmp_path) == files


def test_session_results_that_are_not_json_leave_the_old_file(tmp_path, layout):
    path = tmp_path / "s.json"
    save_session(Session(layout, {"ok": 1}), path)
    before, files = path.read_bytes(), listing(tmp_path)
    for results, where in [
        ({"points": [{"q": np.zeros(3)}]}, "results.points[0].q: a ndarray is not JSON"),
        ({"when": object()}, "results.when: a object is not JSON"),
        ({1: "a"}, "results: key 1 is not a string"),
        ({"x": float("inf")}, "results.x: inf is not a JSON number"),
        ({"s": "\ud800"}, "results.s: is not valid text: a lone surrogate \\ud800"),
    ]:
        with pytest.raises(LayoutFileError) as info:
            save_session(Session(layout, results), path)
        assert where in str(info.value)
        assert path.read_bytes() == before and listing(tmp_path) == files


@pytest.mark.parametrize("victim", ["write", "fsync", "replace", "fchmod"])
def test_an_os_error_during_the_write_leaves_the_old_file(tmp_path, layout, saved, monkeypatch,
                                                          victim):
    path, before, files = saved
    changed = layout.copy()
    changed.name = "changed"

    def fail(*args, **kwargs):
        raise OSError(28, "No space left on device")

    if victim == "write":
        real_fdopen = os.fdopen

        def fdopen(*args, **kwargs):
            f = real_fdopen(*args, **kwargs)
            f.write = fail
            return f

        monkeypatch.setattr(lf.os, "fdopen", fdopen)
    else:
        monkeypatch.setattr(lf.os, victim, fail)
    with pytest.raises(LayoutFileError) as info:
        save_layout(changed, path)
    assert str(info.value) == (f"{path}: cannot be written (No space left on device); the "
                               "previous file, if any, is unchanged")
    assert isinstance(info.value.__cause__, OSError)
    assert path.read_bytes() == before and listing(tmp_path) == files
    monkeypatch.undo()
    save_layout(changed, path)
    assert load_layout(path).name == "changed" and listing(tmp_path) == files


def test_an_interrupted_save_removes_its_temporary_file(tmp_path, layout, saved, monkeypatch):
    path, before, files = saved

    def interrupt(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(lf.os, "replace", interrupt)
    with pytest.raises(KeyboardInterrupt):
        save_layout(layout, path)
    assert path.read_bytes() == before and listing(tmp_path) == files


def test_save_errors_for_bad_targets(tmp_path, layout):
    with pytest.raises(LayoutFileError, match="cannot be written"):
        save_layout(layout, tmp_path / "no" / "such" / "folder.json")
    with pytest.raises(LayoutFileError, match="is a folder"):
        save_layout(layout, tmp_path)
    assert listing(tmp_path) == ["assets"]


def test_saving_keeps_the_file_mode_and_writes_through_a_symlink(tmp_path, layout, saved):
    path, _, _ = saved
    os.chmod(path, 0o640)
    save_layout(layout, path)
    assert stat.S_IMODE(os.stat(path).st_mode) == 0o640
    umask = os.umask(0o022)
    os.umask(umask)
    fresh = tmp_path / "fresh.json"
    save_layout(layout, fresh)
    assert stat.S_IMODE(os.stat(fresh).st_mode) == 0o666 & ~umask
    link = tmp_path / "link.json"
    link.symlink_to(path)
    changed = layout.copy()
    changed.name = "via the link"
    save_layout(changed, link)
    assert link.is_symlink() and load_layout(path).name == "via the link"


# ---------------------------------------------------------------------------------------
# Sessions
# ---------------------------------------------------------------------------------------
def test_sessions_round_trip_with_results_and_view(tmp_path, layout):
    results = build_results()
    results["cells"][0]["hands"][0]["swivel_deg"] = 0.1 + 0.2  # no rounding on the way
    view = {"camera": {"position": [1.0, -2.0, 1.5], "focal_point": [0, 0, 1]}, "selected": []}
    path = tmp_path / "sessions" / "s.json"
    path.parent.mkdir()
    session = Session(layout, results, view)
    save_session(session, path)
    loaded = load_session(path)
    assert loaded == session
    assert loaded.results["cells"][0]["hands"][0]["swivel_deg"] == 0.1 + 0.2
    doc = json.loads(path.read_text())
    assert doc["format"] == SESSION_FORMAT and doc["version"] == 1
    assert doc["layout"]["format"] == LAYOUT_FORMAT
    assert doc["layout"]["meshes"][0]["path"] == "../assets/panel.stl"  # from the session
    Draft202012Validator(SESSION_SCHEMA).validate(doc)
    assert Session(Layout()).view == {} and load_session(path).results is not None


@pytest.mark.parametrize("breakage, named", [
    (lambda r: r["cells"][1].pop("status"), r"cells\[1\] \(.*\)\.status: missing"),
    (lambda r: r["cells"][0]["hands"][0]["q_deg"].update(elbow_flexion="40"),
     r"cells\[0\] \(.*\)\.hands\[0\]\.q_deg\.elbow_flexion: "),
])
def test_a_session_with_broken_results_opens_its_layout_and_says_why(tmp_path, layout,
                                                                     breakage, named):
    """Results the format does not allow are not loaded, with a warning naming the field:
    the layout opens (the analysis can make the results again) instead of a table, a
    picture or a report failing on them later."""
    results = build_results()
    breakage(results)
    path = tmp_path / "s.json"
    save_session(Session(layout, results), path)
    loaded = load_session(path)
    assert loaded.layout == layout and loaded.results is None
    assert any(re.search(r"^results: " + named, w) and "not loaded" in w
               for w in loaded.layout.warnings), loaded.layout.warnings


@pytest.mark.parametrize("breakage, named", [
    (lambda r: r["cells"][0]["hands"][0].update(wrist_mm="b" * 5000),
     r"cells\[0\] \(.*\)\.hands\[0\]\.wrist_mm: expected \[x, y, z\] in mm, got 'bbb"),
    (lambda r: r["cells"][0].update(point="p" * 5000),
     r"cells\[0\]\.point: 'ppp[p.]*' is not one of the points"),
    (lambda r: r["cells"][0].update(manikin="\x1b[31m" + "m" * 3000),
     r"cells\[0\]\.manikin: '\\x1b\[31mmmm[m.]*' is not one of the manikins"),
])
def test_a_broken_results_warning_quotes_no_value_whole(tmp_path, layout, breakage, named):
    """The fuzz campaign's find (seed 12): a 5,000-character string where the results have
    a position made a 5,000-character warning. Values and ids are quoted short, escaped
    (no terminal escape reaches the screen), as the layout's own problems are."""
    results = build_results()
    breakage(results)
    path = tmp_path / "s.json"
    save_session(Session(layout, results), path)
    (warning,) = [w for w in load_session(path).layout.warnings if w.startswith("results: ")]
    assert re.search(r"^results: " + named, warning), warning[:300]
    assert len(warning) < 300 and warning.isprintable(), warning[:300]


def test_session_problems_are_prefixed_with_layout(tmp_path):
    doc = {"format": SESSION_FORMAT, "version": 1, "results": [1], "extra": 1,
           "layout": minimal_doc(points=[{"id": "p", "label": "", "grasp_mode": "hook",
                                          "primitive": {"kind": "sphere",
                                                        "centre_mm": [0, 0, 0],
                                                        "radius_mm": 0}}])}
    problems = validate_file(write_json(tmp_path / "s.json", doc))
    assert problems == [  # in the order of the file; unknown fields last
        "layout.points[0].grasp_mode: 'hook' does not suit a sphere; choose one of spherical, "
        "pad_to_pad",
        "layout.points[0].primitive.radius_mm: must be > 0, got 0",
        "results: must be an object or null, got a list",
        "extra: unknown field",
    ]
    doc["layout"]["version"] = 7
    with pytest.raises(LayoutFileError, match=r"s\.json: layout: version 7 is newer"):
        load_session(write_json(tmp_path / "s.json", doc))


def test_session_fields_are_checked():
    with pytest.raises(ValueError, match="results"):
        Session(Layout(), results=[1, 2])
    with pytest.raises(ValueError, match="layout"):
        Session({"name": "x"})
