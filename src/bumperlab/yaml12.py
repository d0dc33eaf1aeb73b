"""Read YAML 1.2 (core schema) with PyYAML, which speaks YAML 1.1.

YAML 1.1 reads ``010`` as octal 8, ``yes``/``no``/``on``/``off`` as booleans,
``1:30`` as 90 and ``2026-12-22`` as a date; in a scenario they are slips that
change a value unseen (``braking_distance_m: 010`` a shorter stop zone). The
README promises YAML 1.2, so :class:`Yaml12Loader` resolves plain scalars by
the 1.2 core schema only (https://yaml.org/spec/1.2.2/#1032-tag-resolution):

- null: ``~``, ``null``, ``Null``, ``NULL``, empty;
- bool: ``true``, ``True``, ``TRUE``, ``false``, ``False``, ``FALSE``;
- int: ``[-+]?[0-9]+`` (decimal, ``010`` is ten), ``0o[0-7]+``, ``0x[0-9a-fA-F]+``;
- float: ``[-+]?(\\.[0-9]+|[0-9]+(\\.[0-9]*)?)([eE][-+]?[0-9]+)?``, ``[-+]?.inf``
  (any case form of the three), ``.nan`` (likewise);
- anything else is a string (``yes``, ``0b1``, ``1_000``, ``1:30``, ``=``),

but for one extension kept from YAML 1.1: the merge key ``<<`` (``{<<: *tof,
name: tof2}``), which changes no value unseen.

It also refuses a mapping that repeats a key (YAML 1.2 forbids it; PyYAML
keeps the last) and a document nested deeper than :data:`MAX_DEPTH`.
:func:`read_text_file` reads a regular file of bounded size, without blocking
on a FIFO.
"""

from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path

import yaml

from bumperlab.errors import InputError
from bumperlab.text import shorten

#: Deepest nesting of lists and mappings read (a scenario needs 4).
MAX_DEPTH = 64

_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT = re.compile(r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
                        |[-+]?\.(?:inf|Inf|INF)
                        |\.(?:nan|NaN|NAN))$""", re.X)
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")


class DuplicateKeyError(yaml.constructor.ConstructorError):
    """A mapping that gives one key twice (reported like any broken YAML)."""


class Yaml12Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with YAML 1.2 core-schema scalars (module notes),
    no repeated keys and at most :data:`MAX_DEPTH` levels."""

    yaml_implicit_resolvers: dict = {}
    _depth = 0

    def compose_node(self, parent, index):
        # PyYAML composes recursively: a deep document would end in a
        # RecursionError (exit 1) instead of a message
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested deeper than {MAX_DEPTH} levels of lists and mappings",
                    self.peek_event().start_mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1

    def construct_mapping(self, node, deep=False):
        first_seen = {}
        for key_node, _ in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":  # '<<': merged keys may be overridden
                continue
            key = self.construct_object(key_node, deep=True)
            try:
                first = first_seen.setdefault(key, key_node)
            except TypeError:  # unhashable: the base constructor reports it
                continue
            if first is not key_node:
                raise DuplicateKeyError(
                    problem=f"duplicate key {shorten(repr(key))} (first given at line "
                            f"{first.start_mark.line + 1})", problem_mark=key_node.start_mark)
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node):
        value = self.construct_scalar(node)
        if not _INT.match(value):   # an explicit !!int on a 1.1 form (010 is decimal here)
            raise yaml.constructor.ConstructorError(
                None, None, f"not a YAML 1.2 integer: {shorten(repr(value))}", node.start_mark)
        if value.startswith("0o"):
            return int(value[2:], 8)
        if value.startswith("0x"):
            return int(value[2:], 16)
        return int(value, 10)

    def construct_yaml_float(self, node):
        value = self.construct_scalar(node)
        if not (_FLOAT.match(value) or _INT.match(value)):
            raise yaml.constructor.ConstructorError(
                None, None, f"not a YAML 1.2 float: {shorten(repr(value))}", node.start_mark)
        low = value.lower()
        if low.endswith(".inf"):
            return -math.inf if low.startswith("-") else math.inf
        if low == ".nan":
            return math.nan
        return float(self.construct_yaml_int(node)) if _INT.match(value) else float(value)

    def construct_yaml_bool(self, node):
        value = self.construct_scalar(node)
        if not _BOOL.match(value):   # an explicit !!bool yes
            raise yaml.constructor.ConstructorError(
                None, None, f"not a YAML 1.2 boolean: {shorten(repr(value))} (true or false)",
                node.start_mark)
        return value.lower() == "true"


Yaml12Loader.add_constructor("tag:yaml.org,2002:int", Yaml12Loader.construct_yaml_int)
Yaml12Loader.add_constructor("tag:yaml.org,2002:float", Yaml12Loader.construct_yaml_float)
Yaml12Loader.add_constructor("tag:yaml.org,2002:bool", Yaml12Loader.construct_yaml_bool)
# the order within one first character decides: int before float (10 is an int)
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:null", _NULL, ["~", "n", "N", ""])
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:bool", _BOOL, list("tTfF"))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:int", _INT, list("-+0123456789"))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:merge", re.compile(r"^(?:<<)$"), ["<"])


def load(text: str):
    """Parse one YAML 1.2 document (core schema, :class:`Yaml12Loader`).

    Parameters
    ----------
    text : str
        The document.

    Returns
    -------
    object
        Plain data (dict, list, str, int, float, bool, None).

    Raises
    ------
    yaml.YAMLError
        Broken YAML, a repeated key, too deep a nesting.
    """
    return yaml.load(text, Loader=Yaml12Loader)


def open_regular_file(path: str | Path, *, what: str) -> int:
    """Open a regular file for reading without blocking; its file descriptor.

    A FIFO, a device, a socket or a folder is refused at once (opening a
    FIFO this way never waits for a writer).

    Raises
    ------
    InputError
        ``"<path>: cannot read the file (...)"``, naming ``what`` was expected.
    """
    shown = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise InputError(f"{shown}: cannot read the file ({exc.strerror})") from None
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        kind = ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
        raise InputError(f"{shown}: cannot read the file ({kind}, not a regular file); "
                         f"expected {what}")
    return fd


def read_text_file(path: str | Path, *, max_bytes: int, what: str) -> str:
    """The UTF-8 text of a regular file of at most ``max_bytes``.

    The file is opened without blocking (a FIFO never waits for a writer)
    and refused unless it is a regular file; at most ``max_bytes`` + 1 bytes
    are read (``/dev/zero`` is no file, and a file that grows is cut off).

    Parameters
    ----------
    path : str or Path
        The file.
    max_bytes : int
        Largest size taken, bytes.
    what : str
        What the file should be, for messages (e.g. ``"a YAML scenario"``).

    Returns
    -------
    str
        The decoded text.

    Raises
    ------
    InputError
        ``"<path>: ..."``: cannot be opened, not a regular file, larger than
        ``max_bytes``, not UTF-8, or holding a NUL byte.
    """
    shown = str(path)
    fd = open_regular_file(path, what=what)
    try:
        chunks, size = [], 0
        while size <= max_bytes:
            try:
                block = os.read(fd, min(1 << 20, max_bytes + 1 - size))
            except OSError as exc:
                raise InputError(f"{shown}: cannot read the file ({exc.strerror})") from None
            if not block:
                break
            chunks.append(block)
            size += len(block)
    finally:
        os.close(fd)
    if size > max_bytes:
        raise InputError(f"{shown}: the file is larger than {max_bytes:,} bytes; expected {what}")
    try:
        text = b"".join(chunks).decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{shown}: not a text file (not UTF-8); expected {what}") from None
    if "\x00" in text:
        raise InputError(f"{shown}: not a text file (binary data); expected {what}")
    return text


def read_document(path: str | Path, *, max_bytes: int, what: str):
    """Read and parse one YAML 1.2 file (:func:`read_text_file`, then :func:`load`).

    Raises
    ------
    InputError
        As :func:`read_text_file`, or ``"<path>: broken YAML at line L, column C: ..."``.
    """
    from bumperlab.errors import InputError
    from bumperlab.text import shorten

    text = read_text_file(path, max_bytes=max_bytes, what=what)
    try:
        return load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{path}: broken YAML{where}: {shorten(problem, 200)}") from None


def check_version(data: dict, source: str) -> None:
    """Refuse an integer ``version`` other than 1 (another type is the model's to refuse)."""
    from bumperlab.errors import InputError

    version = data.get("version")
    if isinstance(version, int) and not isinstance(version, bool) and version != 1:
        raise InputError(f"{source}: version: unsupported version {version!r}; "
                         "this bumperlab reads version 1")
