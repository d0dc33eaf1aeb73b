"""Every stereo method on a Middlebury pair: the shipped Motorcycle or a folder (``stereo-eval``).

The pair ships with scikit-image (:func:`skimage.data.stereo_motorcycle`):
500 x 741 px, already a quarter of the Middlebury full size (2964 px wide),
with a ground-truth disparity map (NaN/inf = no ground truth). Its convention
is the usual one, checked against ``cv2.StereoBM``: the Right image's match of
Left pixel (y, x) is at (y, x − d) (scikit-image's docstring states it the
other way round). ``scale`` is relative to the full size, so the shipped pair
is ``scale=0.25``; smaller scales area-downsample the images and scale the
disparities with them (0.125 → GT/2).

Every method runs with the defaults the bumper uses on rig scenes (no tuning
for this dataset). Only the disparity range follows the dataset, as it
follows the distances of interest on the rig: min_disparity = floor(min GT),
num_disparities = the GT's span rounded up to a multiple of 16 (7 and 64 at
the shipped size), the same for every method. The POI methods detect up to
2000 points (the thesis' 50 would make the shares meaningless).

Reference methods: ``opencv-bm`` is ``cv2.StereoBM`` with an 11x11 block
(dense SAD's window, Paper II) and ``opencv-sgbm`` ``cv2.StereoSGBM`` with a
5x5 block (sparse-edge's window), P1 = 8·25, P2 = 32·25, uniqueness 10 %,
disp12MaxDiff 1, speckle filter 100 px / 2 (OpenCV's documented settings).

Measures (CONTRACT): ``bad2`` the share of a method's output pixels with
ground truth that miss it by more than 2 px; ``density`` those pixels over
all pixels with ground truth; ``ms`` the median wall time of one run, single
thread (OpenCV and numba set to one thread while timing). POI methods also
report ``matches`` (points matched) and ``false_match_share`` (share of the
matches with ground truth that are more than 1 px off, Paper I Table 1's
measure).
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager

import cv2
import numpy as np

from bumperlab.errors import InputError
from bumperlab.registry import STEREO_METHODS
from bumperlab.stereo.dense import DEFAULTS as DENSE_DEFAULTS
from bumperlab.stereo.methods import match_pair
from bumperlab.stereo.registry import get_method
from bumperlab.stereo.sparse_edge import DEFAULTS as SPARSE_DEFAULTS

#: Size of the shipped pair relative to the Middlebury full size.
SHIPPED_SCALE = 0.25
#: The OpenCV references evaluated beside the registered methods.
REFERENCES = ("opencv-bm", "opencv-sgbm")
#: Points the POI methods detect here (set for every method with a ``max_points``).
POI_MAX_POINTS = 2000
#: Options this dataset sets, for the methods that have them.
DATASET_OPTIONS = {"max_points": POI_MAX_POINTS}
#: Block sizes of the OpenCV references.
BM_BLOCK_SIZE = DENSE_DEFAULTS["block_size"]
SGBM_BLOCK_SIZE = SPARSE_DEFAULTS["block_size"]


def eval_methods() -> tuple[str, ...]:
    """What ``stereo-eval`` runs by default: every registered method, then :data:`REFERENCES`."""
    return (*STEREO_METHODS.names(), *REFERENCES)


def load_motorcycle(scale: float = SHIPPED_SCALE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Motorcycle pair as grey images and its ground truth at ``scale``.

    Parameters
    ----------
    scale : float
        Size relative to the Middlebury full size, in (0, 0.25]; below the
        shipped 0.25 the images are area-downsampled (at least 8 px a side)
        and the disparities scaled by ``scale / 0.25``.

    Returns
    -------
    left, right : (h, w) uint8
    truth : (h, w) float32
        Disparity in pixels of this scale; ``nan`` = none.
    """
    if not 0 < scale <= SHIPPED_SCALE:
        raise ValueError(f"stereo-eval: scale must be in (0, {SHIPPED_SCALE}] (the shipped pair "
                         f"is a quarter of the full size), got {scale}")
    from skimage import data

    left, right, gt = data.stereo_motorcycle()
    gl = cv2.cvtColor(left, cv2.COLOR_RGB2GRAY)
    gr = cv2.cvtColor(right, cv2.COLOR_RGB2GRAY)
    truth = np.where(np.isfinite(gt), gt, np.nan).astype(np.float32)
    f = scale / SHIPPED_SCALE
    if f < 1.0:
        size = (max(8, round(gl.shape[1] * f)), max(8, round(gl.shape[0] * f)))
        gl = cv2.resize(gl, size, interpolation=cv2.INTER_AREA)
        gr = cv2.resize(gr, size, interpolation=cv2.INTER_AREA)
        truth = cv2.resize(truth, size, interpolation=cv2.INTER_NEAREST) * np.float32(f)
    return gl, gr, truth


def truth_range(truth: np.ndarray) -> tuple[int, int]:
    """The disparity range covering a ground truth.

    Parameters
    ----------
    truth : (h, w) float
        Disparities, pixels; nan or inf = none (at least one finite value).

    Returns
    -------
    min_disparity : int
        ``floor(min truth)``.
    num_disparities : int
        ``ceil(max truth) − min_disparity + 1`` rounded up to a multiple of 16.
    """
    g = truth[np.isfinite(truth)]
    dmin = int(math.floor(g.min()))
    n = int(math.ceil(g.max())) - dmin + 1
    return dmin, int(-(-n // 16) * 16)


def score(disparity: np.ndarray, truth: np.ndarray) -> dict:
    """bad2, density (and the 1-px false share) of one disparity map against the truth.

    Parameters
    ----------
    disparity : (h, w) float
        The method's map, pixels; nan = no output.
    truth : (h, w) float
        Ground truth, pixels; nan or inf = none.

    Returns
    -------
    dict
        ``bad2``: share of the output pixels with truth that miss it by more
        than 2 px (None without any); ``density``: those pixels over all
        pixels with truth (None without any truth); ``false_1px``: the share more than 1 px off (None
        without any); ``with_truth``: their count.
    """
    has = np.isfinite(truth)
    out = np.isfinite(disparity) & has
    n = int(out.sum())
    err = np.abs(disparity[out] - truth[out])
    return {"bad2": float(np.mean(err > 2)) if n else None,
            "density": n / int(has.sum()) if has.any() else None,
            "false_1px": float(np.mean(err > 1)) if n else None,
            "with_truth": n}


@contextmanager
def single_thread():
    """OpenCV and numba on one thread (restored afterwards).

    A context manager, for timing.

    Yields
    ------
    None
        Inside the ``with`` block ``cv2.getNumThreads()`` and
        ``numba.get_num_threads()`` are 1; both are set back on exit.
    """
    import numba

    cv_n = cv2.getNumThreads()
    nb_n = numba.get_num_threads()
    cv2.setNumThreads(1)
    numba.set_num_threads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(cv_n)
        numba.set_num_threads(nb_n)


def _opencv(kind: str, left, right, dmin: int, num: int) -> np.ndarray:
    if kind == "opencv-bm":
        m = cv2.StereoBM_create(numDisparities=num, blockSize=BM_BLOCK_SIZE)
        m.setMinDisparity(dmin)
    else:
        b = SGBM_BLOCK_SIZE
        m = cv2.StereoSGBM_create(minDisparity=dmin, numDisparities=num, blockSize=b,
                                  P1=8 * b * b, P2=32 * b * b, disp12MaxDiff=1,
                                  uniquenessRatio=10, speckleWindowSize=100, speckleRange=2)
    d = m.compute(left, right).astype(np.float32) / 16.0
    return np.where(d >= dmin, d, np.float32(np.nan)).astype(np.float32)


#: Motorcycle's calibration (Middlebury 2014 ``calib.txt``) at the shipped
#: quarter size: focal length, pixels, and baseline, metres. Only span filling
#: uses them (its span limit is metric); the ``doffs`` of 31 px is left out, so
#: spans are measured up to a third shorter in metres than they are.
MOTORCYCLE_FOCAL_PX = 3979.911 * SHIPPED_SCALE
MOTORCYCLE_BASELINE_M = 0.193001
#: Its principal points' offset at the quarter size (Middlebury's ``doffs``), pixels.
MOTORCYCLE_DOFFS_PX = 124.343 * SHIPPED_SCALE
#: Its ``ndisp`` (270 at full size) at the quarter size.
MOTORCYCLE_NDISP = 68


def _runner(method: str, left, right, dmin: int, num: int, focal_px: float, baseline_m: float):
    if method in REFERENCES:
        return lambda: _opencv(method, left, right, dmin, num)
    options = {k: v for k, v in DATASET_OPTIONS.items() if k in get_method(method).defaults}
    # span filling measures spans in metres: the pair's calibration
    return lambda: match_pair(method, left, right, min_disparity=dmin, num_disparities=num,
                              focal_px=focal_px, baseline_m=baseline_m, **options)


def evaluate_motorcycle(*, methods=None, scale: float = SHIPPED_SCALE, repeats: int = 3) -> dict:
    """Score every method on Motorcycle (CONTRACT's stereo-eval JSON).

    Parameters
    ----------
    methods : list of str, optional
        Names of :func:`eval_methods` (default all), e.g. from the command line.
    scale : float
        Relative to the Middlebury full size; 0.25 = the shipped pair.
    repeats : int
        Timed runs per method (after one untimed warm-up run); ``ms`` is
        their median.

    Returns
    -------
    dict
        ``{"dataset": "motorcycle", "methods": {name: {"bad2", "density",
        "ms", ...}}, "scale", "shape", "min_disparity", "num_disparities"}``.
    """
    left, right, truth = load_motorcycle(scale)
    focal_px = MOTORCYCLE_FOCAL_PX * (left.shape[1] / 741.0)
    out = evaluate_pair(left, right, truth, focal_px=focal_px, baseline_m=MOTORCYCLE_BASELINE_M,
                        dataset="motorcycle", methods=methods, repeats=repeats)
    return {**out, "scale": scale}


def evaluate_pair(left: np.ndarray, right: np.ndarray, truth: np.ndarray, *, focal_px: float,
                  baseline_m: float, dataset: str, ndisp: int | None = None, methods=None,
                  repeats: int = 3) -> dict:
    """Score every method on one rectified pair with a ground truth.

    The disparity range follows the ground truth (:func:`truth_range`),
    capped by the dataset's ``ndisp`` where it gives one; no other setting
    follows the dataset.

    Parameters
    ----------
    left, right : (h, w) uint8
    truth : (h, w) float
        Left disparity, pixels; nan = unknown.
    focal_px, baseline_m : float
        The pair's calibration (pixels, metres), for span filling's metric limit.
    dataset : str
        Its name in the output.
    ndisp : int, optional
        The dataset's bound on the disparity range.
    methods, repeats
        As :func:`evaluate_motorcycle`.

    Returns
    -------
    dict
        ``{"dataset", "methods", "shape", "min_disparity", "num_disparities"}``.
    """
    known = eval_methods()
    chosen = list(known if methods is None else methods)
    unknown = [m for m in chosen if m not in known]
    if unknown:   # the names come from the command line (--methods): the user's input
        raise InputError(f"stereo-eval: unknown method(s) {', '.join(unknown)}; one of "
                         f"{', '.join(known)}")
    if repeats < 1:
        raise ValueError(f"stereo-eval: repeats must be >= 1, got {repeats}")
    dmin, num = truth_range(truth)
    if ndisp is not None:
        num = min(num, max(16, -(-(int(ndisp) - dmin) // 16) * 16))
    results = {}
    with single_thread():
        for method in chosen:
            run = _runner(method, left, right, dmin, num, focal_px, baseline_m)
            disparity = run()  # warm-up (compiles numba kernels on a cold cache)
            times = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                disparity = run()
                times.append((time.perf_counter() - t0) * 1e3)
            s = score(disparity, truth)
            entry = {"bad2": s["bad2"], "density": s["density"], "ms": float(np.median(times))}
            if method not in REFERENCES and get_method(method).point_matcher:
                entry["matches"] = int(np.isfinite(disparity).sum())
                entry["false_match_share"] = s["false_1px"]
            results[method] = entry
    return {"dataset": dataset, "methods": results, "shape": list(left.shape),
            "min_disparity": dmin, "num_disparities": num}
