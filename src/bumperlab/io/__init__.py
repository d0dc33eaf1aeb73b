"""Files: point clouds (PLY, PCD, .npy), ROS bags and messages, images, calibration,
atomic writes."""

from __future__ import annotations

from pathlib import Path

from bumperlab.errors import InputError


def read_input_bytes(path: str | Path) -> bytes:
    """The bytes of a user's input file; one-line InputError when it is missing
    or cannot be read.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    bytes
        Its whole content.

    Raises
    ------
    InputError
        ``"<path>: no such file"``, or ``"<path>: cannot read the file (<reason>)"``
        for a folder, a file without read permission, ….
    """
    try:
        return Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the file ({exc.strerror})") from None
