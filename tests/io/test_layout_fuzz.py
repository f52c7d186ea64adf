"""Fuzzing the layout and session readers: whatever the file holds, a clean answer.

The documents are the bundled sample layouts (``layouts/*.json``, their mesh paths made
absolute so that the mesh checks run) and sessions made from them with ``save_session`` (the
results of :func:`results_fixture.build_results`, a view), mutated: values replaced by random
JSON (huge integers, floats at and beyond every limit, text with lone surrogates and control
characters, nested containers, nulls), keys deleted and added, list items duplicated, and the
text itself damaged (cut short, a BOM, a literal JSON does not have, bytes that are not
UTF-8). The contract, from ``docs/layout-format.md``:

- :func:`check_file` never raises; :func:`validate_file`, :func:`load_layout`,
  :func:`load_session` and :func:`load_document` raise nothing but :class:`LayoutFileError`,
  whose message starts with the file and is printable UTF-8 text;
- what loads saves (``save_layout`` / ``save_session``), and loads back equal.

The mutator takes its choices from a :class:`Chooser`, so the same code serves hypothesis
here (a few hundred examples, derandomized) and ``tests/bench/fuzz_layouts.py`` (a long
seeded campaign that also runs the analysis on what loads).
"""

from __future__ import annotations

import copy
import json
import random
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from results_fixture import build_results

from workbench.io.layout_file import (
    LayoutFileError,
    Session,
    check_file,
    layout_from_dict,
    load_document,
    load_layout,
    load_session,
    save_layout,
    save_session,
    validate_file,
)
from workbench.io.layout_schema import (
    ANGLE_LIMIT_DEG,
    POSITION_LIMIT_MM,
    SIZE_LIMIT_MM,
)

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = sorted((ROOT / "layouts").glob("*.json"))


# ---------------------------------------------------------------------------------------
# Seeds: the samples and sessions made from them
# ---------------------------------------------------------------------------------------
def sample_documents() -> list[tuple[str, dict]]:
    """(name, layout document) of every bundled sample, mesh paths absolute."""
    out = []
    for path in SAMPLES:
        doc = json.loads(path.read_text("utf-8"))
        for mesh in doc.get("meshes", []):
            mesh["path"] = (path.parent / mesh["path"]).resolve().as_posix()
        out.append((path.stem, doc))
    return out


def seed_documents(folder: Path) -> list[tuple[str, dict]]:
    """The samples, and a session of each written by ``save_session`` into ``folder``."""
    seeds = sample_documents()
    sessions = []
    for name, doc in seeds:
        layout = layout_from_dict(doc, folder, source=name)
        target = folder / f"{name}.session.json"
        view = {"camera": {"position": [1.2, -1.5, 1.6], "focal_point": [0, 0.4, 1.0]},
                "selected": [layout.points[0].id] if layout.points else []}
        save_session(Session(layout, build_results(2), view), target)
        sessions.append((f"{name} session", json.loads(target.read_text("utf-8"))))
    return seeds + sessions


# ---------------------------------------------------------------------------------------
# The mutator
# ---------------------------------------------------------------------------------------
class Chooser:
    """Where the mutator's choices come from: a seeded ``random.Random``."""

    def __init__(self, rng: random.Random) -> None:
        self.rng = rng

    def index(self, n: int) -> int:
        """An integer in [0, n)."""
        return self.rng.randrange(n)

    def pick(self, seq):
        return seq[self.index(len(seq))]

    def chance(self, p: float) -> bool:
        return self.rng.random() < p


class HypothesisChooser(Chooser):
    """The choices drawn from hypothesis's ``data``, so that failures shrink."""

    def __init__(self, data) -> None:
        self.data = data

    def index(self, n: int) -> int:
        return self.data.draw(st.integers(0, n - 1))

    def chance(self, p: float) -> bool:
        return self.data.draw(st.integers(0, 999)) < p * 1000


#: Numbers at and around every limit, and the ones that broke the reader or the analysis.
EDGE_NUMBERS = [
    0, -0.0, 1, -1, 0.5, 1e-300, 5e-324, -5e-324, 1e-12, 1e-9, 2.2e-308,
    POSITION_LIMIT_MM, -POSITION_LIMIT_MM, POSITION_LIMIT_MM + 1e-9, 99_999.999999,
    SIZE_LIMIT_MM, SIZE_LIMIT_MM * (1 + 1e-15), ANGLE_LIMIT_DEG, -ANGLE_LIMIT_DEG, 3600.0001,
    1e6, 1e15, 2**53 + 1, 1.7976931348623157e308, -1.7976931348623157e308, 1e300, 1e308,
    10**400, -(10**400), 10**30, 1200, 2200, 2200.0000001, 1199.9999, 0.001,
]
#: Literal tokens spliced into the text: what json.dumps cannot write.
RAW_TOKENS = ["NaN", "Infinity", "-Infinity", "1e400", "-1e400", "1e99999999999999999999",
              "1e-99999999999999999999", "1e999999999", "1" * 4400, "0." + "3" * 5000,
              "2" + "0" * 4000, "1E+999999", "-0"]
TEXTS = ["", " ", "x", "\ud800", "a\udc80b", "\udfff", "\x00", "a\tb", "line\nbreak",
         "\x1b[2J", "\x7f", "\u0085", "é", "日本語", "\U0001f600", "  lead", "trail  ",
         "../../../../etc/passwd", "/dev/zero", "/proc/self/mem", "C:\\x.glb", "con", ".",
         "nul.glb", "a" * 1001, "b" * 5000, "__reduce__", "py/object", "$ref",
         "cylindrical", "both", "turn", "5F", "female", "box", "mm", "standing"]
KEYS = ["id", "label", "name", "kind", "primitive", "task", "left", "part", "hand",
        "grasp_mode", "centre_mm", "axis", "radius_mm", "length_mm", "size_mm", "rotation",
        "position_mm", "normal", "angle_deg", "distance_mm", "direction", "preset", "custom",
        "anthropometry", "posture", "heading_deg", "placement", "rotation_deg", "units",
        "path", "sha256", "mesh", "node", "format", "version", "results", "view", "layout",
        "\ud800", "x", ""]


def random_number(ch: Chooser) -> Any:
    kind = ch.index(4)
    if kind == 0:
        return ch.pick(EDGE_NUMBERS)
    if kind == 1:
        return (-1) ** ch.index(2) * 10 ** ch.index(420)  # up to 420 digits
    if kind == 2:
        return (ch.index(2_000_001) - 1_000_000) / 10 ** ch.index(6)
    return float(ch.pick([1e-300, 1.0, POSITION_LIMIT_MM, SIZE_LIMIT_MM, ANGLE_LIMIT_DEG,
                          1.7976931348623157e308])) * (1 + (ch.index(3) - 1) * 1e-12)


def random_value(ch: Chooser, depth: int = 0) -> Any:
    """A random JSON value (possibly deep) for the mutator to put somewhere."""
    kind = ch.index(9 if depth < 4 else 6)
    if kind == 0:
        return None
    if kind == 1:
        return ch.chance(0.5)
    if kind in (2, 3):
        return random_number(ch)
    if kind in (4, 5):
        return ch.pick(TEXTS) if ch.chance(0.8) else ch.pick(TEXTS) + ch.pick(TEXTS)
    if kind == 6:
        return [random_value(ch, depth + 1) for _ in range(ch.index(4))]
    if kind == 7:
        return {ch.pick(KEYS): random_value(ch, depth + 1) for _ in range(ch.index(4))}
    nested: Any = random_value(ch, 4)
    for _ in range(ch.pick([2, 10, 63, 64, 65, 200])):  # around the nesting limit
        nested = [nested]
    return nested


def nodes(value: Any, path: tuple = ()) -> list[tuple]:
    """Every path into the document (not the root)."""
    out = []
    children = (value.items() if isinstance(value, dict)
                else enumerate(value) if isinstance(value, list) else ())
    for key, child in children:
        out.append((*path, key))
        out.extend(nodes(child, (*path, key)))
    return out


def _parent(doc: Any, path: tuple) -> Any:
    for key in path[:-1]:
        doc = doc[key]
    return doc


def mutate_tree(doc: dict, ch: Chooser) -> dict:
    """The document with one to four random edits of its values and keys."""
    doc = copy.deepcopy(doc)
    if ch.chance(0.3):  # numbers only, at the edges: files that load, for the analysis
        numeric = [p for p in nodes(doc) if p[:1] not in (("results",), ("view",))
                   and type(_parent(doc, p)[p[-1]]) in (int, float)]
        for _ in range(1 + ch.index(3)):
            if numeric:
                path = ch.pick(numeric)
                _parent(doc, path)[path[-1]] = random_number(ch) if ch.chance(0.3) else (
                    ch.pick(EDGE_NUMBERS))
        return doc
    for _ in range(1 + ch.index(4)):
        paths = nodes(doc)
        if ch.chance(0.6):  # mostly the layout, not a session's free-form results and view
            paths = [p for p in paths if p[:1] not in (("results",), ("view",))]
        if not paths:
            break
        path = ch.pick(paths)
        parent, key = _parent(doc, path), path[-1]
        op = ch.index(10)
        if op <= 4:  # replace by random JSON
            parent[key] = random_value(ch)
        elif op == 5 and isinstance(parent[key], int | float) and not isinstance(
                parent[key], bool):  # a number at an edge
            parent[key] = ch.pick(EDGE_NUMBERS)
        elif op == 6:
            del parent[key]
        elif op == 7 and isinstance(parent[key], dict):
            parent[key][ch.pick(KEYS)] = random_value(ch)
        elif op == 8 and isinstance(parent, list):  # a duplicated item (ids, references)
            parent.insert(key, copy.deepcopy(parent[key]))
        elif op == 9 and isinstance(parent[key], list | dict) and parent[key]:
            parent[key] = [parent[key]] if ch.chance(0.5) else parent[key]
        else:
            parent[key] = random_value(ch)
    return doc


def to_bytes(doc: dict, ch: Chooser) -> bytes:
    """The document as file bytes, sometimes damaged as text."""
    text = json.dumps(doc, indent=ch.pick([None, 2]))  # ensure_ascii: "\ud800" as an escape
    op = ch.index(18)  # a third of the files damaged as text
    if op == 0:  # a literal json.dumps cannot write, in place of a number
        numbers = [i for i, c in enumerate(text) if c.isdigit() and text[i - 1] in " [:"]
        if numbers:
            i = ch.pick(numbers)
            j = i
            while j < len(text) and (text[j].isdigit() or text[j] in ".eE+-"):
                j += 1
            text = text[:i] + ch.pick(RAW_TOKENS) + text[j:]
    elif op == 1:  # cut short
        text = text[: ch.index(len(text) + 1)]
    elif op == 2:  # a duplicated key
        text = text.replace('"id": ', '"id": "dup", "id": ', 1)
    data = text.encode("utf-8")
    if op == 3:
        data = b"\xef\xbb\xbf" + data  # a BOM
    elif op == 4:  # a byte that is not UTF-8
        i = ch.index(len(data))
        data = data[:i] + bytes([0x80 + ch.index(0x80)]) + data[i + 1:]
    elif op == 5:
        data = text.encode("utf-16")
    return data


# ---------------------------------------------------------------------------------------
# The oracle
# ---------------------------------------------------------------------------------------
def _clean(message: str, path: Path) -> None:
    assert isinstance(message, str) and message, message
    message.encode("utf-8")  # printable: no lone surrogate reaches a terminal
    assert not any(ord(c) < 32 or 0x7F <= ord(c) <= 0x9F for c in message), repr(message)
    assert len(message) < 2000 + len(str(path)), message[:300]


def check_one(path: Path, again: Path, check_meshes: bool = True, every_reader: bool = True
              ) -> tuple[str, Any]:
    """Read ``path`` with :func:`check_file` and the loaders (all of them, or the one its
    kind calls for); save and reload what loads. Returns (outcome, document or first
    problem); raises AssertionError when a reader breaks the contract (module docstring)."""
    check = check_file(path, check_meshes)
    assert check.ok == (check.document is not None)
    for problem in check.problems + check.warnings:
        _clean(problem, path)
    if every_reader:
        assert validate_file(path, check_meshes) == list(check.problems)
        readers = [load_document, load_layout, load_session]
    else:
        readers = [load_session if check.kind == "session" else load_layout]
    for reader in readers:
        try:
            reader(path, check_meshes)
        except LayoutFileError as exc:
            assert str(exc).startswith(f"{path}: "), str(exc)[:200]
            assert exc.problems and all(isinstance(p, str) for p in exc.problems)
            _clean(str(exc), path)
    if not check.ok:
        return "refused", check.problems[0]
    if isinstance(check.document, Session):
        save_session(check.document, again)
    else:
        save_layout(check.document, again)
    back = load_document(again, check_meshes)
    assert back == check.document, "saved and loaded again, it differs"
    return "loaded", check.document


# ---------------------------------------------------------------------------------------
# The tests
# ---------------------------------------------------------------------------------------
class _Seeds(list):
    def __repr__(self) -> str:  # hypothesis prints the arguments of a failing example
        return f"<{len(self)} seed documents>"


@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> list[tuple[str, dict]]:
    return _Seeds(seed_documents(tmp_path_factory.mktemp("seeds")))


def test_the_seeds_load_and_round_trip(seeds, tmp_path):
    """The unmutated seeds are valid files (or the fuzz would test only refusals)."""
    assert len(seeds) == 2 * len(SAMPLES) >= 6
    for name, doc in seeds:
        path = tmp_path / "seed.json"
        path.write_text(json.dumps(doc), "utf-8")
        assert check_one(path, tmp_path / "again.json")[0] == "loaded", name


_FUZZ = settings(max_examples=200, derandomize=True, deadline=None, database=None,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                        HealthCheck.function_scoped_fixture])


@_FUZZ
@given(data=st.data())
def test_mutated_files_get_a_clean_answer(seeds, tmp_path, data):
    ch = HypothesisChooser(data)
    _, doc = ch.pick(seeds)
    path = tmp_path / "fuzz.json"
    path.write_bytes(to_bytes(mutate_tree(doc, ch), ch))
    check_one(path, tmp_path / "again.json", check_meshes=ch.chance(0.5), every_reader=False)


@_FUZZ
@given(data=st.data())
def test_layout_from_dict_gets_a_clean_answer(seeds, tmp_path, data):
    """The Python entry point: the same documents as dicts (Decimal-free, any type)."""
    ch = HypothesisChooser(data)
    _, doc = ch.pick(seeds[: len(SAMPLES)])
    doc = mutate_tree(doc, ch)
    try:
        layout = layout_from_dict(doc, tmp_path, source="fuzz")
    except LayoutFileError as exc:
        assert str(exc).startswith("fuzz: ")
        _clean(str(exc), Path("fuzz"))
        return
    save_layout(layout, tmp_path / "saved.json")
    assert load_layout(tmp_path / "saved.json", check_meshes=False) == layout


@pytest.mark.parametrize("case", [
    ("manikin 1e300 mm away", ("manikins", 0, "position_mm", 0), 1e300,
     "manikins[0].position_mm[0]: must be <= 100000, got 1e+300"),
    ("cylinder centre at 1e308 mm", ("points", 0, "primitive", "centre_mm", 2), -1e308,
     "points[0].primitive.centre_mm[2]: must be >= -100000, got -1e+308"),
    ("a 400-digit heading", ("manikins", 0, "heading_deg"), 10**400,
     "manikins[0].heading_deg: must be <= 3600, got a number of 401 digits"),
    ("a 400-digit axis component", ("points", 0, "primitive", "axis", 1), -(10**400),
     "points[0].primitive.axis[1]: must be >= -1000000, got a number of 401 digits"),
    ("a 400-digit placement angle", ("meshes", 0, "placement", "rotation_deg", 0), 10**400,
     "meshes[0].placement.rotation_deg[0]: must be <= 3600, got a number of 401 digits"),
    ("a 12 m radius", ("points", 0, "primitive", "radius_mm"), 12_000,
     "points[0].primitive.radius_mm: must be <= 10000, got 12000"),
    ("a lone surrogate in the name", ("name",), "\ud800",
     "name: is not valid text: a lone surrogate \\ud800 at character 0"),
    ("a lone surrogate in a part name", ("parts", 1, "name"), "ok\udc80",
     "parts[1].name: is not valid text: a lone surrogate \\udc80 at character 2"),
    ("an escape sequence in a label", ("points", 0, "label"), "a\x1b[2J",
     'points[0].label: must not contain a control character (tab, newline, escape...); '
     'found "\\u001b" at character 1'),
], ids=lambda case: case[0])
def test_the_testers_findings_are_refused_naming_field_and_limit(tmp_path, case):
    """The issue's reports, each now one problem naming its field and the limit."""
    _, where, value, message = case
    doc = copy.deepcopy(sample_documents()[SAMPLES.index(ROOT / "layouts" /
                                                         "operation_panel.json")][1])
    _parent(doc, where)[where[-1]] = value
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(doc), "utf-8")
    assert check_file(path).problems[0].startswith(message)
    with pytest.raises(LayoutFileError) as info:
        load_layout(path)
    assert str(info.value).startswith(f"{path}: {message}")


def _operation_panel() -> dict:
    return copy.deepcopy(dict(sample_documents())["operation_panel"])


def test_what_the_campaign_found_loads_saves_or_is_refused_briefly(tmp_path):
    """Found by tests/bench/fuzz_layouts.py: a mesh path with a 3000-character stem loaded
    but did not save (the writer named its mesh entry after the stem, past the id limit);
    references and versions of thousands of characters were quoted whole in the message."""
    doc = _operation_panel()
    doc["meshes"][0]["path"] = "a" * 3000 + ".glb"
    path = tmp_path / "long.json"
    path.write_text(json.dumps(doc), "utf-8")
    assert check_one(path, tmp_path / "again.json", check_meshes=False)[0] == "loaded"
    for where, value in ((("parts", 0, "mesh"), "b" * 999), (("points", 0, "part"), "c" * 999),
                         (("version",), 2 * 10**300)):
        doc = _operation_panel()
        _parent(doc, where)[where[-1]] = value
        path.write_text(json.dumps(doc), "utf-8")
        outcome, problem = check_one(path, tmp_path / "again.json", check_meshes=False)
        assert outcome == "refused" and len(problem) < 200, problem
