"""Stereo pairs in the Middlebury 2014 folder layout (``stereo-eval --dataset PATH``).

A folder holds ``im0.png`` (left), ``im1.png`` (right), ``disp0GT.pfm`` (the
left image's disparity, pixels; inf = unknown) and ``calib.txt`` (``cam0``,
``doffs``, ``baseline`` in mm, ``width``, ``height``, ``ndisp``, ...).
Middlebury 2003–2014 pairs come in it; a KITTI pair converts to it (README,
"Real data in"). PFM is read and written here (a header and raw float32
rows, bottom row first); a broken file is one :class:`InputError` line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from bumperlab.errors import InputError
from bumperlab.io.atomic import write_bytes_atomic

#: The files of a folder, as Middlebury names them.
FILES = ("im0.png", "im1.png", "disp0GT.pfm", "calib.txt")
_MAX_SIDE = 16384


@dataclass(frozen=True)
class MiddleburyPair:
    """A pair read from a folder.

    Attributes
    ----------
    left, right : (h, w) uint8
        Grey images (colour ones converted).
    truth : (h, w) float32
        The left image's disparity, pixels; nan = unknown.
    focal_px : float
        ``cam0``'s focal length, pixels.
    baseline_m : float
        Metres (``calib.txt`` gives mm).
    doffs : float
        Disparity offset of the two principal points, pixels.
    ndisp : int or None
        The dataset's bound on the disparity range.
    """

    left: np.ndarray
    right: np.ndarray
    truth: np.ndarray
    focal_px: float
    baseline_m: float
    doffs: float = 0.0
    ndisp: int | None = None


def read_pfm(path: str | Path) -> np.ndarray:
    """A single-channel PFM image, top row first.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    (h, w) float32
        As stored (inf stays inf).

    Raises
    ------
    InputError
        Not a grey ``Pf`` file, a broken header, or too few data bytes.
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    m = re.match(rb"(P[fF])\s+(\d+)\s+(\d+)\s+([-+0-9.eE]+)\s", data)
    if m is None:
        raise InputError(f"{path}: not a PFM file (expected 'Pf', width, height, scale)")
    kind, w, h, scale = m.group(1), int(m.group(2)), int(m.group(3)), float(m.group(4))
    if kind != b"Pf":
        raise InputError(f"{path}: a colour PFM ('PF'); a disparity map is grey ('Pf')")
    if not (0 < w <= _MAX_SIDE and 0 < h <= _MAX_SIDE) or scale == 0:
        raise InputError(f"{path}: implausible PFM header: {w} x {h}, scale {scale}")
    body = data[m.end():]
    if len(body) < 4 * w * h:
        raise InputError(f"{path}: truncated: {len(body)} data bytes for {w} x {h} floats "
                         f"({4 * w * h} needed)")
    dtype = "<f4" if scale < 0 else ">f4"
    return np.frombuffer(body[:4 * w * h], dtype=dtype).reshape(h, w)[::-1].astype(np.float32)


def pfm_bytes(image: np.ndarray) -> bytes:
    """A grey PFM file of a float image (little-endian, bottom row first).

    Parameters
    ----------
    image : (h, w) float

    Returns
    -------
    bytes

    Examples
    --------
    >>> pfm_bytes(np.zeros((2, 3)))[:12]
    b'Pf\\n3 2\\n-1.0\\n'
    """
    a = np.asarray(image, dtype="<f4")
    if a.ndim != 2:
        raise ValueError(f"pfm_bytes: expected a 2D image, got shape {a.shape}")
    header = f"Pf\n{a.shape[1]} {a.shape[0]}\n-1.0\n".encode()
    return header + np.ascontiguousarray(a[::-1]).tobytes()


def read_calib(path: str | Path) -> dict:
    """``calib.txt``: ``key=value`` lines; ``cam0``/``cam1`` as (3, 3) arrays.

    Raises
    ------
    InputError
        No ``cam0`` or ``baseline``, or a value that is not a number.
    """
    path = Path(path)
    try:
        text = path.read_text(errors="replace")
    except OSError as exc:
        raise InputError(f"{path}: cannot read: {exc.strerror or exc}") from None
    out: dict = {}
    for n, line in enumerate(text.splitlines(), 1):
        key, sep, value = line.partition("=")
        if not sep:
            continue
        key, value = key.strip(), value.strip()
        try:
            if key.startswith("cam"):
                rows = [r.split() for r in value.strip("[]").split(";")]
                out[key] = np.array(rows, dtype=float).reshape(3, 3)
            else:
                out[key] = float(value)
        except ValueError:
            raise InputError(f"{path}:{n}: {key}: not a number: {value[:40]!r}") from None
        if not np.isfinite(out[key]).all():
            raise InputError(f"{path}:{n}: {key}: not a finite number: {value[:40]!r}")
    for key in ("cam0", "baseline"):
        if key not in out:
            raise InputError(f"{path}: no '{key}=' line")
    if not (out["baseline"] > 0 and out["cam0"][0, 0] > 0):
        raise InputError(f"{path}: baseline and cam0's focal length must be > 0")
    if "ndisp" in out and not 1 <= out["ndisp"] <= _MAX_SIDE:
        raise InputError(f"{path}: ndisp must lie in [1, {_MAX_SIDE}], got {out['ndisp']:g}")
    return out


def _grey(path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if img is None:
        raise InputError(f"{path}: not an image OpenCV can read")
    return img


def read_middlebury(folder: str | Path) -> MiddleburyPair:
    """Read a folder in the Middlebury 2014 layout (:data:`FILES`).

    Raises
    ------
    InputError
        A missing or broken file, or images and ground truth of different sizes.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder}: not a folder (--dataset: 'motorcycle' or a Middlebury "
                         f"2014 folder with {', '.join(FILES)})")
    missing = [f for f in FILES if not (folder / f).is_file()]
    if missing:
        raise InputError(f"{folder}: missing {', '.join(missing)} (a Middlebury 2014 folder "
                         f"holds {', '.join(FILES)})")
    left, right = _grey(folder / "im0.png"), _grey(folder / "im1.png")
    truth = read_pfm(folder / "disp0GT.pfm")
    if not (left.shape == right.shape == truth.shape):
        raise InputError(f"{folder}: im0 {left.shape}, im1 {right.shape} and disp0GT "
                         f"{truth.shape} differ in size")
    truth = np.where(np.isfinite(truth), truth, np.nan).astype(np.float32)
    if not np.isfinite(truth).any():
        raise InputError(f"{folder / 'disp0GT.pfm'}: no pixel has a ground truth")
    if np.nanmax(np.abs(truth)) > _MAX_SIDE:
        raise InputError(f"{folder / 'disp0GT.pfm'}: disparities beyond ±{_MAX_SIDE} px "
                         "(the image is at most that wide)")
    calib = read_calib(folder / "calib.txt")
    ndisp = calib.get("ndisp")
    return MiddleburyPair(left, right, truth, focal_px=float(calib["cam0"][0, 0]),
                          baseline_m=calib["baseline"] / 1000.0, doffs=calib.get("doffs", 0.0),
                          ndisp=None if ndisp is None else int(ndisp))


def write_middlebury(folder: str | Path, pair: MiddleburyPair) -> Path:
    """Write a pair as a Middlebury 2014 folder (unknown truth as inf); returns the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name, img in (("im0.png", pair.left), ("im1.png", pair.right)):
        ok, png = cv2.imencode(".png", img)
        if not ok:  # pragma: no cover - OpenCV encodes any uint8 image
            raise ValueError(f"cannot encode {name}")
        write_bytes_atomic(folder / name, png.tobytes())
    write_bytes_atomic(folder / "disp0GT.pfm",
                       pfm_bytes(np.where(np.isfinite(pair.truth), pair.truth, np.inf)))
    h, w = pair.left.shape
    f, cx, cy = pair.focal_px, (w - 1) / 2, (h - 1) / 2
    cam = f"[{f:.10g} 0 {cx:.10g}; 0 {f:.10g} {cy:.10g}; 0 0 1]"
    lines = [f"cam0={cam}", f"cam1={cam}", f"doffs={pair.doffs:.10g}",
             f"baseline={pair.baseline_m * 1000:.10g}", f"width={w}", f"height={h}"]
    if pair.ndisp is not None:
        lines.append(f"ndisp={pair.ndisp}")
    write_bytes_atomic(folder / "calib.txt", ("\n".join(lines) + "\n").encode())
    return folder
