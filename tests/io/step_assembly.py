"""STEP AP214 assemblies of box solids, written as text for the tests: the shapes a designer's
CAD exports, made without a CAD kernel (none is installed beside cascadio's reader).

What varies is what the STEP tests are about: the assembly tree (products, sub-assemblies,
several instances of one product, several bodies in one product), the instance names CAD
tools write (``Knob:1``, as Fusion 360 and Onshape do, where the product is ``Knob``) and
the length unit the file declares (millimetres, metres, inches). Every solid is an
axis-aligned box, a ``MANIFOLD_SOLID_BREP`` of six planar ``ADVANCED_FACE``\\ s, so its
tessellation is exactly its 12 triangles and its bounds are known.

A product is a :class:`Product`: either a part (``bodies``, boxes in the product's own
frame, in the file's unit) or an assembly (``children``, each an :class:`Instance` with its
instance name and a translation in the file's unit).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

#: The length units a test file can declare: the entity text (complex instances, as
#: OpenCASCADE and the big CAD tools write them). An inch is a conversion-based unit of
#: 25.4 mm, which needs the millimetre it is defined by (``{mm}``) and its dimensions.
_UNITS = {
    "mm": "( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) )",
    "cm": "( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.CENTI.,.METRE.) )",
    "m": "( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT($,.METRE.) )",
    "in": "( CONVERSION_BASED_UNIT('INCH',{measure}) LENGTH_UNIT() NAMED_UNIT({dims}) )",
}

Box = tuple[tuple[float, float, float], tuple[float, float, float]]


@dataclass
class Instance:
    """One use of a product in an assembly: its instance name and where it sits."""

    product: Product
    name: str
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass
class Product:
    """A part (``bodies``: boxes, min and max corners) or an assembly (``children``)."""

    name: str
    bodies: list[Box] = field(default_factory=list)
    children: list[Instance] = field(default_factory=list)


class _Writer:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def add(self, text: str) -> str:
        self.lines.append(f"#{len(self.lines) + 1} = {text};")
        return f"#{len(self.lines)}"

    def point(self, xyz) -> str:
        return self.add("CARTESIAN_POINT('',({}))".format(",".join(f"{float(c)!r}" for c in xyz)))

    def direction(self, xyz) -> str:
        return self.add("DIRECTION('',({}))".format(",".join(f"{float(c)!r}" for c in xyz)))

    def axis(self, origin, z=(0, 0, 1), x=(1, 0, 0)) -> str:
        return self.add(f"AXIS2_PLACEMENT_3D('',{self.point(origin)},{self.direction(z)},"
                        f"{self.direction(x)})")


def _box(w: _Writer, name: str, box: Box) -> str:
    """A box as a B-rep: 8 vertices, 12 line edges, 6 planar faces wound outwards."""
    (x0, y0, z0), (x1, y1, z1) = box
    corners = [(x, y, z) for z in (z0, z1) for y in (y0, y1) for x in (x0, x1)]
    vertex = [w.add(f"VERTEX_POINT('',{w.point(c)})") for c in corners]
    edges: dict[tuple[int, int], str] = {}

    def edge(a: int, b: int) -> str:
        """The oriented edge from corner a to corner b (each edge made once, a < b)."""
        lo, hi = min(a, b), max(a, b)
        if (lo, hi) not in edges:
            d = [h - lo_ for h, lo_ in zip(corners[hi], corners[lo], strict=True)]
            length = max(abs(c) for c in d)
            vector = w.add(f"VECTOR('',{w.direction([c / length for c in d])},{length!r})")
            line = w.add(f"LINE('',{w.point(corners[lo])},{vector})")
            edges[lo, hi] = w.add(f"EDGE_CURVE('',{vertex[lo]},{vertex[hi]},{line},.T.)")
        return w.add(f"ORIENTED_EDGE('',*,*,{edges[lo, hi]},{'.T.' if a == lo else '.F.'})")

    # Corner index = x + 2 y + 4 z; each loop is counter-clockwise seen from outside.
    faces_ = [
        ((0, 2, 3, 1), (0, 0, -1), (1, 0, 0)), ((4, 5, 7, 6), (0, 0, 1), (1, 0, 0)),
        ((0, 1, 5, 4), (0, -1, 0), (1, 0, 0)), ((2, 6, 7, 3), (0, 1, 0), (1, 0, 0)),
        ((0, 4, 6, 2), (-1, 0, 0), (0, 1, 0)), ((1, 3, 7, 5), (1, 0, 0), (0, 1, 0)),
    ]  # fmt: skip
    faces = []
    for loop, normal, x_dir in faces_:
        oriented = [edge(loop[i], loop[(i + 1) % 4]) for i in range(4)]
        loop_ = w.add(f"EDGE_LOOP('',({','.join(oriented)}))")
        bound = w.add(f"FACE_OUTER_BOUND('',{loop_},.T.)")
        plane = w.add(f"PLANE('',{w.axis(corners[loop[0]], normal, x_dir)})")
        faces.append(w.add(f"ADVANCED_FACE('',({bound}),{plane},.T.)"))
    shell = w.add(f"CLOSED_SHELL('',({','.join(faces)}))")
    return w.add(f"MANIFOLD_SOLID_BREP('{name}',{shell})")


def _context(w: _Writer, units: str) -> str:
    length = _UNITS[units]
    if units == "in":
        mm = w.add(_UNITS["mm"])
        measure = w.add(f"LENGTH_MEASURE_WITH_UNIT(LENGTH_MEASURE(25.4),{mm})")
        dims = w.add("DIMENSIONAL_EXPONENTS(1.,0.,0.,0.,0.,0.,0.)")
        length = length.format(measure=measure, dims=dims)
    unit = w.add(length)
    angle = w.add("( NAMED_UNIT(*) PLANE_ANGLE_UNIT() SI_UNIT($,.RADIAN.) )")
    solid = w.add("( NAMED_UNIT(*) SI_UNIT($,.STERADIAN.) SOLID_ANGLE_UNIT() )")
    uncertainty = w.add(f"UNCERTAINTY_MEASURE_WITH_UNIT(LENGTH_MEASURE(1.E-07),{unit},"
                        "'distance_accuracy_value','confusion accuracy')")
    return w.add(f"( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT(("
                 f"{uncertainty})) GLOBAL_UNIT_ASSIGNED_CONTEXT(({unit},{angle},{solid})) "
                 "REPRESENTATION_CONTEXT('Context #1','3D Context with UNIT and UNCERTAINTY') )")


def step_text(root: Product, units: str = "mm") -> str:
    """The ISO 10303-21 text of the assembly ``root`` in ``units`` ("mm", "cm", "m", "in")."""
    w = _Writer()
    app = w.add("APPLICATION_CONTEXT('core data for automotive mechanical design processes')")
    w.add(f"APPLICATION_PROTOCOL_DEFINITION('international standard','automotive_design',"
          f"2000,{app})")
    context = _context(w, units)
    origin = w.axis((0, 0, 0))
    written: dict[int, tuple[str, str]] = {}  # id(product) -> (definition, representation)
    occurrence = itertools.count(1)  # the usages' ids, as OpenCASCADE numbers them

    def product(p: Product) -> tuple[str, str]:
        if id(p) in written:
            return written[id(p)]
        pc = w.add(f"PRODUCT_CONTEXT('',{app},'mechanical')")
        prod = w.add(f"PRODUCT('{p.name}','{p.name}','',({pc}))")
        w.add(f"PRODUCT_RELATED_PRODUCT_CATEGORY('part',$,({prod}))")
        pdf = w.add(f"PRODUCT_DEFINITION_FORMATION('','',{prod})")
        pdc = w.add(f"PRODUCT_DEFINITION_CONTEXT('part definition',{app},'design')")
        pd = w.add(f"PRODUCT_DEFINITION('design','',{pdf},{pdc})")
        pds = w.add(f"PRODUCT_DEFINITION_SHAPE('','',{pd})")
        axes = [w.axis(child.offset) for child in p.children]
        if p.children:
            rep = w.add(f"SHAPE_REPRESENTATION('',({','.join([origin, *axes])}),{context})")
        else:
            solids = [_box(w, f"{p.name} body {i + 1}", b) for i, b in enumerate(p.bodies)]
            rep = w.add(f"ADVANCED_BREP_SHAPE_REPRESENTATION('',({','.join([origin, *solids])}),"
                        f"{context})")
        w.add(f"SHAPE_DEFINITION_REPRESENTATION({pds},{rep})")
        written[id(p)] = (pd, rep)
        for child, axis in zip(p.children, axes, strict=True):
            child_pd, child_rep = product(child.product)
            nauo = w.add(f"NEXT_ASSEMBLY_USAGE_OCCURRENCE('{next(occurrence)}','{child.name}',"
                         f"'',{pd},{child_pd},$)")
            placement = w.add(f"PRODUCT_DEFINITION_SHAPE('Placement','Placement of an item',"
                              f"{nauo})")
            transform = w.add(f"ITEM_DEFINED_TRANSFORMATION('','',{origin},{axis})")
            relation = w.add(f"( REPRESENTATION_RELATIONSHIP('','',{child_rep},{rep}) "
                             f"REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION({transform}) "
                             "SHAPE_REPRESENTATION_RELATIONSHIP() )")
            w.add(f"CONTEXT_DEPENDENT_SHAPE_REPRESENTATION({relation},{placement})")
        return written[id(p)]

    product(root)
    header = [
        "ISO-10303-21;", "HEADER;",
        "FILE_DESCRIPTION(('workbench test assembly'),'2;1');",
        f"FILE_NAME('{root.name}','2026-01-01T00:00:00',('workbench'),('workbench'),"
        "'workbench tests','workbench tests','');",
        "FILE_SCHEMA(('AUTOMOTIVE_DESIGN { 1 0 10303 214 1 1 1 1 }'));", "ENDSEC;", "DATA;",
    ]  # fmt: skip
    return "\n".join([*header, *w.lines, "ENDSEC;", "END-ISO-10303-21;", ""])


def write_step(path: Path, root: Product, units: str = "mm") -> Path:
    path.write_text(step_text(root, units), encoding="ascii")
    return path


def key(size: float, at: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Box:
    """A cube of edge ``size`` with its minimum corner at ``at``."""
    return (at, tuple(c + size for c in at))
