"""The JSON of layout and session files: exact millimetre numbers, writing short arrays on one
line with every non-JSON value refused, and reading safely (:mod:`workbench.io.layout_file`)."""

from __future__ import annotations

import decimal
import json
import math
import os
import stat
import sys
from collections.abc import Mapping
from decimal import Decimal
from pathlib import Path
from typing import Any

import numpy as np

from workbench.io._layout_base import MAX_FILE_BYTES, _clip, _fmt_path, _PathT, _Refused


# ---------------------------------------------------------------------------------------
# Numbers: millimetres <-> metres without drift
# ---------------------------------------------------------------------------------------
def _decimal_of(value: Any) -> Decimal:
    if isinstance(value, Decimal):
        return value
    if isinstance(value, int | np.integer) and not isinstance(value, bool):
        return Decimal(int(value))
    return Decimal(repr(float(value) + 0.0))  # the shortest decimal that is this float


def _shift(d: Decimal, places: int) -> Decimal:
    """``d * 10**places``, exactly (no context rounding)."""
    if not d.is_finite():
        return d
    sign, digits, exponent = d.as_tuple()
    return Decimal((sign, digits, int(exponent) + places))


def _m_from_mm(value: Any) -> float:
    """File millimetres (int, float or the Decimal the reader parses) -> model metres."""
    return float(_shift(_decimal_of(value), -3)) + 0.0


def _mm_from_m(value: float) -> Decimal:
    """Model metres -> file millimetres, as an exact Decimal (non-finite stays non-finite, for
    the serialiser to refuse with the field's path)."""
    return _shift(_decimal_of(value), 3)


def _num(value: Any) -> float:
    """A unitless file number (axis component, angle) -> float; Decimal rounds correctly.

    An integer beyond a float's range (a 400-digit one) gives +-inf, as a Decimal does, for
    the bounds to refuse, rather than OverflowError."""
    try:
        return float(value) + 0.0
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def _plain(value: Any) -> Any:
    """Decimals -> floats, recursively: what Python callers expect of plain JSON data."""
    if isinstance(value, Decimal):
        return float(value)
    if isinstance(value, dict):
        return {k: v if type(v) in _PLAIN_SCALARS else _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):  # no call for a plain number: 16M of them in seconds
        return [v if type(v) in _PLAIN_SCALARS else _plain(v) for v in value]
    return value


_PLAIN_SCALARS = frozenset({int, float, str, bool, type(None)})


# ---------------------------------------------------------------------------------------
# Writing JSON: exact numbers, short arrays on one line, every non-JSON value refused
# ---------------------------------------------------------------------------------------
class _Unserialisable(Exception):
    def __init__(self, path: _PathT, problem: str) -> None:
        self.problem = f"{_fmt_path(path)}: {problem}" if path else problem
        super().__init__(self.problem)


_WIDE = decimal.Context(prec=200)


def _decimal_text(d: Decimal, path: _PathT) -> str:
    if not d.is_finite():
        raise _Unserialisable(path, f"{d} is not a JSON number (NaN or infinite)")
    n = d.normalize(_WIDE)
    if n.is_zero():
        return "0"
    return format(n, "f") if -7 <= n.adjusted() <= 20 else format(n, "e")


def _scalar_text(value: Any, path: _PathT) -> str | None:
    if value is None:
        return "null"
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        x = float(value)
        if not math.isfinite(x):
            raise _Unserialisable(path, f"{x} is not a JSON number (NaN or infinite)")
        return repr(x + 0.0)
    if isinstance(value, Decimal):
        return _decimal_text(value, path)
    if isinstance(value, str):
        if why := _not_text(value):
            raise _Unserialisable(path, why)
        return json.dumps(value, ensure_ascii=False)
    return None


def _emit(value: Any, depth: int, out: list[str], path: _PathT) -> None:
    text = _scalar_text(value, path)
    if text is not None:
        out.append(text)
        return
    pad, inner = "  " * depth, "  " * (depth + 1)
    if isinstance(value, Mapping):
        if not value:
            out.append("{}")
            return
        out.append("{\n")
        for i, (key, item) in enumerate(value.items()):
            if not isinstance(key, str):
                raise _Unserialisable(path, f"key {key!r} is not a string (JSON keys are)")
            if why := _not_text(key):
                raise _Unserialisable((*path, key), f"the key {why}")
            out.append(f"{inner}{json.dumps(key, ensure_ascii=False)}: ")
            _emit(item, depth + 1, out, (*path, key))
            out.append(",\n" if i < len(value) - 1 else "\n")
        out.append(pad + "}")
    elif isinstance(value, list | tuple):
        if not value:
            out.append("[]")
            return
        scalars = [_scalar_text(v, (*path, i)) for i, v in enumerate(value)]
        if all(s is not None for s in scalars) and sum(len(s) for s in scalars) < 80:
            out.append("[" + ", ".join(scalars) + "]")  # vectors and matrix rows: one line
            return
        out.append("[\n")
        for i, item in enumerate(value):
            out.append(inner)
            _emit(item, depth + 1, out, (*path, i))
            out.append(",\n" if i < len(value) - 1 else "\n")
        out.append(pad + "]")
    else:
        hint = "; convert it with .tolist()" if isinstance(value, np.ndarray) else ""
        raise _Unserialisable(
            path, f"a {type(value).__name__} is not JSON (dict, list, str, number, bool or "
                  f"None){hint}")


def _dumps(doc: Any) -> bytes:
    """The document as indented UTF-8 JSON; raises _Unserialisable naming the bad field."""
    out: list[str] = []
    try:
        _emit(doc, 0, out, ())
    except RecursionError:
        raise _Unserialisable((), "is nested too deeply to be written as JSON") from None
    try:
        return ("".join(out) + "\n").encode("utf-8")
    except UnicodeEncodeError as exc:
        raise _Unserialisable((), f"contains text that is not valid Unicode ({exc.reason})"
                              ) from None


# ---------------------------------------------------------------------------------------
# Reading JSON safely
# ---------------------------------------------------------------------------------------
class _DuplicateKey(Exception):
    pass


class _BadConstant(Exception):
    pass


class _BadNumber(Exception):
    pass


def _decimal_number(text: str) -> Decimal:
    """A JSON number with a fraction or an exponent, exactly. An exponent beyond what a
    Decimal holds (1e99999999999999999999) is refused, not raised as InvalidOperation."""
    try:
        return Decimal(text)
    except decimal.DecimalException:
        raise _BadNumber(text) from None


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def _no_constants(name: str) -> Any:
    raise _BadConstant(name)


def _parse(text: str) -> Any:
    """Strict JSON: numbers with a fraction or exponent as exact Decimals; NaN, Infinity and
    duplicate keys refused."""
    try:
        return json.loads(text, parse_float=_decimal_number, parse_constant=_no_constants,
                          object_pairs_hook=_unique_keys)
    except json.JSONDecodeError as exc:
        where = f"{exc.msg}: line {exc.lineno}, column {exc.colno}"
        if exc.pos >= len(text.rstrip()) or _unclosed(text):
            raise _Refused(f"is not valid JSON: it ends too early (truncated?): {where}"
                           ) from None
        raise _Refused(f"is not valid JSON: {where}") from None
    except _DuplicateKey as exc:
        raise _Refused(f"is not valid for the workbench: the key {_show(exc.args[0])} appears "
                       "twice in one object") from None
    except _BadConstant as exc:
        raise _Refused(f"is not valid JSON: {exc.args[0]} is not a JSON number") from None
    except _BadNumber as exc:
        raise _Refused(f"is not valid for the workbench: the number {_clip(exc.args[0])} is "
                       "too large to read") from None
    except RecursionError:
        raise _Refused("is nested too deeply to be a layout or session file") from None
    except ValueError as exc:  # an integer of more than 4300 digits (Python's own limit)
        if "integer string conversion" in str(exc):
            raise _Refused("is not valid for the workbench: it holds an integer of more than "
                           f"{sys.get_int_max_str_digits()} digits") from None
        raise _Refused(f"is not valid JSON: {exc}") from None


def _unclosed(text: str) -> bool:
    """True when the text ends inside a string or with an object or list still open: the
    signature of a file cut short (a crash mid-write by another program, a partial copy)."""
    depth, in_string, escaped = 0, False, False
    for c in text:
        if in_string:
            if escaped:
                escaped = False
            elif c == "\\":
                escaped = True
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
        elif c in "{[":
            depth += 1
        elif c in "}]":
            depth -= 1
    return in_string or depth > 0


def _read_document(path: Path) -> dict[str, Any]:
    """The file's top-level JSON object, or _Refused with one clear sentence."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise _Refused("no such file") from None
    except OSError as exc:
        raise _Refused(f"cannot be read ({exc.strerror or exc})") from None
    except ValueError:  # os.stat refuses a name with a NUL in it
        raise _Refused("is not a file name (it holds a NUL character)") from None
    if stat.S_ISDIR(info.st_mode):
        raise _Refused("is a folder, not a layout or session file")
    if not stat.S_ISREG(info.st_mode):  # a FIFO would block the reader forever
        raise _Refused("is not a regular file (a pipe or a device?)")
    if info.st_size > MAX_FILE_BYTES:
        raise _Refused(f"is too large for a layout or session file ({info.st_size} bytes; "
                       f"the limit is {MAX_FILE_BYTES})")
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise _Refused(f"cannot be read ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:  # it grew after the check
        raise _Refused(f"is too large for a layout or session file (over {MAX_FILE_BYTES} "
                       "bytes)")
    if not data.strip():
        raise _Refused("is empty")
    if data[:1] == b"\x80" and data[1:2] in (b"\x02", b"\x03", b"\x04", b"\x05"):
        raise _Refused("is a Python pickle, not JSON; the workbench reads JSON only and never "
                       "unpickles")
    for bom, encoding in ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
                          (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16")):
        if data.startswith(bom) and _looks_like_json(data, encoding):
            raise _Refused(f"is {encoding} text; the workbench reads UTF-8 JSON (save it as "
                           "UTF-8)")
    if b"\x00" in data:
        raise _Refused("is a binary file, not JSON")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _Refused(f"is not UTF-8 text, so not JSON (byte {exc.start})") from None
    doc = _parse(text)
    if not isinstance(doc, dict):
        raise _Refused(f"expected a JSON object at the top level, got {_kind_of(doc)}")
    return doc


def _looks_like_json(data: bytes, encoding: str) -> bool:
    """True when ``data`` is JSON in ``encoding`` (what Windows' Notepad calls "Unicode")."""
    try:
        return data.decode(encoding).lstrip("\ufeff \t\r\n")[:1] in ("{", "[")
    except UnicodeDecodeError:
        return False


def _kind_of(value: Any) -> str:
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    return "a number"


def _show(value: Any) -> str:
    """A value as the file shows it, short (a 4,000-digit number is not quoted whole)."""
    if isinstance(value, Decimal):
        if not value.is_finite():
            return str(value)
        if abs(value.adjusted()) > 20:  # beyond any context's exponent range, too
            return _clip(format(value, "e"))
        return _clip(_decimal_text(value, ()))
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, int):
        digits = len(str(abs(value))) if abs(value) < 10**4000 else 4000
        return repr(value) if digits <= 30 else f"a number of {digits} digits"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return repr(value) if len(value) <= 60 else repr(value[:57] + "...")
    return _kind_of(value)


def _not_text(text: str) -> str | None:
    """Why ``text`` is not Unicode (it holds a lone surrogate, which a file can spell as the
    escape ``"\\ud800"`` and UTF-8 cannot encode), or None when it is."""
    if text.isascii():
        return None
    try:
        text.encode("utf-8")
    except UnicodeEncodeError as exc:
        return (f"is not valid text: a lone surrogate {json.dumps(text[exc.start])[1:-1]} at "
                f"character {exc.start} (a half of a UTF-16 pair, which no character is)")
    return None
