"""The names of a STEP assembly's parts: products, as the designer named them in the CAD,
qualified by the assemblies they sit in where one name would not tell them apart.

cascadio's tessellation (a GLB) keeps the assembly tree, but names every node after its
*instance* (``Knob:1``, ``EC12E-200 v1:1``, an instance's id when it has no name), which
is what a CAD tool numbers, not what a designer calls the part; and a reader that keeps
only the leaves (trimesh) loses the sub-assemblies: a Cherry MX switch arrives as
``Component1:1``, ``Component2:1``, the word "Switch" gone. So the loader names a part
after its product (``Knob``), and where several parts would share a name, puts the names
of the products they sit in before it, one level at a time (``Switch / Component1``); parts
whose whole product path is the same (two switches of one kind) are told apart by the
instance number at the first level where they differ (``Switch (2) / Component1``): the
number the CAD gives the instance (``Switch:2``) when it has one, else their order in the
file. The names depend only on the file, so a layout's ``node`` keeps finding its part.

No Qt and no VTK here.
"""

from __future__ import annotations

import json
import re
import struct
from collections import defaultdict
from dataclasses import dataclass

#: A glTF binary's header and chunk types.
_GLB_MAGIC, _JSON_CHUNK = b"glTF", 0x4E4F534A
#: The node names the loader gives cascadio's nodes, so that the tree's names come back
#: through trimesh unchanged (it numbers repeated names itself): ``#<node index>``.
_TOKEN = re.compile(r"#(\d+)")
#: An instance's own number as CAD tools write it: ``Knob:2``, ``Knob-2``, ``Knob <2>``.
_INSTANCE_NUMBER = re.compile(r"(\d+)>?\s*$")


@dataclass(frozen=True)
class Level:
    """One level of a part's place in the assembly: the product and its instance's name."""

    product: str
    instance: str


def _glb_json(glb: bytes) -> tuple[dict, int, int] | None:
    """The JSON chunk of a glTF binary, and where it starts and ends; None if it is not one."""
    if len(glb) < 20 or glb[:4] != _GLB_MAGIC:
        return None
    length, kind = struct.unpack_from("<II", glb, 12)
    if kind != _JSON_CHUNK or 20 + length > len(glb):
        return None
    try:
        return json.loads(glb[20:20 + length]), 20, 20 + length
    except (ValueError, UnicodeDecodeError):
        return None


def _with_json(glb: bytes, doc: dict, start: int, end: int) -> bytes:
    """The glTF binary with its JSON chunk replaced (padded with spaces to 4 bytes)."""
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    rest = glb[end + (-(end - start) % 4):]
    body = struct.pack("<II", len(text), _JSON_CHUNK) + text + rest
    return glb[:8] + struct.pack("<I", 12 + len(body)) + body


def _paths(doc: dict, products: dict[str, str]) -> dict[int, list[Level]]:
    """Node index -> its levels below the assembly's root, for every node with a mesh.

    A file with one root node that has children is one assembly: its root is the file
    itself and left out. A sub-assembly's product comes from ``products`` (the STEP's
    instance -> product names), a leaf's from its mesh's name (OpenCASCADE names a mesh
    after its product); the instance's name stands in where neither says.
    """
    nodes, meshes = doc.get("nodes") or [], doc.get("meshes") or []
    scene = (doc.get("scenes") or [{}])[doc.get("scene", 0) or 0]
    roots = list(scene.get("nodes") or [])
    skip_root = len(roots) == 1 and bool(nodes[roots[0]].get("children"))
    out: dict[int, list[Level]] = {}
    stack: list[tuple[int, list[Level]]] = [(root, []) for root in reversed(roots)]
    seen: set[int] = set()
    if skip_root:
        root = nodes[roots[0]]
        stack = [(child, []) for child in reversed(root.get("children") or [])]
        seen.add(roots[0])
        if root.get("mesh") is not None:  # an assembly with a shape of its own
            out[roots[0]] = [_level(root, meshes, products)]
    while stack:
        index, above = stack.pop()
        if index in seen or not (isinstance(index, int) and 0 <= index < len(nodes)):
            continue  # a cycle or a dangling index: trimesh reports the file
        seen.add(index)
        node = nodes[index]
        levels = [*above, _level(node, meshes, products)]
        if node.get("mesh") is not None:
            out[index] = levels
        for child in reversed(node.get("children") or []):
            stack.append((child, levels))
    return out


def _level(node: dict, meshes: list, products: dict[str, str]) -> Level:
    instance = str(node.get("name") or "")
    mesh = node.get("mesh")
    mesh_name = ""
    if isinstance(mesh, int) and 0 <= mesh < len(meshes):
        mesh_name = str(meshes[mesh].get("name") or "")
    return Level(products.get(instance) or mesh_name or instance, instance)


def tokenised(glb: bytes, products: dict[str, str]) -> tuple[bytes, dict[str, list[Level]]]:
    """cascadio's GLB with every node named ``#<index>``, and each mesh node's levels by
    that token (:func:`part_name_of` turns a trimesh node name back into its token).

    An unreadable GLB comes back as it is, with no levels: trimesh then reports it, and
    the parts keep the node names."""
    parsed = _glb_json(glb)
    if parsed is None:
        return glb, {}
    doc, start, end = parsed
    try:
        paths = _paths(doc, products)
    except (AttributeError, IndexError, KeyError, TypeError):  # not what cascadio writes
        return glb, {}
    for i, node in enumerate(doc.get("nodes") or []):
        node["name"] = f"#{i}"
    return _with_json(glb, doc, start, end), {f"#{i}": levels for i, levels in paths.items()}


def token_of(node_name: str) -> str | None:
    """The ``#<index>`` a trimesh node name was made from (trimesh may append ``_1``)."""
    match = _TOKEN.match(node_name)
    return match.group(0) if match else None


def part_names(paths: list[list[Level]]) -> list[str]:
    """A unique, readable name for each part from its levels (the module's docstring)."""
    depth = [1] * len(paths)
    while True:  # put the parent products before a name shared, one level at a time
        groups = _groups([_shown(p, d) for p, d in zip(paths, depth, strict=True)])
        grown = False
        for members in groups:
            for i in members:
                if depth[i] < len(paths[i]):
                    depth[i] += 1
                    grown = True
        if not grown:
            break
    labels = [[level.product or level.instance or "part" for level in p[-d:]]
              for p, d in zip(paths, depth, strict=True)]
    for members in _groups([" / ".join(label) for label in labels]):
        _number(members, [paths[i][-depth[i]:] for i in members], [labels[i] for i in members])
    return [" / ".join(label) for label in labels]


def _shown(levels: list[Level], depth: int) -> str:
    return " / ".join(level.product or level.instance or "part" for level in levels[-depth:])


def _groups(names: list[str]) -> list[list[int]]:
    """The indices of each name given to more than one part."""
    by_name: dict[str, list[int]] = defaultdict(list)
    for i, name in enumerate(names):
        by_name[name].append(i)
    return [members for members in by_name.values() if len(members) > 1]


def _number(members: list[int], paths: list[list[Level]], labels: list[list[str]]) -> None:
    """Tell apart parts whose shown product paths are the same, in place: at the first
    level where their instances differ, the instance's number, ``Switch (2)``."""
    if len(members) < 2:
        return
    for k in range(min(len(p) for p in paths)):
        instances = [p[k].instance for p in paths]
        if len(set(instances)) == 1:
            continue
        numbers = _instance_numbers([p[k] for p in paths])
        by_number: dict[int, list[int]] = defaultdict(list)
        for j, n in enumerate(numbers):
            labels[j][k] += f" ({n})"
            by_number[n].append(j)
        for same in by_number.values():  # the same instance here: told apart further down
            _number([members[j] for j in same], [paths[j] for j in same],
                    [labels[j] for j in same])
        return
    for j, label in enumerate(labels, start=1):  # the very same instances: in file order
        label[-1] += f" ({j})"


def _instance_numbers(levels: list[Level]) -> list[int]:
    """Each instance's number: the CAD's own (``Knob:2`` -> 2) when every distinct instance
    has a different one, else the order of first appearance (1, 2, ...)."""
    first_seen: dict[str, int] = {}
    for level in levels:
        first_seen.setdefault(level.instance, len(first_seen) + 1)
    own: dict[str, int] = {}
    for instance in first_seen:
        product = next(level.product for level in levels if level.instance == instance)
        match = _INSTANCE_NUMBER.search(instance) if instance != product else None
        if match is None:
            break
        own[instance] = int(match.group(1))
    else:
        if len(set(own.values())) == len(own):
            return [own[level.instance] for level in levels]
    return [first_seen[level.instance] for level in levels]
