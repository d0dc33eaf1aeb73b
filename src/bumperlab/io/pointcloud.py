"""PLY files: point clouds and meshes, written binary little-endian (deterministic
bytes); vertices read from ASCII and binary PLY of either byte order."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bumperlab.errors import InputError
from bumperlab.io import read_input_bytes
from bumperlab.io.atomic import write_bytes_atomic


def ply_bytes(points: np.ndarray, *, colors: np.ndarray | None = None,
              faces: np.ndarray | None = None, source: str = "<points>") -> bytes:
    """Binary PLY of (n, 3) float points, optional (n, 3) uint8 colours and
    (m, 3) int triangle faces.

    Parameters
    ----------
    points : array_like
        (n, 3) coordinates, metres; stored as float32, so each must be finite
        and within float32's range (what :func:`read_ply_points` reads back).
    colors : array_like, optional
        (n, 3) uint8 colours.
    faces : array_like, optional
        (m, 3) vertex indices of triangles.
    source : str
        The file the bytes are for, named in messages.

    Returns
    -------
    bytes
        The whole file.

    Raises
    ------
    InputError
        ``"<source>: point <i> has a NaN or infinite coordinate (...)"`` for the
        first point that is not finite as float32 (:func:`read_ply_points`
        refuses such a point, so none is written).
    """
    given = np.asarray(points, dtype=float).reshape(-1, 3)
    with np.errstate(over="ignore"):
        points = given.astype(np.float32)
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        why = "" if not np.isfinite(given[i]).all() else ", beyond float32's range"
        raise InputError(f"{source}: point {i} has a NaN or infinite coordinate "
                         f"({', '.join(repr(float(v)) for v in given[i])}{why}); "
                         f"a PLY holds finite points only")
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(points)}",
              "property float x", "property float y", "property float z"]
    fields = [("x", "<f4"), ("y", "<f4"), ("z", "<f4")]
    if colors is not None:
        header += ["property uchar red", "property uchar green", "property uchar blue"]
        fields += [("r", "u1"), ("g", "u1"), ("b", "u1")]
    if faces is not None:
        header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    header.append("end_header")
    vert = np.empty(len(points), dtype=fields)
    vert["x"], vert["y"], vert["z"] = points.T
    if colors is not None:
        c = np.asarray(colors, dtype=np.uint8).reshape(-1, 3)
        vert["r"], vert["g"], vert["b"] = c.T
    body = vert.tobytes()
    if faces is not None:
        f = np.asarray(faces, dtype=np.int32).reshape(-1, 3)
        frec = np.empty(len(f), dtype=[("n", "u1"), ("i", "<i4", (3,))])
        frec["n"] = 3
        frec["i"] = f
        body += frec.tobytes()
    return ("\n".join(header) + "\n").encode("ascii") + body


def write_ply(path: str | Path, points: np.ndarray, **kwargs) -> Path:
    """Write a PLY atomically (see :func:`ply_bytes`).

    Parameters
    ----------
    path : str or Path
        The file; replaced whole, or left as it was when the points are refused.
    points : array_like
        (n, 3) finite coordinates.
    **kwargs
        ``colors``, ``faces``: as :func:`ply_bytes`.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        A NaN or infinite point, named with the file (nothing is written).
    """
    return write_bytes_atomic(path, ply_bytes(points, source=str(path), **kwargs))


# Every scalar type the PLY format names: the original names and the sized
# aliases newer writers use, as numpy codes without the byte order. Anything
# else (int64, …) is not PLY and is refused rather than guessed at.
_SCALARS = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
            "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
            "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
            "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
_BYTE_ORDER = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}


@dataclass
class _Element:
    """One ``element`` of a PLY header: its instance count and properties."""

    name: str
    count: int
    scalars: list[tuple[str, str]] = field(default_factory=list)  # (name, type), file order
    lists: list[str] = field(default_factory=list)  # names of the list properties

    def dtype(self, byte_order: str) -> np.dtype:
        """The binary record of one instance (scalar properties only)."""
        return np.dtype([(name, byte_order + _SCALARS[t]) for name, t in self.scalars])


def _read_header(path: Path, data: bytes) -> tuple[str, list[_Element], int]:
    """The format, the elements and the offset of the body of a PLY file.

    Raises
    ------
    InputError
        Not a PLY, or a header line that is malformed or names an unknown
        format or type.
    """
    fmt, elements, pos = "", [], 0
    number, line = 0, ""
    not_ply = f"{path}: not a PLY file (no 'ply' … 'end_header' header)"

    def bad(what: str) -> InputError:
        # The line being read (the loop's variables, looked up when called).
        return InputError(f"{path}: PLY header line {number} '{line[:60]}': {what}")

    for number in itertools.count(1):
        nl = data.find(b"\n", pos)
        if nl < 0:
            raise InputError(not_ply)
        # strip() also drops the '\r' of a header written with CRLF line ends.
        line = data[pos:nl].decode("ascii", "replace").strip()
        pos = nl + 1
        parts = line.split()
        if number == 1:
            if line != "ply":
                raise InputError(not_ply)
            continue
        if line == "end_header":
            break
        if not parts or parts[0] in ("comment", "obj_info"):
            continue
        if parts[0] == "format":
            if len(parts) != 3 or parts[1] not in _BYTE_ORDER:
                raise bad("unsupported format (ascii, binary_little_endian or "
                          "binary_big_endian)")
            fmt = parts[1]
        elif parts[0] == "element":
            if len(parts) != 3 or not parts[2].isdigit():
                raise bad("expected 'element NAME COUNT' with a count of 0 or more")
            elements.append(_Element(parts[1], int(parts[2])))
        elif parts[0] == "property":
            if not elements:
                raise bad("a property before any element")
            el = elements[-1]
            if len(parts) == 5 and parts[1] == "list":
                types, name = parts[2:4], parts[4]
            elif len(parts) == 3:
                types, name = parts[1:2], parts[2]
            else:
                raise bad("expected 'property TYPE NAME' or "
                          "'property list COUNT_TYPE ITEM_TYPE NAME'")
            unknown = [t for t in types if t not in _SCALARS]
            if unknown:
                raise bad(f"unknown type '{unknown[0]}' (PLY types: {', '.join(_SCALARS)})")
            if name in el.lists or name in (n for n, _ in el.scalars):
                raise bad(f"element '{el.name}' already has a property '{name}'")
            if parts[1] == "list":
                el.lists.append(name)
            else:
                el.scalars.append((name, parts[1]))
        else:
            raise bad("not a PLY header keyword")
    if not fmt:
        raise InputError(f"{path}: PLY header has no 'format' line")
    return fmt, elements, pos


def read_ply_points(path: str | Path) -> np.ndarray:
    """Read the vertices of a PLY, (n, 3) float.

    ASCII, binary little- and big-endian; every PLY scalar type. Elements
    before the vertex element are skipped: in ASCII line by line, in binary
    by their record size, which needs them to hold scalar properties only.

    Parameters
    ----------
    path : str or Path
        The PLY file.

    Returns
    -------
    numpy.ndarray
        (n, 3) float64 ``x, y, z`` of every vertex, in file order (n may be 0).

    Raises
    ------
    InputError
        A missing or unreadable file, not a PLY, a malformed header, no vertex
        element or no ``x, y, z``, a list property in the vertex element (or,
        in binary, in an element before it), a truncated body, or a NaN /
        infinite coordinate.
    """
    path = Path(path)
    data = read_input_bytes(path)
    fmt, elements, body = _read_header(path, data)
    at = next((i for i, el in enumerate(elements) if el.name == "vertex"), None)
    if at is None:
        raise InputError(f"{path}: PLY has no vertex element")
    vertex, before = elements[at], elements[:at]
    if vertex.lists:
        raise InputError(f"{path}: PLY vertex property '{vertex.lists[0]}' is a list; "
                         f"only scalar vertex properties can be read")
    names = [name for name, _ in vertex.scalars]
    if not {"x", "y", "z"} <= set(names):
        raise InputError(f"{path}: PLY vertices have no x, y, z properties")
    n = vertex.count
    if fmt == "ascii":
        # One instance a line, whatever its properties: the lines of earlier
        # elements (faces, …) are skipped by counting.
        skip = sum(el.count for el in before)
        rows = [r.split() for r in data[body:].decode("ascii", "replace").splitlines()
                [skip: skip + n]]
        if len(rows) < n:
            raise InputError(f"{path}: truncated PLY: {len(rows)} of {n} vertices present")
        short = next((i for i, r in enumerate(rows) if len(r) != len(names)), None)
        if short is not None:
            raise InputError(f"{path}: PLY vertex {short} has {len(rows[short])} values, "
                             f"expected {len(names)}")
        try:
            arr = np.array(rows, dtype=float).reshape(n, len(names))
        except ValueError:
            raise InputError(f"{path}: PLY vertex rows hold values that are not numbers") \
                from None
        xyz = arr[:, [names.index(c) for c in "xyz"]]
    else:
        order = _BYTE_ORDER[fmt]
        listed = next((el for el in before if el.lists), None)
        if listed is not None:
            # A list's length is in the data, so the vertices' offset would
            # need a walk through every instance; refused, not guessed.
            raise InputError(f"{path}: PLY element '{listed.name}' before the vertices has "
                             f"a list property '{listed.lists[0]}'; cannot locate the "
                             f"vertices (write the vertex element first)")
        start = body + sum(el.count * el.dtype(order).itemsize for el in before)
        dt = vertex.dtype(order)
        if len(data) < start + n * dt.itemsize:
            present = max(len(data) - start, 0) // max(dt.itemsize, 1)
            raise InputError(f"{path}: truncated PLY: {present} of {n} vertices present")
        rec = np.frombuffer(data, dtype=dt, count=n, offset=start)
        xyz = np.stack([rec[c] for c in "xyz"], axis=1).astype(float)
    bad = ~np.isfinite(xyz).all(axis=1)
    if bad.any():
        raise InputError(f"{path}: point {int(np.argmax(bad))} has a NaN or infinite coordinate")
    return xyz
