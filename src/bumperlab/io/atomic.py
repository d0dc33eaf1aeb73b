"""Write outputs so that nothing is ever half-written.

Each file is written to a temporary name in its final folder and renamed into
place; a command's whole output folder is staged in a temporary sibling and
its files are moved in only after everything succeeded.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

from bumperlab.errors import InputError
from bumperlab.io import outdir


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` via a temporary file and an atomic rename.

    Parameters
    ----------
    path : str or Path
        The file; its missing parent folders are made. A reader sees the old
        content or the new one, never part of it.
    data : bytes
        The whole content.

    Returns
    -------
    Path
        ``path``, with the permissions ``open()`` would give (0666 less the
        umask); on any failure the temporary file is removed and ``path`` is
        left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        # mkstemp creates 0600; give the file the permissions open() would.
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text_atomic(path: str | Path, text: str) -> Path:
    """UTF-8 text version of :func:`write_bytes_atomic`.

    Parameters
    ----------
    path : str or Path
        The file.
    text : str
        Written encoded as UTF-8, line ends as given.

    Returns
    -------
    Path
        ``path``.
    """
    return write_bytes_atomic(path, text.encode("utf-8"))


def json_dumps(obj) -> str:
    """Stable JSON (sorted keys would reorder the contract's blocks: keep
    insertion order, fixed indentation, no NaN).

    Parameters
    ----------
    obj : object
        Plain data (dict, list, str, int, float, bool, None).

    Returns
    -------
    str
        Indented by 2, keys in insertion order, ending in one newline.

    Raises
    ------
    ValueError
        ``obj`` holds a NaN or an infinity (JSON has neither).
    """
    return json.dumps(obj, indent=2, allow_nan=False) + "\n"


#: Marks a folder as a bumperlab output and lists what it holds (:mod:`bumperlab.io.outdir`).
OUTPUT_MARKER = outdir.OUTPUT_MARKER
check_out_dir = outdir.check_out_dir


#: Stage folders of this process not yet removed or moved into place.
_STAGES: set[Path] = set()


def discard_stages() -> None:
    """Remove the stage folders this process left (after an interrupt).

    :func:`staged_output` removes its stage on any exception it sees; a
    signal that lands just before or after its ``try`` (SIGTERM while the
    folder is being made) is not one it sees. The CLI calls this when it
    exits on an interrupt.
    """
    for stage in list(_STAGES):
        shutil.rmtree(stage, ignore_errors=True)
        _STAGES.discard(stage)


@contextmanager
def staged_output(out_dir: str | Path):
    """Yield a temporary folder; on success it replaces ``out_dir`` whole.

    ``out_dir`` is checked first (:func:`bumperlab.io.outdir.check_out_dir`):
    a folder holding anything bumperlab did not write is refused, never
    deleted. The stage is a sibling of ``out_dir`` (same file system), named
    after this process; on success its marker lists what it holds and it
    takes ``out_dir``'s place in one atomic exchange (two renames where the
    system has none; a crash between them is undone by the next command), and
    the earlier output is deleted. On any exception the stage is removed and
    ``out_dir`` is left as it was (not created when it did not exist, nor the
    folders above it that this made).

    Parameters
    ----------
    out_dir : str or Path
        The command's ``--out`` folder.

    Yields
    ------
    Path
        The stage folder (empty, mode 0700 while written) to write into.

    Raises
    ------
    InputError
        ``"<out_dir>: --out ..."``: ``out_dir`` may not be replaced (it holds
        a user's files, is a file, ...) or no folder can be made beside it.
        Raised before the work when the folder is foreign; raised instead of
        the swap when foreign files appeared in it meanwhile.
    """
    shown = out_dir
    out_dir = check_out_dir(out_dir)
    # folders between the nearest existing one and --out are made, and
    # removed again (when still empty) if the command fails
    made = [a for a in (out_dir.parent, *out_dir.parent.parents) if not a.exists()][::-1]
    # the name is chosen and registered before the folder exists, so that an
    # interrupt that lands while it is made, or between the generator and the
    # caller's `with`, still finds it (:func:`discard_stages`)
    stage = outdir.stage_name(out_dir, "partial", secrets.token_hex(4))
    _STAGES.add(stage)
    try:
        try:
            out_dir.parent.mkdir(parents=True, exist_ok=True)
            while True:
                try:
                    stage.mkdir(mode=0o700)
                    break
                except FileExistsError:
                    _STAGES.discard(stage)
                    stage = outdir.stage_name(out_dir, "partial", secrets.token_hex(4))
                    _STAGES.add(stage)
        except OSError as exc:
            # the caller's --out: one line, as for any bad input
            where = exc.filename or out_dir.parent
            raise InputError(f"{out_dir}: --out cannot be written: cannot make a folder in "
                             f"{Path(where).parent} ({exc.strerror or exc})") from None
        yield stage
        outdir.write_marker(stage)
        os.chmod(stage, 0o777 & ~_umask())
        # files a user put into --out while the command ran are theirs too
        outdir.refuse_foreign(out_dir, str(shown))
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        _STAGES.discard(stage)
        for folder in reversed(made):
            try:
                folder.rmdir()
            except OSError:
                break
        raise
    _STAGES.discard(stage)    # from here on the stage becomes the output
    if not out_dir.exists():
        os.replace(stage, out_dir)
    elif outdir.exchange(stage, out_dir):
        shutil.rmtree(stage, ignore_errors=True)    # now the earlier output
    else:
        # two renames; a crash between them leaves the earlier output in
        # `old`, which the next command puts back (bumperlab.io.outdir.recover)
        old = outdir.stage_name(out_dir, "old", secrets.token_hex(4))
        old.mkdir(mode=0o700)
        os.replace(out_dir, old / "previous")
        os.replace(stage, out_dir)
        shutil.rmtree(old, ignore_errors=True)
