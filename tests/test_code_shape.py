"""The code stays readable: modules under 500 lines, docstrings of at most 40.

A docstring says what a thing is and why in a few lines; measured histories
and long model descriptions live in ``docs/decisions/`` (issue 18). The few
places not yet brought down are listed here by name with their size today, so
the list can only shrink: a listed place that grows fails, and so does one
that is fixed but still listed.
"""

import ast
from pathlib import Path

import bumperlab

SRC = Path(bumperlab.__file__).parent
MAX_MODULE_LINES = 500
MAX_DOCSTRING_LINES = 40
#: Not yet split or shortened (issue 18): place -> its size today, lines.
PENDING: dict[str, int] = {}


def _sizes():
    """(place, lines, limit) for every module and every docstring in src/."""
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        text = path.read_text()
        yield rel + " (module)", text.count("\n"), MAX_MODULE_LINES
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
                doc = ast.get_docstring(node, clean=False)
                if doc:
                    name = rel if isinstance(node, ast.Module) else f"{rel}:{node.name}"
                    yield name, doc.count("\n") + 1, MAX_DOCSTRING_LINES


def _place(name: str) -> str:
    return name.removesuffix(" (module)")


def test_no_module_or_docstring_is_longer_than_its_limit():
    too_long = [f"{name}: {n} lines (limit {limit})" for name, n, limit in _sizes()
                if n > limit and n > PENDING.get(_place(name), 0)]
    assert not too_long, "\n".join(too_long)


def test_the_pending_list_only_names_places_still_too_long():
    sizes = {}
    for name, n, limit in _sizes():
        if n > limit:
            sizes[_place(name)] = n
    fixed = sorted(set(PENDING) - set(sizes))
    assert not fixed, f"no longer too long, remove from PENDING: {fixed}"
