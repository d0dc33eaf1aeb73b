"""The rigs side by side (thesis Table 2.3) and each model's item list.

:func:`rig_table` gives one row per test piece or item (and a few rows for
the standards' rules: colour, static/dynamic, placement), one column per
model; :func:`format_rig_table` prints it as plain text. :func:`model_items`
lists a model's items with their dimensions, :func:`describe` a model in
words. Everything is read off the built rigs and the standards' definitions,
so the table cannot drift from the geometry.
"""

from __future__ import annotations

import textwrap

import numpy as np

from bumperlab.errors import InputError
from bumperlab.rig.catalogue import LAYOUT_NOTES, MODELS, build_rig
from bumperlab.rig.primitives import Box, Cylinder, Tube
from bumperlab.rig.standards import FLAT_TARGET, STANDARDS

#: Table columns: every model that places a rig.
COLUMNS = tuple(m for m in MODELS if m != "none")

#: Table rows: (row label, kind, paper4 items, paper3 items, standard piece
#: name, pallet items).
_ROWS = (
    ("lying human", "human-shaped", ("A",), ("A",), "lying", ()),
    ("standing human", "human-shaped", ("B",), ("B",), "standing", ()),
    ("flat target 500 x 100 mm (NIST)", "machinery-shaped", ("C",), (), "flat", ()),
    ("machinery plate 500 x 500 mm", "machinery-shaped", (), (), "plate", ()),
    ("EUR pallet 1200 x 800 x 144 mm", "low wide obstacle", (), (), None, ("pallet",)),
    ("ladder (slanting bar)", "thin structure", ("D",), ("D",), None, ()),
    ("forks on a forklift", "thin structure", ("E",), ("E",), None, ()),
    ("hanging cable", "thin structure", ("F",), ("F",), None, ()),
    ("vertical bars", "thin structure", ("G", "H"), (), None, ()),
    ("horizontal bar", "thin structure", ("I",), (), None, ()),
    ("thin cable at the laser's height", "thin structure", ("J",), (), None, ()),
    ("frame", "apparatus", ("frame",), ("frame",), None, ()),
    ("reflector (lidar ground truth)", "apparatus", ("reflector",), ("reflector",), None,
     ("reflector",)),
)
#: The rigs whose cells are read off their built items (the others are standards).
_BUILT = ("paper4", "paper3", "pallet")


def _mm(v: float) -> int:
    return int(round(1000.0 * float(v)))


def part_dimensions(part) -> dict:
    """Shape and size of one primitive, plain numbers (metres).

    Parameters
    ----------
    part : Cylinder, Box or Tube

    Returns
    -------
    dict
        ``shape`` and, for a cylinder, ``diameter_m``/``length_m``; for a box
        ``size_m`` (its own x, y, z); for a tube ``diameter_m``/``length_m``
        (along the centre line); always ``centre_m`` (the bounding box's
        centre).
    """
    lo, hi = part.bounds()
    out = {"shape": part.kind, "centre_m": [round(float(v), 4) for v in (lo + hi) / 2]}
    if isinstance(part, Cylinder):
        out.update(diameter_m=2 * part.radius, length_m=part.length)
    elif isinstance(part, Box):
        out.update(size_m=[float(v) for v in part.size])
    elif isinstance(part, Tube):
        path = np.asarray(part.path, float)
        out.update(diameter_m=2 * part.radius,
                   length_m=float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()))
    return out


def _part_text(part) -> str:
    dims = part_dimensions(part)
    if dims["shape"] == "cylinder":
        return f"Ø{_mm(dims['diameter_m'])} x {_mm(dims['length_m'])} mm"
    if dims["shape"] == "tube":
        return f"Ø{_mm(dims['diameter_m'])} mm cable, {dims['length_m']:.2f} m long"
    s = sorted(dims["size_m"])
    if abs(s[0] - s[1]) < 1e-9:
        return f"{_mm(s[0])} mm bar, {s[2]:.3f} m"
    return " x ".join(str(_mm(v)) for v in dims["size_m"]) + " mm"


def _dims_text(item) -> str:
    """An item's size as a person writes it (identical parts counted once, a
    frame's bars counted)."""
    texts = [_part_text(p) for p in item.parts]
    unique = list(dict.fromkeys(texts))
    if len(unique) > 3:             # a built-up piece (the pallet): its overall size
        lo, hi = item.bounds()
        return " x ".join(str(_mm(v)) for v in hi - lo) + f" mm overall, {len(texts)} boxes"
    sections = {t.split(" mm bar")[0] for t in texts if " mm bar" in t}
    if len(texts) > 3 and len(sections) == 1 and all(" mm bar" in t for t in texts):
        return f"{len(texts)} bars of {sections.pop()} mm"
    if len(unique) == 1 and len(texts) > 1:
        return f"{len(texts)} x ({unique[0]})"
    return "; ".join(unique)


def model_items(model: str) -> list[dict]:
    """A model's items with their dimensions, in the rig's own frame.

    Parameters
    ----------
    model : str
        A catalogue name (see :data:`bumperlab.rig.catalogue.MODELS`).

    Returns
    -------
    list of dict
        One per item: ``name``, ``description``, ``surface``, ``evaluated``,
        ``size`` (text), ``placement`` (text, paper rigs), ``centre_m`` (the
        centre of its bounding box) and ``parts`` (each as
        :func:`part_dimensions`); metres, rig frame. Empty for ``"none"``.

    Raises
    ------
    InputError
        Unknown model.
    """
    rig = build_rig(model, distance_m=0.0)
    if rig is None:
        return []
    notes = LAYOUT_NOTES.get(model, {})
    return [{"name": it.name, "description": it.description, "surface": it.surface,
             "evaluated": it.evaluated, "size": _dims_text(it),
             "placement": notes.get(it.name, ""),
             "centre_m": [round(float(v), 4) for v in it.bounds().mean(axis=0)],
             "parts": [part_dimensions(p) for p in it.parts]} for it in rig.items]


def _paper_cell(items: dict, model: str, names: tuple) -> str:
    if not names:
        return "-"
    notes = LAYOUT_NOTES[model]
    size = _dims_text(items[names[0]])
    text = size if names[0] in ("frame", "reflector") else f"{', '.join(names)}: {size}"
    return f"{text}; {notes[names[0]]}"


def _standard_cell(model: str, piece_name: str | None) -> str:
    standard = STANDARDS[model]
    for piece in standard.pieces:
        if piece.name == piece_name:
            angles = " and ".join(f"{round(np.rad2deg(a))}°" for a in piece.angles_rad)
            turned = f"; at {angles} to the path" if len(piece.angles_rad) > 1 else ""
            return f"{piece.dimensions_text()}; {piece.material}; {standard.placement}{turned}"
    if piece_name == FLAT_TARGET.name and model == "b56.5-2012":
        return "not in Table 2.3 (NIST tested it at 0° and 45°)"
    return "-"


def rig_table() -> list[dict]:
    """Thesis Table 2.3 side by side with the catalogue's rigs.

    Returns
    -------
    list of dict
        One row per test piece or item, then rows for the rules; keys
        ``item``, ``kind`` and one per :data:`COLUMNS` entry (text: what that
        rig or standard has, with dimensions and placement; ``"-"`` for
        nothing).
    """
    paper = {m: {it.name: it for it in build_rig(m, distance_m=0.0).items} for m in _BUILT}
    rows = []
    for label, kind, p4, p3, piece, pallet in _ROWS:
        row = {"item": label, "kind": kind,
               "paper4": _paper_cell(paper["paper4"], "paper4", p4),
               "paper3": _paper_cell(paper["paper3"], "paper3", p3)}
        for model in STANDARDS:
            row[model] = _standard_cell(model, piece)
        row["pallet"] = _paper_cell(paper["pallet"], "pallet", pallet)
        rows.append(row)
    proposal = "black, non-reflective (surface class of the rig)"
    rule_rows = [
        ("colour & material", {"paper4": proposal, "paper3": proposal,
                               **{m: s.colour for m, s in STANDARDS.items()},
                               "pallet": "surface class of the rig"}),
        ("static / dynamic", {m: "static" for m in COLUMNS}),
        ("test cases", {"paper4": "one apparatus tests all items at the same time",
                        "paper3": "one apparatus tests all items at the same time",
                        **{m: s.test_cases for m, s in STANDARDS.items()},
                        "pallet": "one pallet lying across the path (the floor fit's test)"}),
    ]
    for label, cells in rule_rows:
        rows.append({"item": label, "kind": "rule", **{m: cells[m] for m in COLUMNS}})
    return rows


def format_rig_table(*, width: int = 24) -> str:
    """:func:`rig_table` as plain text, each cell wrapped to ``width`` characters.

    Parameters
    ----------
    width : int
        Column width in characters (>= 8).

    Returns
    -------
    str
        Header, a rule, then one block of lines per row.
    """
    if int(width) != width or width < 8:
        raise InputError(f"width must be an integer >= 8, got {width!r}")
    keys = ("item",) + COLUMNS
    rows = rig_table()
    lines = []
    sep = " | "
    lines.append(sep.join(k.ljust(width) for k in keys).rstrip())
    lines.append("-+-".join("-" * width for _ in keys))
    for row in rows:
        cells = [textwrap.wrap(str(row[k]), width) or [""] for k in keys]
        for i in range(max(len(c) for c in cells)):
            lines.append(sep.join((c[i] if i < len(c) else "").ljust(width)
                                  for c in cells).rstrip())
        lines.append("-+-".join("-" * width for _ in keys))
    return "\n".join(lines)


def describe(model: str) -> str:
    """A model in words: what it is, and every item's size and placement.

    Parameters
    ----------
    model : str
        A catalogue name.

    Returns
    -------
    str
        Plain text, several lines.

    Raises
    ------
    InputError
        Unknown model.
    """
    items = model_items(model)
    if model == "none":
        return "none: no rig (an empty scene)"
    if model in STANDARDS:
        s = STANDARDS[model]
        head = [f"{model}: {s.title}",
                "pieces: " + "; ".join(f"{p.name} {p.dimensions_text()}" for p in s.pieces),
                f"colour & material: {s.colour}", f"test cases: {s.test_cases}",
                "one scene: one row per piece, the lowest in front, 0.3 m clear between rows; "
                "centres in the rig frame (x depth, y left), metres:"]
    elif model == "pallet":
        head = [f"{model}: EUR pallet (EN 13698-1) lying across the path, the floor fit's "
                "test piece; rig frame x (depth) y (left) z (up), metres"]
    else:
        head = [f"{model}: test apparatus, rig frame x (depth) y (left) z (up), metres"]
    body = []
    for it in items:
        c = it["centre_m"]
        where = it["placement"] or f"centre ({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f})"
        flags = "" if it["evaluated"] else " (not evaluated)"
        body.append(f"  {it['name']:<16} {it['size']:<34} {where}; {it['surface']}{flags}")
    return "\n".join(head + body)
