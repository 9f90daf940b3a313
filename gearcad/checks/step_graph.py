"""STEP files read as entity graphs (ISO 10303-21), without OpenCASCADE: product trees and B-rep digests.

An assembly STEP file repeats the B-reps of the part files beside it. Reading
it back with OCC's shape transfer heals and integrates every one of them again
(about half of the whole STEP re-import). Instead the assembly is checked by its
structure and by reference to the part files, which OCC re-imports in full
(:mod:`gearcad.checks.step`):

* this reader parses the whole file strictly (every entity, every reference
  resolved) and OCC's STEP parser reads it too (the entity counts must agree);
* the product tree (names, placements, which solids each product holds) must
  be the expected one, each part at its expected placement;
* each part's subtree must equal the tree of its own file, solid by solid, by
  a Merkle digest of the ``MANIFOLD_SOLID_BREP`` entity graph (geometry,
  topology and the representation's units and uncertainty; entity numbers
  and order do not count): one changed coordinate in the assembly's copy of a
  part fails the check, naming the part.

The assembly's volume is then the sum of its parts' re-imported volumes.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gearcad.checks import CheckError, require

__all__ = ["PLACEMENT_TOLERANCE", "SHAPE_TOLERANCE", "Product", "StepGraph", "compare_products", "same_solids"]

_ENTITY = re.compile(r"#(\d+)\s*=\s*(.*?)\s*;\s*(?=#\d+\s*=|\Z)", re.S)
_REF = re.compile(r"#(\d+)")
_STRING = re.compile(r"('(?:[^']|'')*')")
_BLANKS = re.compile(r"'(?:[^']|'')*'|\s+")
_SOLIDS = ("MANIFOLD_SOLID_BREP", "BREP_WITH_VOIDS")
_FORMATIONS = ("PRODUCT_DEFINITION_FORMATION", "PRODUCT_DEFINITION_FORMATION_WITH_SPECIFIED_SOURCE")  # AP203
PLACEMENT_TOLERANCE = 1e-9  # mm and direction cosines: a written placement is exact to the digits OCC writes
SHAPE_TOLERANCE = 1e-9  # mm (and parameters): rounding of one solid written twice, far below any feature
_NUMBER = re.compile(r"(?<![\w.#'])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:E[-+]?\d+)?(?![\w'])")


@dataclass(frozen=True)
class Product:
    """One product of a STEP file: its name, its solids' digests and its placed children.

    ``occurrence`` is the name it is used under in its parent (the product's own name at the root): instances
    of one product (balls, rollers) share the product and differ by occurrence name and placement.
    """

    name: str
    solids: tuple[str, ...]  # sorted hex digests of its own solids (with their representation context)
    children: tuple[tuple[np.ndarray, Product], ...]  # (4x4 placement in this product, child)
    occurrence: str = ""
    solid_ids: tuple[tuple[int, int], ...] = ()  # (solid, its context) entity numbers, in the order of ``solids``

    def solid_count(self) -> int:
        return len(self.solids) + sum(child.solid_count() for _, child in self.children)

    def child_names(self) -> list[str]:
        return [child.name for _, child in self.children]

    def to_json(self) -> dict[str, Any]:
        """Plain data (what a worker process prints)."""
        return {"name": self.name, "occurrence": self.occurrence, "solids": list(self.solids),
                "solid_ids": [list(ids) for ids in self.solid_ids],
                "children": [[placement.tolist(), child.to_json()] for placement, child in self.children]}

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Product:
        return cls(data["name"], tuple(data["solids"]),
                   tuple((np.array(p, dtype=float), cls.from_json(c)) for p, c in data["children"]), data["occurrence"],
                   tuple((int(a), int(b)) for a, b in data["solid_ids"]))


def _normal(text: str) -> str:
    """``text`` without blanks outside its strings (line breaks are gone already: Part 21 ignores them)."""
    return _BLANKS.sub(lambda m: m.group(0) if m.group(0).startswith("'") else "", text)


def _pieces(text: str) -> list[str]:
    """``text`` cut at its references: ``[text, number, text, number, ..., text]`` (a ``#`` in a string is text)."""
    if "'" not in text.replace("''", ""):  # no string but empty ones (most B-rep records): every # is a reference
        return _REF.split(text)
    out = [""]
    for k, chunk in enumerate(_STRING.split(text)):
        if k % 2:
            out[-1] += chunk
        else:
            first, *rest = _REF.split(chunk)
            out[-1] += first
            out += rest
    return out


def _split_args(text: str) -> list[str]:
    """The top-level parameters of ``NAME(a, b, (c, d), 'e')`` (the text inside the outer parentheses)."""
    out, depth, start, quoted = [], 0, 0, False
    for i, ch in enumerate(text):
        if ch == "'":  # a doubled quote inside a string toggles twice: still inside
            quoted = not quoted
        elif quoted:
            continue
        elif ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append(text[start:i].strip())
            start = i + 1
    out.append(text[start:].strip())
    return out


def _string(arg: str) -> str:
    require(arg.startswith("'") and arg.endswith("'"), f"not a STEP string: {arg[:40]}")
    return arg[1:-1].replace("''", "'")


def _ref(arg: str) -> int:
    require(arg.startswith("#") and arg[1:].isdigit(), f"not a STEP reference: {arg[:40]}")
    return int(arg[1:])


class StepGraph:
    """The DATA section of a STEP file as ``{entity number: (type, parameter text)}``.

    Raises:
        CheckError: the file is not a complete ISO 10303-21 exchange file, or an entity refers to one it lacks.
    """

    def __init__(self, path: Path | str, raw: bytes | None = None):
        self.path = str(path)
        raw = Path(path).read_bytes() if raw is None else raw
        require(raw.lstrip().startswith(b"ISO-10303-21;") and raw.rstrip().endswith(b"END-ISO-10303-21;"),
                f"{path}: not a complete STEP exchange file")
        start, end = raw.find(b"\nDATA;"), raw.rfind(b"ENDSEC;")
        require(0 < start < end, f"{path}: no DATA section")
        try:  # line breaks mean nothing in Part 21, not even inside strings
            data = raw[start + 6:end].decode("ascii").replace("\r", "").replace("\n", "")
        except UnicodeDecodeError as exc:
            raise CheckError(f"{path}: not ASCII ({exc})") from exc
        self.entities: dict[int, tuple[str, str]] = {}
        consumed = 0
        for m in _ENTITY.finditer(data):
            if m.start() != consumed and data[consumed:m.start()].strip():
                raise CheckError(f"{path}: unreadable text before #{int(m.group(1))}")
            consumed = m.end()
            body = m.group(2)
            if " " in body:  # most records have no blank: spare them the string-aware pass
                body = _normal(body)
            if body.startswith("("):  # a complex entity: its partial types in one record
                self.entities[int(m.group(1))] = ("", body)
            else:
                head = body.find("(")
                if head <= 0 or not body.endswith(")"):
                    raise CheckError(f"{path}: malformed entity #{int(m.group(1))}")
                self.entities[int(m.group(1))] = (body[:head], body[head + 1:-1])
        require(not data[consumed:].strip(), f"{path}: unreadable text after the last entity")
        self._pieces = {n: _pieces(text) for n, (_, text) in self.entities.items()}
        for n, pieces in self._pieces.items():
            missing = [r for r in pieces[1::2] if int(r) not in self.entities]
            if missing:
                raise CheckError(f"{path}: #{n} refers to #{missing[0]}, which the file does not hold")
        self._digests: dict[int, bytes] = {}
        self._by_type: dict[str, list[int]] = {}
        for n, (t, _) in self.entities.items():
            self._by_type.setdefault(t, []).append(n)

    def __len__(self) -> int:
        return len(self.entities)

    @classmethod
    def from_bytes(cls, data: bytes, path: str = "<bytes>") -> StepGraph:
        return cls(path, data)

    def refs(self, n: int) -> list[int]:
        """The entities ``n`` refers to, in order."""
        return [int(r) for r in self._pieces[n][1::2]]

    def product_name(self, pd: int) -> str:
        """The name of the product of a ``PRODUCT_DEFINITION``."""
        formation = _ref(self.args(pd, "PRODUCT_DEFINITION")[2])
        return _string(self.args(_ref(self.args(formation, _FORMATIONS)[2]), "PRODUCT")[1])

    def representations(self, pd: int) -> list[int]:
        """The shape representations of a ``PRODUCT_DEFINITION`` (not those of its occurrences' placements)."""
        out = []
        for n in self.of_type("SHAPE_DEFINITION_REPRESENTATION"):
            pds, rep = (_ref(a) for a in self.args(n))
            if _ref(self.args(pds, "PRODUCT_DEFINITION_SHAPE")[2]) == pd:
                out.append(rep)
        return out

    def of_type(self, kind: str) -> list[int]:
        return list(self._by_type.get(kind, []))

    def args(self, n: int, kind: str | tuple[str, ...] | None = None) -> list[str]:
        """The parameters of entity ``n`` (checked to be of ``kind``, one of ``kind`` if a tuple)."""
        t, text = self.entities[n]
        kinds = (kind,) if isinstance(kind, str) else kind
        require(kinds is None or t in kinds, f"{self.path}: #{n} is {t or 'a complex entity'}, expected {kind}")
        return _split_args(text)

    def digest(self, n: int) -> bytes:
        """A digest of entity ``n`` and everything it refers to (numbers and order of entities do not count)."""
        stack, path = [n], set()
        while stack:  # iterative post-order: a B-rep's graph is deep enough for recursion to be slow
            top = stack[-1]
            if top in self._digests:
                stack.pop()
                continue
            pieces = self._pieces[top]
            todo = [r for r in map(int, pieces[1::2]) if r not in self._digests]
            if todo:
                if top in path:
                    raise CheckError(f"{self.path}: #{top} refers to itself")
                path.add(top)
                stack.extend(todo)
                continue
            path.discard(top)
            body = pieces.copy()
            body[1::2] = [self._digests[int(r)].hex() for r in pieces[1::2]]
            self._digests[top] = hashlib.blake2b(f"{self.entities[top][0]}({''.join(body)})".encode(),
                                                 digest_size=16).digest()
            stack.pop()
        return self._digests[n]

    def shape_of(self, n: int) -> tuple[bytes, np.ndarray]:
        """The graph of entity ``n`` with its numbers taken out: a digest of what is left (types, strings, enums,
        references) and the numbers in the order a depth-first walk first meets them.

        Two writings of one solid whose coordinates differ by rounding (an instanced solid written with its
        location composed differently) have the same digest and numbers within :data:`SHAPE_TOLERANCE`.
        """
        order, seen, stack = [], set(), [n]
        while stack:  # first-visit order along the references, in the order each record lists them
            top = stack.pop()
            if top in seen:
                continue
            seen.add(top)
            order.append(top)
            stack.extend(reversed(self.refs(top)))
        digest = hashlib.blake2b(digest_size=16)
        position = {e: k for k, e in enumerate(order)}
        values: list[float] = []
        for e in order:
            pieces = self._pieces[e]
            text = "#".join(pieces[::2])  # where the references were
            digest.update(f"{self.entities[e][0]}({_NUMBER.sub('?', text)})".encode())
            digest.update(",".join(str(position[int(r)]) for r in pieces[1::2]).encode())
            values += [float(v) for v in _NUMBER.findall(text)]
        return digest.digest(), np.array(values)

    def placement(self, n: int) -> np.ndarray:
        """The 4x4 frame of an ``AXIS2_PLACEMENT_3D``."""
        _, loc, axis, ref = self.args(n, "AXIS2_PLACEMENT_3D")
        p = np.array(self._reals(_ref(loc), "CARTESIAN_POINT"))
        z = np.array(self._reals(_ref(axis), "DIRECTION")) if axis != "$" else np.array([0.0, 0.0, 1.0])
        x = np.array(self._reals(_ref(ref), "DIRECTION")) if ref != "$" else np.array([1.0, 0.0, 0.0])
        z = z / np.linalg.norm(z)
        x = x - (x @ z) * z
        x = x / np.linalg.norm(x)
        out = np.eye(4)
        out[:3, 0], out[:3, 1], out[:3, 2], out[:3, 3] = x, np.cross(z, x), z, p
        return out

    def _reals(self, n: int, kind: str) -> list[float]:
        inner = self.args(n, kind)[1]
        require(inner.startswith("(") and inner.endswith(")"), f"{self.path}: #{n} has no coordinates")
        return [float(v) for v in inner[1:-1].split(",")]

    def products(self) -> Product:
        """The product tree of the file from its one root product (the only one no other product uses)."""
        names = {n: self.product_name(n) for n in self.of_type("PRODUCT_DEFINITION")}
        reps = {pd: self.representations(pd) for pd in names}
        placed: dict[int, np.ndarray] = {}  # occurrence -> placement of the child in its parent
        for n in self.of_type("CONTEXT_DEPENDENT_SHAPE_REPRESENTATION"):
            rel, pds = (_ref(a) for a in self.args(n))
            occurrence = _ref(self.args(pds, "PRODUCT_DEFINITION_SHAPE")[2])
            found = re.search(r"REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION\(#(\d+)\)", self.entities[rel][1])
            require(found is not None, f"{self.path}: occurrence #{occurrence} has no placement")
            assert found is not None
            _, _, a, b = self.args(int(found.group(1)), "ITEM_DEFINED_TRANSFORMATION")
            placed[occurrence] = self.placement(_ref(b)) @ np.linalg.inv(self.placement(_ref(a)))
        uses: dict[int, list[tuple[int, int]]] = {pd: [] for pd in names}  # parent -> (occurrence, child)
        used = set()
        for n in self.of_type("NEXT_ASSEMBLY_USAGE_OCCURRENCE"):
            args = self.args(n)
            parent, child = _ref(args[3]), _ref(args[4])
            require(parent in names and child in names, f"{self.path}: occurrence #{n} joins unknown products")
            require(n in placed, f"{self.path}: occurrence #{n} ({names[child]}) has no placement")
            uses[parent].append((n, child))
            used.add(child)
        roots = [pd for pd in names if pd not in used]
        require(len(roots) == 1, f"{self.path}: {len(roots)} root products, expected 1")

        def product(pd: int, depth: int, occurrence: str) -> Product:
            require(depth < 32, f"{self.path}: products nested too deep (a cycle?)")
            solids = []
            for rep in reps[pd]:
                items, context = self.args(rep)[1], _ref(self.args(rep)[2])
                for item in re.findall(r"#(\d+)", items):
                    if self.entities[int(item)][0] in _SOLIDS:
                        solids.append(((self.digest(int(item)) + self.digest(context)).hex(), (int(item), context)))
            solids.sort()
            children = tuple((placed[occ], product(child, depth + 1, _string(self.args(occ)[1]) or names[child]))
                             for occ, child in uses[pd])
            return Product(names[pd], tuple(d for d, _ in solids), children, occurrence, tuple(i for _, i in solids))

        return product(roots[0], 0, names[roots[0]])


def compare_products(path: str, got: Product, want: Product, where: str, top: bool = True,
                     near: Callable[[Product, Product], bool] | None = None) -> list[str]:
    """How ``got`` (a product of the file ``path``) differs from ``want`` (its part file's tree); [] if equal.

    At the top the product names must agree; below it the occurrence names and placements (the files may
    instance a repeated solid differently). Solids whose digests differ pass if ``near(got, want)`` says their
    numbers agree within rounding (:meth:`StepGraph.shape_of`).
    """
    names = (got.name, want.name) if top else (got.occurrence, want.occurrence)
    if names[0] != names[1]:
        return [f"{path}: {where} is named {names[0]!r}, its part file's {names[1]!r}"]
    out = []
    if got.solids != want.solids and not (near is not None and near(got, want)):
        out.append(f"{path}: the B-rep of {where} ({len(got.solids)} solid(s)) differs from its part file's "
                   f"({len(want.solids)} solid(s))")
    got_names = sorted(c.occurrence for _, c in got.children)
    want_names = sorted(c.occurrence for _, c in want.children)
    if got_names != want_names:
        return [*out, f"{path}: {where} holds {got_names}, its part file {want_names}"]
    pending = list(want.children)
    for placement, child in got.children:
        match = [k for k, (p, c) in enumerate(pending)
                 if c.occurrence == child.occurrence and np.allclose(p, placement, rtol=0, atol=PLACEMENT_TOLERANCE)]
        if not match:
            out.append(f"{path}: {where}/{child.occurrence} is placed differently from its part file")
            continue
        _, expected = pending.pop(match[0])
        out += compare_products(path, child, expected, f"{where}/{child.occurrence}", top=False, near=near)
    return out


def same_solids(got: Product, got_graph: StepGraph, want: Product, want_graph: StepGraph) -> bool:
    """True if the two products hold the same solids up to rounding: each of ``got``'s pairs with one of ``want``'s
    of the same :meth:`StepGraph.shape_of` digest (solid and context) and numbers within :data:`SHAPE_TOLERANCE`."""
    if len(got.solid_ids) != len(want.solid_ids):
        return False
    pending = [(want_graph.shape_of(s), want_graph.shape_of(c)) for s, c in want.solid_ids]
    for s, c in got.solid_ids:
        shape, context = got_graph.shape_of(s), got_graph.shape_of(c)
        match = [k for k, (ws, wc) in enumerate(pending) if _near(shape, ws) and _near(context, wc)]
        if not match:
            return False
        pending.pop(match[0])
    return True


def _near(a: tuple[bytes, np.ndarray], b: tuple[bytes, np.ndarray]) -> bool:
    return a[0] == b[0] and len(a[1]) == len(b[1]) and bool(np.allclose(a[1], b[1], rtol=0, atol=SHAPE_TOLERANCE))
