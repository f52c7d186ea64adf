"""Passes 0 and 1 of reading a layout or session file: the limits a schema is too slow or
too weak to check, then the JSON Schema, its errors as field paths
(:mod:`workbench.io.layout_file`)."""

from __future__ import annotations

import difflib
import json
import re
import sys
from collections.abc import Mapping
from decimal import Decimal
from typing import Any

from jsonschema import Draft202012Validator

from workbench.io._layout_base import _clip, _fmt_path, _PathT, _Refused, _Report
from workbench.io._layout_json import _not_text, _show
from workbench.io.layout_schema import (
    COUNT_LIMITS,
    DEPTH_LIMIT,
    DOCUMENT_VALUES_LIMIT,
    LAYOUT_SCHEMA,
    LAYOUT_VALUES_LIMIT,
    SESSION_SCHEMA,
)


# ---------------------------------------------------------------------------------------
# Pass 1: the JSON Schema, its errors as field paths
# ---------------------------------------------------------------------------------------
def _inlined(node: Any, defs: Mapping[str, Any]) -> Any:
    """The schema with every ``{"$ref": "#/$defs/name"}`` replaced by its definition (none
    refers to itself): the same rules, validated about twice as fast, since resolving a
    reference costs the validator more than the check it leads to."""
    if isinstance(node, dict):
        if set(node) == {"$ref"}:
            return _inlined(defs[node["$ref"].rsplit("/", 1)[1]], defs)
        return {k: _inlined(v, defs) for k, v in node.items() if k != "$defs"}
    if isinstance(node, list):
        return [_inlined(v, defs) for v in node]
    return node


_VALIDATORS = {
    "layout": Draft202012Validator(_inlined(LAYOUT_SCHEMA, LAYOUT_SCHEMA["$defs"])),
    "session": Draft202012Validator(_inlined(SESSION_SCHEMA, SESSION_SCHEMA["$defs"])),
}

_TYPE_WORDS = {
    "number": "a number", "integer": "a whole number", "string": "a string",
    "array": "a list", "object": "an object", "boolean": "true or false", "null": "null",
}  # fmt: skip


def _schema_problems(kind: str, doc: Any, report: _Report) -> list[_PathT]:
    """Add every schema error to ``report``; return the paths of the broken items."""
    broken: list[_PathT] = list(report.flagged)
    for err in _VALIDATORS[kind].iter_errors(doc):
        path = tuple(err.absolute_path)
        broken.append(path)
        for where, message in _describe(err, path):
            if where not in report.flagged:
                report.add(where, message)
    return broken


# ---------------------------------------------------------------------------------------
# Pass 0: the limits a schema is too slow or too weak to check (layout_schema, "Limits")
# ---------------------------------------------------------------------------------------
_FLOAT_MAX = Decimal(sys.float_info.max)


def _limit_problems(kind: str, doc: Mapping[str, Any], report: _Report) -> None:
    """Check, before the schema and cheaply, what would make it or the reader slow, deep or
    wrong: the counts of a layout's lists, the nesting and the number of values (the whole
    document refused); text that is not Unicode anywhere, keys too, and numbers of a
    session's results and view that no float holds (each a problem by its path).

    One pass, by type, with a path built only for a container or a problem: a 32 MB list of
    numbers in a session's results takes seconds, not minutes."""
    layout, prefix = (doc, ()) if kind == "layout" else (doc.get("layout"), ("layout",))
    if isinstance(layout, Mapping):
        for key, limit in COUNT_LIMITS.items():
            seq = layout.get(key)
            if isinstance(seq, list) and len(seq) > limit:
                raise _Refused(f"{_fmt_path((*prefix, key))}: {len(seq)} {key}, more than a "
                               f"layout may have (the limit is {limit})")
    values = everything = 0
    stack: list[tuple[Any, _PathT]] = [(doc, ())]
    while stack:
        value, path = stack.pop()
        if len(path) >= DEPTH_LIMIT:
            raise _Refused(f"is nested more than {DEPTH_LIMIT} levels deep (at "
                           f"{_clip(_fmt_path(path), 120)}), more than a workbench file is")
        everything += len(value)
        if everything > DOCUMENT_VALUES_LIMIT:
            raise _Refused(f"has more than {DOCUMENT_VALUES_LIMIT} values, more than a "
                           "workbench file holds")
        free = kind == "session" and path[:1] in (("results",), ("view",))
        if not free:
            values += len(value)
            if values > LAYOUT_VALUES_LIMIT:
                raise _Refused(f"has more than {LAYOUT_VALUES_LIMIT} values outside its results "
                               "and view, more than a layout at the limits of its lists "
                               f"({_count_limits()})")
        is_list = isinstance(value, list)
        for key, item in (enumerate(value) if is_list else value.items()):
            if not is_list and type(key) is str and not key.isascii() and (
                    why := _not_text(key)):
                report.add((*path, key), f"the key {why}")
                report.flagged.add((*path, key))
            t = type(item)
            if t is str:
                if not item.isascii() and (why := _not_text(item)):
                    report.add((*path, key), why)
                    report.flagged.add((*path, key))
            elif t is int or t is Decimal:
                big = _FLOAT_MAX if t is Decimal else sys.float_info.max  # int <= float: fast
                if not -big <= item <= big and (
                        free or (path == () and key in ("results", "view"))):
                    report.add((*path, key), "must be a number a float holds (|x| < 1.8e308), "
                                             f"got {_show(item)}")
                    report.flagged.add((*path, key))
            elif isinstance(item, dict | list):
                stack.append((item, (*path, key)))


def _count_limits() -> str:
    return ", ".join(f"{n} {key}" for key, n in COUNT_LIMITS.items())


def _first_repeated(items: list) -> Any:
    """The first item of a list that an earlier one equals (the one a uniqueItems error is
    about)."""
    for i, item in enumerate(items):
        if item in items[:i]:
            return item
    return None


def _describe(err, path: _PathT) -> list[tuple[_PathT, str]]:
    v, expected, inst, schema = err.validator, err.validator_value, err.instance, err.schema
    if v == "required":
        return [((*path, k), "missing (required)") for k in expected
                if isinstance(inst, dict) and k not in inst]
    if v == "additionalProperties":
        known = list(schema.get("properties", {}))
        out = []
        for key in inst:
            if key not in known:
                close = (difflib.get_close_matches(key, known, n=1, cutoff=0.6)
                         if len(key) <= 100 else [])  # difflib is slow on a long key
                hint = f"; did you mean {close[0]!r}?" if close else ""
                out.append(((*path, key), f"unknown field{hint}"))
        return out
    if v == "type":
        types = [expected] if isinstance(expected, str) else list(expected)
        words = " or ".join(_TYPE_WORDS.get(t, t) for t in types)
        return [(path, f"must be {words}, got {_show(inst)}")]
    if v == "enum":
        return [(path, f"must be one of {', '.join(map(str, expected))}, got {_show(inst)}")]
    if v == "const":
        return [(path, f"must be {_show(expected)}, got {_show(inst)}")]
    bounds = {"exclusiveMinimum": ">", "minimum": ">=", "exclusiveMaximum": "<",
              "maximum": "<="}
    if v in bounds:
        return [(path, f"must be {bounds[v]} {expected}, got {_show(inst)}")]
    if v in ("minItems", "maxItems"):
        lo, hi = schema.get("minItems"), schema.get("maxItems")
        want = f"exactly {lo}" if lo == hi else (f"at least {lo}" if v == "minItems"
                                                  else f"at most {hi}")
        noun = "item" if want.endswith(" 1") else "items"
        return [(path, f"must have {want} {noun}, got {len(inst)}")]
    if v == "uniqueItems":
        return [(path, f"names the same one twice: {_show(_first_repeated(inst))}")]
    if v == "minLength":
        return [(path, "must not be empty")]
    if v == "maxLength":
        return [(path, f"must be at most {expected} characters long, got {len(inst)}")]
    if v == "not" and isinstance(inst, str) and "pattern" in expected:
        found = re.search(expected["pattern"], inst)
        where = (f"; found {json.dumps(found.group())} at character {found.start()}"
                 if found else "")
        return [(path, f"must not contain {expected.get('description', 'that')}{where}")]
    if v == "pattern":
        what = schema.get("description", f"match the pattern {expected}")
        return [(path, f"must be {what}, got {_show(inst)}")]
    if v == "oneOf" and all(set(alt) == {"required"} for alt in expected):
        keys = [alt["required"][0] for alt in expected]
        present = [k for k in keys if isinstance(inst, dict) and k in inst]
        choice = ", ".join(keys[:-1]) + " or " + keys[-1]
        if not present:
            return [(path, f"give one of {choice}")]
        return [(path, f"give only one of {choice}, got {' and '.join(present)}")]
    return [(path, _clip(err.message, 200))]
