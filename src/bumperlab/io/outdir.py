"""The ``--out`` folder: what may be replaced, and a crash-safe swap.

An output folder carries a marker file (:data:`OUTPUT_MARKER`) that lists
every file and folder bumperlab wrote into it, each file with its size and
SHA-256. A later command replaces the folder only when it holds exactly
those, unchanged: a note, a scenario or an edited result put into it is the
user's, and the command refuses (naming them) rather than delete them.

Stage folders are named after their owner's process id
(``.<out>.<pid>-<hex>.partial``): a stage whose owner is gone (killed, a
crash) is removed by the next command that writes beside it, and an earlier
output a crash left moved aside (``.<out>.<pid>-<hex>.old/previous``, only
where the atomic exchange of two folders is not available) is put back.
"""

from __future__ import annotations

import ctypes
import errno
import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from bumperlab.errors import InputError

#: Marks a folder as a bumperlab output and lists what bumperlab wrote into it.
OUTPUT_MARKER = ".bumperlab-output"
MARKER_SCHEMA = "bumperlab.output/1"
#: Foreign entries named in a refusal (the rest are counted).
_NAMED = 5


def stage_name(out_dir: Path, suffix: str, token: str) -> Path:
    """The stage (``suffix`` ``partial``) or set-aside (``old``) folder of
    ``out_dir`` owned by this process."""
    return out_dir.parent / f".{out_dir.name}.{os.getpid()}-{token}.{suffix}"


def _owner(entry: str, out_name: str, suffix: str) -> int | None:
    """The owner pid in a stage folder's name, else None (not one of ours)."""
    head, tail = f".{out_name}.", f".{suffix}"
    if not (entry.startswith(head) and entry.endswith(tail)):
        return None
    pid, _, token = entry[len(head):len(entry) - len(tail)].partition("-")
    return int(pid) if pid.isdigit() and token and "." not in token else None


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def recover(out_dir: Path) -> None:
    """Clean what dead commands left beside ``out_dir``.

    A ``.partial`` stage of a dead process is removed; a ``.old`` folder of a
    dead process is its earlier output moved aside: put back when ``out_dir``
    is missing (a crash between the two renames), removed otherwise.
    """
    try:
        entries = os.listdir(out_dir.parent)
    except OSError:
        return
    for entry in sorted(entries):
        for suffix in ("old", "partial"):
            pid = _owner(entry, out_dir.name, suffix)
            if pid is None or _alive(pid):
                continue
            folder = out_dir.parent / entry
            previous = folder / "previous"
            if suffix == "old" and previous.is_dir() and not os.path.lexists(out_dir):
                os.replace(previous, out_dir)
            shutil.rmtree(folder, ignore_errors=True)


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _entries(root: Path):
    """(relative path, is a real folder, absolute path) of everything under
    ``root`` but the marker; symbolic links are entries, never followed."""
    for folder, dirs, files in os.walk(root):
        for name in sorted(dirs):
            p = Path(folder) / name
            yield p.relative_to(root).as_posix(), not p.is_symlink(), p
        for name in sorted(files):
            p = Path(folder) / name
            rel = p.relative_to(root).as_posix()
            if rel != OUTPUT_MARKER:
                yield rel, False, p


def write_marker(stage: Path) -> None:
    """List everything in ``stage`` in its marker file (the last file written)."""
    folders, files = [], {}
    for rel, is_dir, p in _entries(stage):
        if is_dir:
            folders.append(rel)
        else:
            files[rel] = [p.lstat().st_size, _digest(p)]
    doc = {"schema": MARKER_SCHEMA,
           "note": "written by bumperlab; the next command writing here replaces the folder "
                   "whole if it holds just these files, unchanged",
           "folders": folders, "files": files}
    (stage / OUTPUT_MARKER).write_text(json.dumps(doc, indent=1) + "\n")


def foreign_entries(out_dir: Path) -> list[str]:
    """What in ``out_dir`` bumperlab did not write, or changed since it did.

    Parameters
    ----------
    out_dir : Path
        An existing folder.

    Returns
    -------
    list of str
        Relative paths, sorted (a changed file as ``<path> (changed)``); all
        of them where the folder has no readable marker.
    """
    try:
        doc = json.loads((out_dir / OUTPUT_MARKER).read_text())
        folders, files = set(doc["folders"]), dict(doc["files"])
        assert doc["schema"] == MARKER_SCHEMA
    except (OSError, ValueError, KeyError, TypeError, AssertionError):
        folders, files = set(), {}          # no marker, or one that lists nothing
    found = []
    for rel, is_dir, p in _entries(out_dir):
        if is_dir and rel in folders:
            continue
        if not is_dir and rel in files and not p.is_symlink():
            size, digest = files[rel]
            if p.lstat().st_size == size and _digest(p) == digest:
                continue
            rel += " (changed)"
        found.append(rel)
        if len(found) >= 1000:      # enough to name the first few
            break
    return sorted(found)


def refuse_foreign(out_dir: Path, shown: str) -> None:
    """Raise InputError if ``out_dir`` holds anything bumperlab did not write."""
    if not out_dir.is_dir() or not any(out_dir.iterdir()):
        return
    found = foreign_entries(out_dir)
    if found:
        more = len(found) - _NAMED
        names = ", ".join(found[:_NAMED]) + (f" and {more} more" if more > 0 else "")
        raise InputError(f"{shown}: --out holds files bumperlab did not write ({names}); move "
                         "them away or give a new or empty folder (an earlier bumperlab "
                         "output is replaced whole)")


def check_out_dir(out_dir: str | Path) -> Path:
    """Refuse an ``--out`` that bumperlab may not replace or create.

    Refused, before any work: a path that cannot be looked up (a symbolic
    link loop, a name too long); a file; a folder that holds anything
    bumperlab did not write, or changed since (:func:`foreign_entries`); the
    root folder (the output is staged beside ``--out``, and the root has no
    parent); a path under a file; a path whose nearest existing folder does
    not take a new folder, for want of permission, on a read-only file
    system, or on one such as ``/proc`` that takes none (found by making,
    then removing, an empty folder there, as the permission bits do not tell
    for root or a read-only mount). Stages and set-aside outputs of dead
    commands beside it are cleaned first (:func:`recover`).

    Parameters
    ----------
    out_dir : str or Path
        The command's ``--out``.

    Returns
    -------
    Path
        ``out_dir``, absolute with symbolic links resolved.

    Raises
    ------
    InputError
        ``"<out_dir>: --out ..."``: one line that names the path and why.
    """
    p = Path(out_dir)
    shown = str(p) if len(str(p)) <= 200 else f"{str(p)[:100]}...{str(p)[-60:]}"
    try:
        os.stat(p)
    except FileNotFoundError:
        pass
    except OSError as exc:
        if exc.errno != errno.ENOTDIR:  # ENOTDIR: under a file, named below
            raise InputError(f"{shown}: --out cannot be used ({exc.strerror})") from None
    try:
        resolved = p.resolve()
    except (OSError, RuntimeError) as exc:   # RuntimeError: a symbolic link loop (< 3.13)
        raise InputError(f"{shown}: --out cannot be used "
                         f"({getattr(exc, 'strerror', None) or 'a symbolic link loop'})") from None
    if p.exists() and not p.is_dir():
        raise InputError(f"{shown}: --out exists and is not a folder")
    # the output is staged beside --out, in the nearest folder that exists
    # (the folders between are created)
    parent = next((a for a in Path(os.path.abspath(p)).parents if a.exists()), None)
    if parent is None or resolved.parent == resolved:
        raise InputError(f"{shown}: --out cannot be the root folder; give a folder inside it")
    if not parent.is_dir():
        raise InputError(f"{shown}: --out lies under {parent}, which is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{shown}: --out cannot be written: no permission to write in {parent}")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".bumperlab-probe.", dir=parent))
    except OSError as exc:
        raise InputError(f"{shown}: --out cannot be written: "
                         f"{_not_writable_reason(parent, exc)}") from None
    recover(resolved)
    refuse_foreign(resolved, shown)
    return resolved


def _not_writable_reason(folder: Path, exc: OSError) -> str:
    """Why no folder can be made in ``folder``, in words (for :func:`check_out_dir`)."""
    if exc.errno in (errno.EACCES, errno.EPERM):
        return f"permission denied in {folder}"
    if exc.errno == errno.EROFS:
        return f"{folder} is on a read-only file system"
    if exc.errno == errno.ENOSPC:
        return f"no space left in {folder}"
    return f"{folder} is not writable ({exc.strerror or exc})"


_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def exchange(a: Path, b: Path) -> bool:
    """Swap two folders in one step (Linux ``renameat2(RENAME_EXCHANGE)``).

    Returns
    -------
    bool
        True when swapped; False when the system or the file system cannot
        (the caller then renames twice).
    """
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = (ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint)
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.EOPNOTSUPP, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))
