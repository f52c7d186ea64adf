"""What the text of a STEP or IGES file says that the loader needs before or beside
OpenCASCADE: the length unit the file declares, and the names of a STEP's products.

OpenCASCADE applies a CAD file's own unit while it reads (cascadio hands a STEP over in
metres and an IGES in millimetres, whatever the file declares), so a layout cannot choose
the unit of a STEP or an IGES: it can only say the one the file declares. Checking that
needs the declared unit without running the reader (``workbench validate`` reads no
geometry), so it is read here from the text: the ``GLOBAL_UNIT_ASSIGNED_CONTEXT`` of a
STEP's representations (an ``SI_UNIT`` or a ``CONVERSION_BASED_UNIT`` such as the inch),
the unit flag of an IGES's Global section.

The tessellation cascadio hands over names each assembly node after its *instance*
(``Knob:1``, or the instance's id when it has no name) and each mesh after its product; a
sub-assembly's product name is not in it. So the products' names are read here from the
``NEXT_ASSEMBLY_USAGE_OCCURRENCE`` entities (an instance of a product in its parent) and the
``PRODUCT`` each leads to.

Plain regular expressions over bytes: no Qt, no VTK, no CAD library.
"""

from __future__ import annotations

import math
import pathlib
import re
from dataclasses import dataclass

from workbench.io.mesh_formats import UNITS_TO_M

# ---------------------------------------------------------------------------------------
# Units
# ---------------------------------------------------------------------------------------
_SI_PREFIXES = {
    b"$": 1.0, b".KILO.": 1e3, b".HECTO.": 1e2, b".DECA.": 1e1, b".DECI.": 1e-1,
    b".CENTI.": 1e-2, b".MILLI.": 1e-3, b".MICRO.": 1e-6, b".NANO.": 1e-9,
}  # fmt: skip
_UNIT_WORDS = {"mm": "millimetres", "cm": "centimetres", "m": "metres", "in": "inches"}


@dataclass(frozen=True)
class DeclaredUnit:
    """A length unit a CAD file declares: its size and how the file spells it."""

    metres: float
    spelled: str

    @property
    def name(self) -> str | None:
        """``"mm"``, ``"cm"``, ``"m"`` or ``"in"``, or None for a unit a layout cannot name
        (a foot, a micrometre)."""
        for name, metres in UNITS_TO_M.items():
            if math.isclose(self.metres, metres, rel_tol=1e-9):
                return name
        return None

    def describe(self) -> str:
        """As a person reads it: ``millimetres (SI_UNIT(.MILLI.,.METRE.))``."""
        name = self.name
        size = _UNIT_WORDS[name] if name else f"a unit of {self.metres:g} m"
        return f"{size} ({self.spelled})"


_NUMBER = re.compile(rb"\s*#(\d+)\s*=")
_REFERENCE = re.compile(rb"#(\d+)")
_UNIT_CONTEXT = re.compile(rb"GLOBAL_UNIT_ASSIGNED_CONTEXT\s*\(\s*\(([^)]*)\)")
_SI_UNIT = re.compile(rb"SI_UNIT\s*\(\s*(\$|\.[A-Z]+\.)\s*,\s*\.METRE\.\s*\)")
_CONVERSION = re.compile(rb"CONVERSION_BASED_UNIT\s*\(\s*'((?:[^']|'')*)'\s*,\s*#(\d+)\s*\)")
_MEASURE = re.compile(
    rb"LENGTH_MEASURE_WITH_UNIT\s*\(\s*(?:LENGTH_MEASURE|POSITIVE_LENGTH_MEASURE)\s*\(\s*"
    rb"([-+0-9.EeDd]+)\s*\)\s*,\s*#(\d+)\s*\)")


def _entities_with(data: bytes, keyword: bytes) -> dict[bytes, bytes]:
    """Entity number -> text of every entity whose text holds ``keyword``: found from the
    keyword's places, not by indexing the whole file (a 43 MB assembly of 2,800 parts has
    a unit context per part, and a million other entities)."""
    out: dict[bytes, bytes] = {}
    pos = data.find(keyword)
    while pos >= 0:
        start = data.rfind(b";", 0, pos) + 1
        end = data.find(b";", pos)
        if end < 0:
            break
        if number := _NUMBER.match(data, start):
            out[number.group(1)] = data[number.end():end]
        pos = data.find(keyword, end)
    return out


def _length_unit(text: bytes, units: dict[bytes, bytes], measures: dict[bytes, bytes],
                 depth: int = 0) -> DeclaredUnit | None:
    """The length unit entity ``text`` names, following a conversion to its base unit."""
    if si := _SI_UNIT.search(text):
        prefix = si.group(1)
        if prefix not in _SI_PREFIXES:
            return None
        return DeclaredUnit(_SI_PREFIXES[prefix], f"SI_UNIT({prefix.decode()},.METRE.)")
    conversion = _CONVERSION.search(text)
    measure = conversion and _MEASURE.search(measures.get(conversion.group(2), b""))
    base_text = measure and units.get(measure.group(2))
    base = base_text and depth < 4 and _length_unit(base_text, units, measures, depth + 1)
    if not base:
        return None
    try:
        factor = float(measure.group(1).replace(b"D", b"E").replace(b"d", b"e"))
    except ValueError:
        return None
    name = step_string(conversion.group(1))
    return DeclaredUnit(factor * base.metres, f"CONVERSION_BASED_UNIT('{name}')")


def step_declared_units(data: bytes) -> tuple[DeclaredUnit, ...]:
    """The length units a STEP's representation contexts declare, each once, in file order.

    One for nearly every file; a file whose parts were modelled in different units has
    several (OpenCASCADE reads each part in its own); none when the file states no length
    unit the reader would apply.
    """
    units = _entities_with(data, b"LENGTH_UNIT")
    measures = _entities_with(data, b"LENGTH_MEASURE_WITH_UNIT") if b"CONVERSION" in data else {}
    used = dict.fromkeys(n for context in _UNIT_CONTEXT.finditer(data)
                         for n in _REFERENCE.findall(context.group(1)) if n in units)
    found: dict[float, DeclaredUnit] = {}
    for number in used:
        if unit := _length_unit(units[number], units, measures):
            found.setdefault(round(unit.metres, 12), unit)
    return tuple(found.values())


#: IGES Global section unit flags (parameter 14) and their size in metres.
_IGES_FLAGS = {1: 0.0254, 2: 1e-3, 4: 0.3048, 5: 1609.344, 6: 1.0, 7: 1e3, 8: 2.54e-5,
               9: 1e-6, 10: 1e-2, 11: 2.54e-8}
#: Parameter 15's unit names, for flag 3 ("the unit named in parameter 15").
_IGES_NAMES = {"IN": 1, "INCH": 1, "MM": 2, "FT": 4, "MI": 5, "M": 6, "KM": 7, "MIL": 8,
               "UM": 9, "CM": 10, "UIN": 11}


_HOLLERITH = re.compile(r"\s*(\d+)H")


def _iges_parameters(text: str) -> list[str]:
    """The Global section's parameters, split at its own delimiters (parameters 1 and 2,
    ``,`` and ``;`` when left out), Hollerith strings (``4HINCH``) kept whole."""
    delimiter, end = ",", ";"
    params: list[str] = []
    i = 0
    while i < len(text):
        if hollerith := _HOLLERITH.match(text, i):
            start = hollerith.end()
            value, i = text[start:start + int(hollerith.group(1))], start + int(hollerith.group(1))
        else:
            j = i
            while j < len(text) and text[j] not in (delimiter, end):
                j += 1
            value, i = text[i:j].strip(), j
        params.append(value)
        if len(params) == 1 and value:
            delimiter = value
        elif len(params) == 2 and value:
            end = value
        while i < len(text) and text[i] not in (delimiter, end):
            i += 1
        if i >= len(text) or text[i] == end:
            break
        i += 1
    return params


def iges_declared_unit(path: pathlib.Path) -> DeclaredUnit | None:
    """The length unit of an IGES file's Global section (parameters 14 and 15), or None
    when it cannot be read."""
    try:
        with path.open("rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return None
    lines = head.decode("latin-1").splitlines()
    text = "".join(line[:72] for line in lines if len(line) >= 73 and line[72] == "G")
    params = _iges_parameters(text)
    if len(params) < 15:
        return None
    try:
        flag = int(float(params[13] or 1))  # the specification's default: inches
    except (ValueError, OverflowError):
        return None
    name = params[14].strip().upper()
    if flag == 3:
        flag = _IGES_NAMES.get(name, 0)
    if flag not in _IGES_FLAGS:
        return None
    return DeclaredUnit(_IGES_FLAGS[flag], f"IGES unit flag {params[13]}, {name or 'unnamed'}")


# ---------------------------------------------------------------------------------------
# Product names
# ---------------------------------------------------------------------------------------
_STEP_ESCAPE = re.compile(r"\\X2\\([0-9A-Fa-f]*)\\X0\\|\\X4\\([0-9A-Fa-f]*)\\X0\\"
                          r"|\\X\\([0-9A-Fa-f]{2})|\\S\\(.)|\\\\", re.S)


def _unescaped(match: re.Match) -> str:
    utf16, utf32, latin1, shifted = match.groups()
    try:
        if utf16 is not None:
            return bytes.fromhex(utf16).decode("utf-16-be", errors="replace")
        if utf32 is not None:
            return bytes.fromhex(utf32).decode("utf-32-be", errors="replace")
    except ValueError:  # an odd number of hex digits: the text as it is
        return match.group(0)
    if latin1 is not None:
        return chr(int(latin1, 16))
    if shifted is not None:
        return chr(ord(shifted) + 128)
    return "\\"


def step_string(raw: bytes) -> str:
    """A STEP string's text: doubled quotes and backslashes undone, ``\\X2\\...\\X0\\``
    (UTF-16), ``\\X4\\...\\X0\\`` (UTF-32), ``\\X\\hh`` (ISO 8859-1) and ``\\S\\c`` decoded,
    as OpenCASCADE decodes them for the names it hands over."""
    return _STEP_ESCAPE.sub(_unescaped, raw.decode("latin-1").replace("''", "'"))


_STRING = rb"'((?:[^']|'')*)'"


def _instances(data: bytes, entity: bytes, fields: bytes) -> dict[bytes, tuple[bytes, ...]]:
    """The groups of ``fields`` in every ``#n = <entity>(<fields>...``, by entity number
    ``n`` (simple instances only: these entities are never complex)."""
    pattern = re.compile(rb"#(\d+)\s*=\s*" + entity + rb"\s*\(\s*" + fields)
    return {m.group(1): m.groups()[1:] for m in pattern.finditer(data)}


def step_instance_products(data: bytes) -> dict[str, str]:
    """Instance name -> the name of the product it is an instance of, for every assembly
    usage (``NEXT_ASSEMBLY_USAGE_OCCURRENCE``) of a STEP whose name leads to one product.

    An instance without a name is keyed by its id, as OpenCASCADE then names its node; a
    product without a name is named by its id, as OpenCASCADE names its mesh. A name
    used for instances of different products is left out (the caller falls back to the
    instance name).
    """
    products = _instances(data, rb"PRODUCT", _STRING + rb"\s*,\s*" + _STRING)
    formations = _instances(data, rb"PRODUCT_DEFINITION_FORMATION\w*",
                            _STRING + rb"\s*,\s*" + _STRING + rb"\s*,\s*#(\d+)")
    definitions = _instances(data, rb"PRODUCT_DEFINITION(?:_WITH_ASSOCIATED_DOCUMENTS)?",
                             _STRING + rb"\s*,\s*" + _STRING + rb"\s*,\s*#(\d+)")
    usage = re.compile(rb"NEXT_ASSEMBLY_USAGE_OCCURRENCE\s*\(\s*" + _STRING + rb"\s*,\s*"
                       + _STRING + rb"\s*,\s*(?:" + _STRING + rb"|\$)\s*,\s*#(\d+)\s*,\s*#(\d+)")
    out: dict[str, str] = {}
    ambiguous: set[str] = set()
    for m in usage.finditer(data):
        definition = definitions.get(m.group(5))
        formation = definition and formations.get(definition[2])
        product = formation and products.get(formation[2])
        if not product:
            continue
        instance = step_string(m.group(2)) or step_string(m.group(1))
        name = step_string(product[1]) or step_string(product[0])
        if out.get(instance, name) != name:
            ambiguous.add(instance)
        out[instance] = name
    for instance in ambiguous:
        del out[instance]
    return out
