"""Reading layout and session files: every problem by field path, one clear message for each
broken file, a clean answer whatever the content, and the limits (refused early, by field and
limit; whatever loads saves, whatever saves loads).

Writing and sessions: ``test_layout_file_save.py``; versions, migrations and the published
schemas: ``test_layout_file_versions.py``. Meshes are small trimesh exports written into
``tmp_path`` (``layout_fixture``, ``conftest``); nothing here reads /work/shared.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
from pathlib import Path

import pytest
from layout_fixture import good_doc, listing, minimal_doc, write_json

from workbench.core import anthropometry as anthro
from workbench.core.primitives import Cylinder
from workbench.core.scene import Layout
from workbench.io import _layout_base as layout_base
from workbench.io import layout_file as lf
from workbench.io.layout_file import (
    SESSION_FORMAT,
    LayoutFileError,
    Session,
    check_file,
    load_document,
    load_layout,
    load_session,
    save_layout,
    save_session,
    validate_file,
)
from workbench.io.layout_schema import (
    ANGLE_LIMIT_DEG,
    BODY_LIMIT_MM,
    COUNT_LIMITS,
    DEPTH_LIMIT,
    DESCRIPTION_LIMIT_CHARS,
    DIRECTION_LIMIT,
    DOCUMENT_VALUES_LIMIT,
    LAYOUT_SCHEMA,
    LAYOUT_VALUES_LIMIT,
    PATH_LIMIT_CHARS,
    POSITION_LIMIT_MM,
    SIZE_LIMIT_MM,
    TEXT_LIMIT_CHARS,
)

ROOT = Path(__file__).resolve().parents[2]


# ---------------------------------------------------------------------------------------
# Every problem, by field path
# ---------------------------------------------------------------------------------------
def test_every_problem_is_reported_by_field_path(tmp_path, meshes):
    doc = good_doc()
    doc["name"] = 3
    doc["meshes"].append({"id": "m", "path": "gone.stl", "units": "furlong"})
    doc["meshes"].append({"id": "lost", "path": "lost.stl", "units": "mm"})
    doc["parts"].append({"id": "lid", "name": "Lid", "mesh": "nowhere", "colour": "red"})
    doc["parts"].append({"id": "cover", "name": "Cover", "mesh": "lost"})
    cyl = {"kind": "cylinder", "centre_mm": [0, 0, 0], "axis": [0, 0, 1], "radius_mm": 10,
           "length_mm": 10}
    doc["points"] += [
        {"id": "a", "label": "A", "grasp_mode": "spherical",
         "primitive": {**cyl, "axis": [0, 0, 0], "radius_mm": -2}},
        {"id": "b", "label": "B", "grasp_mode": "cylindrical", "part": "zz",
         "primitive": {"kind": "sphere", "centre_mm": [0, 0], "radius": "abc"},
         "task": {"kind": "turn", "distance_mm": 3}},
        {"id": "b", "label": "B2", "grasp_mode": "cylindrical", "hand": "right",
         "primitive": cyl,
         "left": {"primitive": {"kind": "sphere", "centre_mm": [0, 0, 0], "radius_mm": 5},
                  "grasp_mode": "spherical", "part": "nowhere"}},
        {"id": "c", "label": "C", "grasp_mode": "cylindrical",
         "primitive": {**cyl, "radius_mm": "abc"}, "task": {"kind": "push", "angle_deg": 0}},
    ]
    doc["manikins"] += [
        {"id": "x", "preset": "5F", "custom": {"stature_mm": 1700, "sex": "male"}},
        {"id": "y"},
        {"id": "z", "custom": {"stature_mm": 17000, "sex": "m"}},
        {"id": "w", "preset": "50M", "heading_deg": "north", "posture": "lying"},
    ]
    path = write_json(meshes["panel"].parent / "bad.json", doc)
    problems = validate_file(path)
    expected = [
        "name: must be a string, got 3",
        "meshes[1].id: duplicate id 'm' (also meshes[0])",
        "meshes[1].units: must be one of mm, cm, m, in, got 'furlong'",
        "meshes[2].path: mesh file not found: lost.stl",
        "parts[1].mesh: no mesh with id 'nowhere'",
        "parts[1].colour: unknown field",
        "points[1].grasp_mode: 'spherical' does not suit a cylinder",
        "points[1].primitive.axis: must be a non-zero vector",
        "points[1].primitive.radius_mm: must be > 0, got -2",
        "points[2].part: no part with id 'zz'",
        "points[2].grasp_mode: 'cylindrical' does not suit a sphere",
        "points[2].primitive.centre_mm: must have exactly 3 items, got 2",
        "points[2].primitive.radius_mm: missing (required)",
        "points[2].primitive.radius: unknown field; did you mean 'radius_mm'?",
        "points[2].task.distance_mm: a turn has an angle, not a distance",
        "points[3].id: duplicate id 'b' (also points[2])",
        "points[3].left: a separate left-hand grasp needs hand 'both', got 'right'",
        "points[3].left.part: no part with id 'nowhere'",
        "points[4].primitive.radius_mm: must be a number, got 'abc'",
        "points[4].task.angle_deg: only a turn has an angle, not a push",
        "points[4].task.angle_deg: must be non-zero",
        "manikins[1]: give only one of preset, custom or anthropometry, got preset and custom",
        "manikins[2]: give one of preset, custom or anthropometry",
        "manikins[3].custom.stature_mm: must be <= 2200, got 17000",
        "manikins[3].custom.sex: must be one of female, male, got 'm'",
        "manikins[4].posture: must be one of standing, seated, got 'lying'",
        "manikins[4].heading_deg: must be a number, got 'north'",
    ]
    assert len(problems) == len(expected), problems  # each problem once, nothing echoed
    for got, want in zip(problems, expected, strict=True):  # in the order of the file
        assert got.startswith(want), (got, want)
    with pytest.raises(LayoutFileError) as info:
        load_layout(path)
    err = info.value
    assert err.path == str(path) and err.problems == problems
    assert str(err) == f"{path}: {problems[0]} (+{len(problems) - 1} more)"
    copy = pickle.loads(pickle.dumps(err))  # e.g. from a worker process
    assert (copy.path, copy.problems, str(copy)) == (err.path, err.problems, str(err))


def test_model_level_problems_are_named_as_the_file_names_them(tmp_path):
    """What only the model can find (a number too large for a float, a box rotation that is
    not one) is still reported at the file's field, in the file's units."""
    doc = good_doc()
    doc["points"][0]["primitive"]["length_mm"] = "HUGE"
    doc["points"].append({"id": "box", "label": "", "grasp_mode": "lateral_pinch",
                          "primitive": {"kind": "box", "centre_mm": [0, 0, 0],
                                        "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 2]],
                                        "size_mm": [10, 10, 10]}})
    path = tmp_path / "model.json"
    path.write_text(json.dumps(doc).replace('"HUGE"', "1e400"))
    problems = validate_file(path, check_meshes=False)
    assert problems == [
        "points[0].primitive.length_mm: must be <= 10000, got 1e+400",
        "points[1].primitive.rotation: must be orthonormal (a rotation matrix)",
    ]


def test_a_custom_anthropometry_that_is_inconsistent_is_refused(tmp_path):
    a = anthro.preset("50M").to_dict()
    body = {(k[:-2] + "_mm" if k.endswith("_m") else k): (v * 1000 if k.endswith("_m") else v)
            for k, v in a.items()}
    body["acromion_height_mm"] = 1800
    body["stature_mm"] = 1750
    doc = minimal_doc(manikins=[{"id": "odd", "anthropometry": body}])
    problems = validate_file(write_json(tmp_path / "a.json", doc))
    assert problems == [
        "manikins[0].anthropometry: acromion_height_m (1.8 m) must be less than stature_m "
        "(1.75 m)"]


# ---------------------------------------------------------------------------------------
# Broken files: one clear message each, naming the file
# ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"\x00\x01\x02garbage\xff\xfe\x00", "is a binary file, not JSON"),
        (b"\xff\xfe\xfa not utf-8 \xc3\x28", "is not UTF-8 text, so not JSON"),
        (b"this is not json", "is not valid JSON: Expecting value: line 1, column 1"),
        (b'{"format": "ergonomics-workbench-layout", "version": 1, "points": [{"id": "a"',
         "is not valid JSON: it ends too early (truncated?)"),
        (b'{"format": "ergonomics-workbench-layout", "version": 1, "name": "cut off',
         "is not valid JSON: it ends too early (truncated?)"),
        (b'{"format": "ergonomics-workbench-layout", "version": 4}',
         "version 4 is newer than this workbench reads (3); upgrade the workbench"),
        (b'{"format": "ergonomics-workbench-layout", "version": 0}',
         "version 0 is too old: this workbench reads layout files of version 3 and has no "
         "upgrade from version 0"),
        (b'{"format": "ergonomics-workbench-layout", "version": "1"}',
         "version: must be a whole number >= 0, got '1'"),
        (b'{"format": "ergonomics-workbench-layout"}', "version: missing"),
        (b'{"format": "some-other-tool", "version": 1}',
         "format 'some-other-tool' is not one this workbench reads"),
        (b'{"version": 1}', 'has no "format", so it is not a workbench layout or session file'),
        (b"[1, 2, 3]", "expected a JSON object at the top level, got a list"),
        (b'"just a string"', "expected a JSON object at the top level, got a string"),
        (b"", "is empty"),
        (b"  \n ", "is empty"),
        (b'{"format": "ergonomics-workbench-layout", "version": 1, "x": NaN}',
         "is not valid JSON: NaN is not a JSON number"),
        (b'{"format": "ergonomics-workbench-layout", "format": "x"}',
         "is not valid for the workbench: the key 'format' appears twice in one object"),
        (b"[" * 100_000 + b"]" * 100_000, "is nested too deeply"),
        (b'{"v": ' + b"1" * 5000 + b"}",
         "is not valid for the workbench: it holds an integer of more than 4300 digits"),
        (b'{"v": 1e99999999999999999999}',
         "is not valid for the workbench: the number 1e99999999999999999999 is too large"),
        ('{"format": "ergonomics-workbench-layout", "version": 1}'.encode("utf-16"),
         "is UTF-16 text; the workbench reads UTF-8 JSON (save it as UTF-8)"),
        (b'{"format": "ergonomics-workbench-layout", "version": 1, "units": '
         + b"[" * 70 + b"]" * 70 + b"}",
         "is nested more than 64 levels deep (at units[0][0]"),
    ],
)
def test_broken_files_give_one_clear_message(tmp_path, content, message):
    path = tmp_path / "broken.json"
    path.write_bytes(content)
    with pytest.raises(LayoutFileError) as info:
        load_document(path)
    assert str(info.value).startswith(f"{path}: {message}")
    assert info.value.problems[0].startswith(message)
    assert validate_file(path)[0].startswith(message)


def test_wrong_type_and_missing_mesh_are_named(tmp_path, meshes):
    doc = good_doc()
    doc["points"][0]["primitive"]["radius_mm"] = "abc"
    path = write_json(meshes["panel"].parent / "type.json", doc)
    with pytest.raises(LayoutFileError) as info:
        load_layout(path)
    assert str(info.value) == (
        f"{path}: points[0].primitive.radius_mm: must be a number, got 'abc'")
    missing = write_json(tmp_path / "missing.json", good_doc("../nowhere/panel.stl"))
    with pytest.raises(LayoutFileError) as info:
        load_layout(missing)
    looked = (tmp_path.parent / "nowhere" / "panel.stl").as_posix()
    assert str(info.value) == (f"{missing}: meshes[0].path: mesh file not found: "
                               f"../nowhere/panel.stl (looked for {looked})")
    assert load_layout(missing, check_meshes=False).part("body").mesh.path == looked


def test_files_that_are_not_files(tmp_path):
    with pytest.raises(LayoutFileError, match="no such file"):
        load_layout(tmp_path / "absent.json")
    with pytest.raises(LayoutFileError, match="is a folder"):
        load_layout(tmp_path)
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    with pytest.raises(LayoutFileError, match="not a regular file"):  # and no hang
        load_layout(fifo)


def test_the_wrong_kind_of_file_is_named(tmp_path, layout):
    save_session(Session(layout), tmp_path / "s.json")
    save_layout(layout, tmp_path / "l.json")
    with pytest.raises(LayoutFileError, match="is a session file, not a layout file"):
        load_layout(tmp_path / "s.json")
    with pytest.raises(LayoutFileError, match="is a layout file, not a session file"):
        load_session(tmp_path / "l.json")
    assert isinstance(load_document(tmp_path / "s.json"), Session)
    assert isinstance(load_document(tmp_path / "l.json"), Layout)


def test_loading_never_executes_code(tmp_path):
    marker = tmp_path / "pwned"

    class Evil:
        def __reduce__(self):
            return (Path.touch, (marker,))

    pickled = tmp_path / "evil.json"
    pickled.write_bytes(pickle.dumps(Evil()))
    with pytest.raises(LayoutFileError, match="is a Python pickle, not JSON"):
        load_document(pickled)
    for protocol, message in ((0, "is not valid JSON"), (1, "is a binary file, not JSON")):
        pickled.write_bytes(pickle.dumps(Evil(), protocol=protocol))  # the old protocols
        with pytest.raises(LayoutFileError, match=message):
            load_document(pickled)
    sneaky = minimal_doc(
        __reduce__=["os.system", [f"touch {marker}"]],
        points=[{"py/object": "os.system", "id": "p", "label": "", "grasp_mode": "hook",
                 "primitive": {"kind": "sphere", "__class__": "subprocess.Popen",
                               "centre_mm": [0, 0, 0], "radius_mm": 1}}],
        name={"$eval": "__import__('os').system('touch pwned')"},
    )
    problems = validate_file(write_json(tmp_path / "sneaky.json", sneaky))
    assert "__reduce__: unknown field" in problems
    assert "points[0].py/object: unknown field" in problems
    assert "points[0].primitive.__class__: unknown field" in problems
    assert "name: must be a string, got an object" in problems
    assert not marker.exists()


def test_a_changed_mesh_is_a_warning_not_a_problem(tmp_path, layout, meshes):
    path = tmp_path / "bench.json"
    save_layout(layout, path)
    with open(meshes["panel"], "ab") as f:
        f.write(b"\n")  # the CAD file was revised
    loaded = load_layout(path)
    assert loaded == layout
    assert loaded.warnings == (
        "meshes[0].path: assets/panel.stl has changed since the layout recorded it (its "
        "SHA-256 differs); check the parts and points on it",)
    check = check_file(path)
    assert check.ok and check.warnings == loaded.warnings
    assert load_layout(path, check_meshes=False).warnings == ()


def test_an_unused_mesh_is_a_warning(tmp_path, meshes):
    doc = good_doc()
    doc["meshes"].append({"id": "spare", "path": "panel.stl", "units": "mm"})
    check = check_file(write_json(meshes["panel"].parent / "spare.json", doc))
    assert check.ok and check.warnings == (
        "meshes[1]: mesh 'spare' is used by no part; it is dropped when the layout is saved",)


# ---------------------------------------------------------------------------------------
# Robustness: whatever the content, a clean answer
# ---------------------------------------------------------------------------------------
_WRONG = [None, True, 0, -1, 1e308, "", "x", [], [0, 0, 0], [1, "a", None], {}, {"kind": "box"},
          [[1, 0, 0], [0, 1, 0]], "cylindrical", "both"]


def _nodes(value, path=()):
    if path:
        yield path
    children = (value.items() if isinstance(value, dict)
                else enumerate(value) if isinstance(value, list) else ())
    for key, child in children:
        yield from _nodes(child, (*path, key))


def test_mutated_documents_never_crash_the_reader(tmp_path, layout):
    """A seeded fuzz (the full run of 24,000 was clean): any node of a valid layout or
    session replaced by a value of the wrong kind, or deleted, gives problems or a layout
    that saves and reloads equal; never an exception."""
    import random

    save_layout(layout, tmp_path / "l.json")
    save_session(Session(layout, {"a": [1, 2]}, {"v": 1}), tmp_path / "s.json")
    docs = [json.loads((tmp_path / name).read_text()) for name in ("l.json", "s.json")]
    rng = random.Random(20240601)
    for _ in range(300):
        doc = json.loads(json.dumps(rng.choice(docs)))
        for _ in range(rng.randint(1, 3)):
            path = rng.choice(list(_nodes(doc)))
            parent = doc
            for key in path[:-1]:
                parent = parent[key]
            if rng.random() < 0.8:
                parent[path[-1]] = json.loads(json.dumps(rng.choice(_WRONG)))
            else:
                del parent[path[-1]]
            if not list(_nodes(doc)):
                break
        path = write_json(tmp_path / "fuzz.json", doc)
        check = check_file(path)
        assert check.ok == (check.document is not None)
        if check.ok:
            again = tmp_path / "again.json"
            if isinstance(check.document, Session):
                save_session(check.document, again)
            else:
                save_layout(check.document, again)
            assert load_document(again) == check.document


# ---------------------------------------------------------------------------------------
# Limits: refused early, by field and limit; whatever loads saves, whatever saves loads
# ---------------------------------------------------------------------------------------
def _patch_everywhere(monkeypatch, name: str, value) -> None:
    """Set ``name`` in every module of the layout-file reader that has it (each imports the
    names it uses)."""
    from workbench.io import _layout_checks, _layout_json, _layout_reader, _layout_writer

    for module in (lf, layout_base, _layout_checks, _layout_json, _layout_reader,
                   _layout_writer):
        if hasattr(module, name):
            monkeypatch.setattr(module, name, value)


def _forbid(monkeypatch, name: str) -> None:
    def expensive(*args, **kwargs):
        raise AssertionError(f"{name} ran on a file that the limits refuse")

    _patch_everywhere(monkeypatch, name, expensive)


def test_a_file_over_the_size_limit_is_refused_unparsed(tmp_path, monkeypatch):
    path = write_json(tmp_path / "big.json", good_doc())
    _patch_everywhere(monkeypatch, "MAX_FILE_BYTES", path.stat().st_size - 1)
    _forbid(monkeypatch, "_parse")
    assert check_file(path).problems == (
        f"is too large for a layout or session file ({path.stat().st_size} bytes; the limit "
        f"is {path.stat().st_size - 1})",)


@pytest.mark.parametrize("key", list(COUNT_LIMITS))
def test_too_many_items_are_refused_before_the_schema(tmp_path, monkeypatch, key):
    n = COUNT_LIMITS[key] + 1
    doc = minimal_doc(**{key: [{}] * n})
    path = write_json(tmp_path / "many.json", doc)
    _forbid(monkeypatch, "_schema_problems")
    assert validate_file(path) == [
        f"{key}: {n} {key}, more than a layout may have (the limit is {COUNT_LIMITS[key]})"]
    session = write_json(tmp_path / "s.json", {"format": SESSION_FORMAT, "version": 1,
                                               "layout": doc})
    assert validate_file(session)[0].startswith(f"layout.{key}: {n} {key}, more than")


def test_too_many_values_are_refused_before_the_schema(tmp_path, monkeypatch):
    doc = good_doc()
    doc["points"][0]["primitive"]["centre_mm"] = [0] * LAYOUT_VALUES_LIMIT
    path = write_json(tmp_path / "values.json", doc)
    _forbid(monkeypatch, "_schema_problems")
    assert validate_file(path) == [
        f"has more than {LAYOUT_VALUES_LIMIT} values outside its results and view, more than a "
        "layout at the limits of its lists (1000 meshes, 5000 parts, 1000 points, 100 manikins)"]


def test_a_session_of_too_many_values_is_refused_before_the_schema(tmp_path, monkeypatch):
    doc = {"format": SESSION_FORMAT, "version": 1, "layout": minimal_doc(),
           "results": {"a": [0] * DOCUMENT_VALUES_LIMIT}}
    path = write_json(tmp_path / "zeros.json", doc)
    _forbid(monkeypatch, "_schema_problems")
    assert validate_file(path) == [
        f"has more than {DOCUMENT_VALUES_LIMIT} values, more than a workbench file holds"]


def test_a_deep_view_is_refused_at_load_not_at_save(tmp_path, layout):
    """A session whose view nests past the limit cannot be opened, and none is written."""
    deep: object = 1
    for _ in range(DEPTH_LIMIT - 1):  # in the session object and its view: 1 level too deep
        deep = [deep]
    with pytest.raises(LayoutFileError) as info:
        save_session(Session(layout, None, {"v": deep}), tmp_path / "s.json")
    assert f"cannot be saved: is nested more than {DEPTH_LIMIT} levels deep (at view.v[0]" in str(
        info.value)
    assert not (tmp_path / "s.json").exists()
    save_session(Session(layout, None, {"v": deep[0]}), tmp_path / "s.json")  # at the limit
    assert load_session(tmp_path / "s.json").view == {"v": deep[0]}


@pytest.mark.parametrize(("where", "value", "message"), [
    (("points", 0, "primitive", "centre_mm", 0), POSITION_LIMIT_MM + 0.001,
     f"points[0].primitive.centre_mm[0]: must be <= {POSITION_LIMIT_MM}, got 100000.001"),
    (("manikins", 0, "position_mm"), [0, 0, -1e300],
     f"manikins[0].position_mm[2]: must be >= -{POSITION_LIMIT_MM}, got -1e+300"),
    (("meshes", 0, "placement"), {"position_mm": [0, 0, 1e308]},
     "meshes[0].placement.position_mm[2]: must be <= 100000, got 1e+308"),
    (("points", 0, "primitive", "length_mm"), SIZE_LIMIT_MM + 1,
     f"points[0].primitive.length_mm: must be <= {SIZE_LIMIT_MM}, got 10001"),
    (("points", 0, "task"), {"kind": "push", "distance_mm": 1e200},
     "points[0].task.distance_mm: must be <= 10000, got 1e+200"),
    (("points", 0, "task"), {"kind": "turn", "angle_deg": -(10**400)},
     f"points[0].task.angle_deg: must be >= -{ANGLE_LIMIT_DEG}, got a number of 401 digits"),
    (("points", 0, "task"), {"kind": "turn", "direction": [10**400, 0, 0]},
     f"points[0].task.direction[0]: must be <= {DIRECTION_LIMIT}, got a number of 401 digits"),
    (("manikins", 0, "heading_deg"), 3601, "manikins[0].heading_deg: must be <= 3600, got 3601"),
    (("points", 0, "label"), "x" * (TEXT_LIMIT_CHARS + 1),
     f"points[0].label: must be at most {TEXT_LIMIT_CHARS} characters long, got 1001"),
    (("description",), "x" * (DESCRIPTION_LIMIT_CHARS + 1),
     f"description: must be at most {DESCRIPTION_LIMIT_CHARS} characters long, got 100001"),
    (("meshes", 0, "path"), "p" * (PATH_LIMIT_CHARS + 1),
     f"meshes[0].path: must be at most {PATH_LIMIT_CHARS} characters long, got 4097"),
    (("parts", 0, "name"), "tab\there",
     'parts[0].name: must not contain a control character (tab, newline, escape...); found '
     '"\\t" at character 3'),
    (("points", 0, "id"), "k\n",
     'points[0].id: must not contain a control character (tab, newline, escape...); found '
     '"\\n" at character 1'),
    (("meshes", 0, "path"), "panel\u0000.stl",
     'meshes[0].path: must not contain a control character (tab, newline, escape...); found '
     '"\\u0000" at character 5'),
    (("description",), "ok\n\tso far\x1b[2J",
     "description: must not contain a control character other than a tab or a line break; "
     'found "\\u001b" at character 10'),
    (("points", 0, "label"), "Kn\udc80b",
     "points[0].label: is not valid text: a lone surrogate \\udc80 at character 2"),
])
def test_values_beyond_the_limits_are_refused_naming_field_and_limit(tmp_path, meshes, where,
                                                                      value, message):
    doc = good_doc(meshes["panel"].as_posix())
    target = doc
    for key in where[:-1]:
        target = target[key]
    target[where[-1]] = value
    path = tmp_path / "limit.json"
    path.write_text(json.dumps(doc), "utf-8")  # surrogates as escapes, as a file has them
    problems = validate_file(path)
    assert len(problems) == 1 and problems[0].startswith(message), problems


def test_a_description_may_span_lines_and_a_body_is_bounded(tmp_path, meshes):
    doc = good_doc(meshes["panel"].as_posix())
    doc["description"] = "first line\n\tsecond line"
    a = anthro.preset("50M").to_dict()
    body = {(k[:-2] + "_mm" if k.endswith("_m") else k): (v * 1000 if k.endswith("_m") else v)
            for k, v in a.items()}
    doc["manikins"].append({"id": "odd", "anthropometry": dict(body, forearm_mm=1e300)})
    problems = validate_file(write_json(tmp_path / "d.json", doc))
    assert problems == [f"manikins[1].anthropometry.forearm_mm: must be <= {BODY_LIMIT_MM}, "
                        "got 1e+300"]


def test_a_key_that_is_not_text_is_named_escaped(tmp_path, layout):
    path = tmp_path / "s.json"
    save_session(Session(layout, None, {"ok": 1}), path)
    path.write_text(path.read_text("utf-8").replace('"ok"', '"\\ud800"'), "utf-8")
    assert validate_file(path) == [
        'view["\\ud800"]: the key is not valid text: a lone surrogate \\ud800 at character 0 '
        "(a half of a UTF-16 pair, which no character is)"]


@pytest.mark.parametrize(("edit", "message"), [
    (lambda p: dataclasses.replace(p, label="tab\there"),
     'points[0].label: must not contain a control character'),
    (lambda p: dataclasses.replace(p, label="\ud800"),
     "points[0].label: is not valid text: a lone surrogate \\ud800"),
    (lambda p: dataclasses.replace(p, primitive=Cylinder([0, 0.4, 1], [0, -1, 0], 12.0, 0.02)),
     f"points[0].primitive.radius_mm: must be <= {SIZE_LIMIT_MM}, got 12000"),
])
def test_saving_refuses_what_loading_would_and_names_it(tmp_path, layout, saved, edit, message):
    """A model the file would not hold (the model allows a 12 m radius; the file does not) is
    refused before a byte is written, naming the field: whatever saves, loads."""
    path, before, files = saved
    broken = layout.copy()
    broken.replace_point(edit(broken.points[0]))
    with pytest.raises(LayoutFileError) as info:
        save_layout(broken, path)
    assert str(info.value).startswith(f"{path}: cannot be saved: {message}")
    assert path.read_bytes() == before and listing(tmp_path) == files


def test_a_file_that_would_be_too_large_is_not_written(tmp_path, layout, saved, monkeypatch):
    path, before, files = saved
    _patch_everywhere(monkeypatch, "MAX_FILE_BYTES", 1000)
    with pytest.raises(LayoutFileError, match=r"cannot be saved: it would be \d+ bytes, more "
                                              r"than a session file may be \(1000,"):
        save_session(Session(layout, {"big": "x" * 2000}), path)
    assert path.read_bytes() == before and listing(tmp_path) == files


def test_the_limits_are_in_the_published_schema_and_the_format_page():
    """The validator is the schema, so they agree; the page states the same numbers."""
    defs = LAYOUT_SCHEMA["$defs"]
    assert defs["position_mm"]["items"]["maximum"] == POSITION_LIMIT_MM
    assert defs["primitive"]["allOf"][0]["then"]["properties"]["radius_mm"]["maximum"] == (
        SIZE_LIMIT_MM)
    assert defs["manikin"]["properties"]["heading_deg"]["minimum"] == -ANGLE_LIMIT_DEG
    assert LAYOUT_SCHEMA["properties"]["points"]["maxItems"] == COUNT_LIMITS["points"]
    page = (ROOT / "docs" / "layout-format.md").read_text("utf-8")
    limits = page.split("## Limits", 1)[1].split("\n## ", 1)[0]
    for value in (POSITION_LIMIT_MM, SIZE_LIMIT_MM, ANGLE_LIMIT_DEG, DIRECTION_LIMIT,
                  BODY_LIMIT_MM, TEXT_LIMIT_CHARS, DESCRIPTION_LIMIT_CHARS, PATH_LIMIT_CHARS,
                  LAYOUT_VALUES_LIMIT, DOCUMENT_VALUES_LIMIT, DEPTH_LIMIT, *COUNT_LIMITS.values(),
                  lf.MAX_FILE_BYTES // 2**20):
        assert f"{value:,}" in limits or f"{value}" in limits, value


@pytest.mark.parametrize("node, shown", [
    (["Body 1", "Lid", "Body 1"], "'Body 1'"),
    ([1.5, 1.5], "1.5"),  # the fuzz campaign's find (seed 12): a TypeError from json.dumps
    ([{"a": 1}, {"a": 1}], "an object"),
])
def test_a_node_listed_twice_is_named_whatever_it_holds(tmp_path, node, shown):
    doc = good_doc()
    doc["parts"][0]["node"] = node
    problems = check_file(write_json(tmp_path / "twice.json", doc), False).problems
    assert f"parts[0].node: names the same one twice: {shown}" in problems, problems
    with pytest.raises(LayoutFileError, match="names the same one twice"):
        load_layout(tmp_path / "twice.json", False)
