"""Winner-takes-all on whole cost rows and volumes, under the constraints of
:mod:`~bumperlab.stereo.constraints` (the POI matcher's entry, and any cost volume's).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from bumperlab.stereo.constants import INF_COST
from bumperlab.stereo.constraints import check_range, decide_pixels

def row_workspace(D: int, dtype, inf: int, width: int):
    """The buffers :func:`finish_row` works in.

    Parameters
    ----------
    D : int
        Disparities of the cost rows.
    dtype : numpy dtype
        The costs' type.
    inf : int
        Its "no candidate" cost (unused: the buffers are filled by the
        kernels; kept so every caller passes one signature).
    width : int
        Pixels per row, ``w``.

    Returns
    -------
    kidx : (D,) int16
        ``D − 1 … 0``: the disparity index of each slot.
    scratch : (D,) int16
        Uninitialised work space.
    rbest : (w + D,) ``dtype``
        Uninitialised: each target slot's best cost.
    best : (w,) ``dtype``
        Uninitialised: each pixel's best cost.
    """
    kidx = np.arange(D - 1, -1, -1).astype(np.int16)
    return kidx, np.empty(D, np.int16), np.empty(width + D, dtype), np.empty(width, dtype)


@njit(cache=True)
def finish_row(C, computed, dmin, margin, ratio, lr_tol, subpixel, inf, kidx, scratch, rbest,
               best, out_disp, out_bits):
    """WTA + uniqueness + left–right check + sub-pixel on one row of costs.

    The entry point of the matchers that build a whole cost row themselves
    (POI, :func:`winner_takes_all`): pass 1 (best costs), then
    :func:`~bumperlab.stereo.constraints.decide_pixels` (the window kernel
    fuses pass 1 with its window sums).

    Parameters
    ----------
    C : (w, D) uint8, int16 or int32
        Costs of the row in *descending* disparity order: ``C[x, j]`` is the
        cost at disparity index ``k = D − 1 − j`` (d = dmin + k), whose target
        pixel is ``xt = x − dmin − D + 1 + j``; so a target row and a target
        pixel's candidates are both contiguous. Only rows ``x`` with
        ``computed[x]`` are read, and only slots whose target pixel is at
        least ``margin`` inside the image (``xt >= margin``).
    computed : (w,) bool
        Reference pixels whose costs were evaluated.
    dmin : int
    margin : int
        Window radius: candidates with ``xt < margin`` do not exist.
    ratio : float
        Uniqueness ratio (fraction).
    lr_tol : int
        Left–right tolerance in pixels; < 0 disables the check.
    subpixel : bool
    inf : int
        The "no candidate" cost of ``C``'s type (entries >= inf are none).
    kidx, scratch, rbest, best
        Work space from :func:`row_workspace`.
    out_disp : (w,) float32
        Receives the disparity of accepted pixels (left untouched elsewhere).
    out_bits : (w,) uint8
        Receives the reason bits of rejected pixels (OR-ed in).
    """
    w = C.shape[0]
    D = C.shape[1]
    top = dmin + D - 1 + margin  # slot j exists when j >= top - x
    # pass 1, per evaluated pixel: its best cost C1 and (for the left-right
    # check) the best cost of every target pixel, a scatter-min along the
    # pixel's diagonal (rbest[x + j] is target pixel x − dmin − D + 1 + j)
    if lr_tol >= 0:
        rbest[:] = inf
    for x in range(w):
        if not computed[x]:
            continue
        j0 = max(0, top - x)
        c = C[x, min(j0, D - 1)]
        if lr_tol >= 0:
            for t in range(D - j0):
                v = C[x, j0 + t]
                c = min(c, v)
                rbest[x + j0 + t] = min(rbest[x + j0 + t], v)
        else:
            for t in range(D - j0):
                c = min(c, C[x, j0 + t])
        best[x] = c
    # pass 2 on the list of evaluated pixels
    xs = np.empty(w, np.uint64)
    n = 0
    for x in range(w):
        xs[n] = x
        n += computed[x]
    excl = np.zeros(2 * D + 1, C.dtype)
    excl[D - 1:D + 2] = inf
    decide_pixels(C, computed, xs, n, D, dmin, margin, False, ratio, lr_tol, subpixel, inf, kidx,
                  excl, rbest, best, out_disp, out_bits, np.empty((0, 2), np.float32))


@njit(cache=True)
def _wta_volume(volume, evaluated, dmin, ratio, lr_tol, subpixel, inf, kidx, scratch, rbest,
                best, out_disp, out_bits):
    for y in range(volume.shape[0]):
        finish_row(volume[y], evaluated[y], dmin, 0, ratio, lr_tol, subpixel, inf, kidx, scratch,
                   rbest, best, out_disp[y], out_bits[y])


def winner_takes_all(cost_volume: np.ndarray, *, min_disparity: int = 0,
                     uniqueness_ratio: float = 0.0, lr_tolerance: int = 1,
                     subpixel: bool = True, evaluated: np.ndarray | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Disparities from a full cost volume with the constraints of this module.

    Parameters
    ----------
    cost_volume : (h, w, D) integer
        ``cost_volume[y, x, k]`` is the cost of reference pixel (y, x) at
        disparity ``min_disparity + k`` (match at x − d), >= 0; values
        >= 2**22 − 1 (``INF_COST``) mean "no candidate". D <= 512.
    min_disparity : int
    uniqueness_ratio : float
        Reject when (C2 − C1)/C1 < this (a fraction).
    lr_tolerance : int
        Left–right check tolerance, px; < 0 disables it.
    subpixel : bool
    evaluated : (h, w) bool, optional
        Pixels whose costs are meaningful (default all).

    Returns
    -------
    disparity : (h, w) float32
        ``nan`` where rejected or not evaluated.
    invalid : (h, w) uint8
        Reason bits of the rejected pixels (0 for unevaluated ones).

    Examples
    --------
    >>> vol = np.full((1, 8, 4), 50, np.int32)
    >>> vol[0, 5:, 2] = 1                     # pixels 5..7 match best at d = 2
    >>> d, bits = winner_takes_all(vol, lr_tolerance=-1, subpixel=False)
    >>> d[0, 5:].tolist()
    [2.0, 2.0, 2.0]
    """
    v = np.asarray(cost_volume)
    if v.ndim != 3 or v.shape[2] < 1:
        raise ValueError(f"winner_takes_all: cost_volume must be (h, w, D), got {v.shape}")
    check_range(min_disparity, v.shape[2])
    if not np.issubdtype(v.dtype, np.integer):
        raise TypeError(f"winner_takes_all: costs must be integers, got {v.dtype}")
    v = np.clip(v, 0, INF_COST).astype(np.int32)
    ev = (np.ones(v.shape[:2], bool) if evaluated is None
          else np.ascontiguousarray(evaluated, dtype=bool))
    if ev.shape != v.shape[:2]:
        raise ValueError(f"winner_takes_all: evaluated must be {v.shape[:2]}, got {ev.shape}")
    disp = np.full(v.shape[:2], np.nan, np.float32)
    bits = np.zeros(v.shape[:2], np.uint8)
    D = v.shape[2]
    work = row_workspace(D, np.int32, INF_COST, v.shape[1])
    _wta_volume(np.ascontiguousarray(v[:, :, ::-1]), ev, int(min_disparity),
                float(uniqueness_ratio), int(lr_tolerance), bool(subpixel), INF_COST, *work,
                disp, bits)
    return disp, bits
