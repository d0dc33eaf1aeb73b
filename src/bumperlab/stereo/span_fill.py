"""Span filling: depth for the untextured inside of a surface bounded by edges.

Sparse edge stereo measures a surface only where it has edges: a black plate
or the lying cylinder of the standards, seen at 3 m, gets points along its
outline and none inside (Paper IV's low rates on items A–C). Between two edge
pixels of one row (or column) of about the same inverse depth, with nothing
but a flat grey level in between, the simplest surface consistent with all
three images is the plane through them: inverse depth is affine in image
coordinates on a plane, so it is interpolated linearly. A span is filled
only when everything the images say agrees with that plane:

``span_fill_m``
    The span is at most this long in metres at its depth (``g / (f·ρ)``):
    0.3 m bridges a 0.2 m cylinder, not the 1.8 m between the frame's legs.
``max_step_px``, ``max_slope``
    The ends agree to ``max_step_px + max_slope·g`` pixels of disparity.
``noise_ratio``, ``noise_floor``, ``photo_offset_max``
    Relative to the images' own noise σ (a dark surface carries 6–10 grey
    levels after gamma, a white one 1–3, estimated from neighbouring pixels
    of the span): the span's grey variance about its least-squares line
    stays below ``noise_ratio``·σ² + ``noise_floor``/2, and every other view,
    sampled where the plane maps each pixel, differs from it by a variance
    below ``noise_ratio``·2σ² + ``noise_floor`` and a mean within
    ``photo_offset_max``. A textured background seen through a hole fails.
``ground_margin``
    Figure or ground: the span's mean grey differs (by 3 σ of the means'
    noise plus this) from the grey beyond at least one of its ends; the wall
    seen between two bars is the wall beyond them too.
``short_px``
    Gaps up to this long (a failed match along an edge) need the ends only.

What it cannot tell: a hole narrower than ``span_fill_m``, bounded by edges
at one depth, showing a *uniform* background unlike its surroundings, is
filled (the aperture problem); for the bumper that errs towards stopping.
Numba kernels over rows and columns; nothing here looks at the scene.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from bumperlab.stereo.bits import row_numbers

#: Defaults of :func:`span_fill` (the sparse-edge method's).
DEFAULTS = dict(span_fill_m=0.3, max_step_px=1.0, max_slope=0.1, short_px=2,
                noise_ratio=2.0, noise_floor=16.0, photo_offset_max=20.0,
                ground_margin=4.0)


@njit(cache=True, inline="always")  # no per-call reference counting
def _outside_mean(ref, rho, y, x, dy, dx, max_skip, n_out):
    """Mean grey of ``n_out`` pixels beyond the structure an end pixel belongs to.

    Walks from (y, x) along (dy, dx) over the run of known depths (the edge's
    band, or a whole thin bar) for at most ``max_skip`` pixels, then averages
    the next ``n_out`` pixels; nan when they leave the image.
    """
    h, w = ref.shape
    k = 1
    while k <= max_skip:
        yy = y + dy * k
        xx = x + dx * k
        if yy < 0 or yy >= h or xx < 0 or xx >= w:
            return np.nan
        if rho[yy, xx] != rho[yy, xx]:
            break
        k += 1
    s = 0.0
    for j in range(n_out):
        yy = y + dy * (k + j)
        xx = x + dx * (k + j)
        if yy < 0 or yy >= h or xx < 0 or xx >= w:
            return np.nan
        s += float(ref[yy, xx])
    return s / n_out


@njit(cache=True, inline="always")  # no per-call reference counting
def _span_ok(ref, rho, other, axis_other, scale, y0, x0, dy, dx, g, rho0, rho1, short_px,
             noise_ratio, noise_floor, offset_max, ground_margin):
    """Whether the ``g`` pixels after (y0, x0) along (dy, dx) look like one plane.

    The reference's own pixel-to-pixel differences measure its noise; the
    span's grey variance about a line and, per other view (``axis_other`` 0 = Right,
    displaced along x by −scale·ρ; 1 = Up, along y by +scale·ρ), the variance
    of reference − view must stay within ``noise_ratio`` times that noise
    (plus ``noise_floor``, grey levels²).
    """
    # a one-pixel span has no pixel-to-pixel difference to measure noise by
    # (nor a line to fit): it is accepted as a short one is
    if g <= short_px or g < 2:
        return True
    h, w = ref.shape
    # the span's own pixels (the ends are edge pixels, half background)
    s = 0.0
    s2 = 0.0
    sk = 0.0
    skk = 0.0
    skv = 0.0
    adj = 0.0
    prev = 0.0
    for k in range(1, g + 1):
        v = float(ref[y0 + dy * k, x0 + dx * k])
        s += v
        s2 += v * v
        sk += k
        skk += k * k
        skv += k * v
        if k > 1:
            adj += (v - prev) * (v - prev)
        prev = v
    n0 = g
    noise = 0.5 * adj / (n0 - 1)       # E[(a−b)²] = 2σ² for independent noise
    limit = noise_ratio * 2.0 * noise + noise_floor
    # flat up to a linear shading: the variance about the least-squares line
    var_v = s2 / n0 - (s / n0) ** 2
    var_k = skk / n0 - (sk / n0) ** 2
    cov = skv / n0 - (sk / n0) * (s / n0)
    if var_v - cov * cov / var_k > 0.5 * limit:
        return False
    # figure or ground: a span as grey as what lies beyond both its ends is
    # more likely the background seen between two thin things than a surface
    span_mean = s / n0
    before = _outside_mean(ref, rho, y0, x0, -dy, -dx, 8, 4)
    after = _outside_mean(ref, rho, y0 + dy * (g + 1), x0 + dx * (g + 1), dy, dx, 8, 4)
    tol = 3.0 * np.sqrt(noise * (1.0 / n0 + 0.25)) + ground_margin
    if not (abs(before - span_mean) > tol or abs(after - span_mean) > tol):
        return False        # (nan compares False: an end at the border counts as ground)
    for v in range(other.shape[0]):
        s = 0.0
        s2 = 0.0
        n = 0
        for k in range(1, g + 1):
            y = y0 + dy * k
            x = x0 + dx * k
            d = scale[v] * (rho0 + (rho1 - rho0) * k / (g + 1))
            if axis_other[v] == 0:
                xf = x - d
                xi = int(np.floor(xf))
                if xi < 0 or xi + 1 >= w:
                    continue
                t = xf - xi
                val = (1.0 - t) * other[v, y, xi] + t * other[v, y, xi + 1]
            else:
                yf = y + d
                yi = int(np.floor(yf))
                if yi < 0 or yi + 1 >= h:
                    continue
                t = yf - yi
                val = (1.0 - t) * other[v, yi, x] + t * other[v, yi + 1, x]
            diff = float(ref[y, x]) - val
            s += diff
            s2 += diff * diff
            n += 1
        if n < 0.8 * g:
            return False
        if abs(s / n) > offset_max or s2 / n - (s / n) ** 2 > limit:
            return False
    return True


@njit(cache=True)
def _fill(rho, ref, other, axis_other, scale, fx, span_m, step_px, slope, short_px,
          noise_ratio, noise_floor, offset_max, ground_margin, d_scale, out, count):
    """Fill the spans of ``rho`` along rows and columns into ``out``, in one sweep.

    The sweep runs row by row (the arrays' memory order); each column keeps
    its last known pixel, so column spans close as their lower end is reached.
    """
    h, w = rho.shape
    reach = 0.5 * span_m * fx       # longest span, pixels, per unit of ρ0 + ρ1
    last_y = np.full(w, -1, np.int64)
    last_rho_col = np.zeros(w, np.float32)
    bits = rho.view(np.uint32)
    xs = np.empty(w, np.int64)
    for y in range(h):
        last_x = -1
        last_rho = np.float32(0.0)
        # the row's known pixels (a few %: 32 pixels per vector test) in
        # increasing order; the NaN between them are the gaps
        n = row_numbers(bits, y, 0, w, xs)
        for i in range(n):
            x = xs[i]
            r = rho[y, x]
            # the row span ending here, then the column span. The span's
            # tests and filling are written out in this loop, not a helper:
            # numba gives every array argument of a call in a loop an atomic
            # reference count (about 0.2 ms a frame for 7 arrays).
            for along_col in range(2):
                if along_col:
                    y0, x0, dy, dx, rho0 = last_y[x], x, 1, 0, last_rho_col[x]
                    g = y - y0 - 1
                else:
                    y0, x0, dy, dx, rho0 = y, last_x, 0, 1, last_rho
                    g = x - x0 - 1
                if y0 < 0 or x0 < 0 or g <= 0 or g > reach * (r + rho0):
                    continue
                if abs(r - rho0) * d_scale > step_px + slope * g:
                    continue
                if not _span_ok(ref, rho, other, axis_other, scale, y0, x0, dy, dx, g, rho0, r,
                                short_px, noise_ratio, noise_floor, offset_max, ground_margin):
                    continue
                for k in range(1, g + 1):
                    yy = y0 + dy * k
                    xx = x0 + dx * k
                    v = rho0 + (r - rho0) * k / (g + 1)
                    if count[yy, xx] == 0:
                        out[yy, xx] = v
                    else:
                        out[yy, xx] += v
                    count[yy, xx] += 1
            last_x = x
            last_rho = r
            last_y[x] = y
            last_rho_col[x] = r


def span_fill(inverse_depth: np.ndarray, left: np.ndarray, *, focal_px: float,
              right: np.ndarray | None = None, baseline_lr_m: float = 0.0,
              up: np.ndarray | None = None, baseline_ul_m: float = 0.0,
              focal_ul_px: float | None = None,
              span_fill_m: float = DEFAULTS["span_fill_m"],
              max_step_px: float = DEFAULTS["max_step_px"],
              max_slope: float = DEFAULTS["max_slope"],
              short_px: int = DEFAULTS["short_px"],
              noise_ratio: float = DEFAULTS["noise_ratio"],
              noise_floor: float = DEFAULTS["noise_floor"],
              photo_offset_max: float = DEFAULTS["photo_offset_max"],
              ground_margin: float = DEFAULTS["ground_margin"]) -> np.ndarray:
    """Inverse depth of the flat spans between edges of one depth (module docstring).

    Parameters
    ----------
    inverse_depth, left : (h, w) float32, (h, w) uint8
        Fused 1/Z, 1/m, ``nan`` where unknown (not modified); the reference.
    focal_px : float
        Left–Right focal length, pixels (spans are measured with it).
    right, up : (h, w) uint8 or None
        The other views, at least one (each checks every span).
    baseline_lr_m, baseline_ul_m, focal_ul_px : float
        Their baselines, metres; Up–Left focal length, pixels (default
        ``focal_px``).
    span_fill_m, max_step_px, max_slope, short_px : float
        Longest span, metres at its depth (0 turns filling off); agreement of
        the ends, pixels and pixels per pixel of span; gaps up to
        ``short_px`` pixels need only that agreement (module docstring).
    noise_ratio, noise_floor, photo_offset_max, ground_margin : float
        Flatness and photometric limits relative to the span's own noise
        (dimensionless; grey levels²); the largest mean grey difference from
        another view and the least from the ground beyond, grey levels.

    Returns
    -------
    filled : (h, w) float32
        1/Z on the filled spans (the mean where a row and a column span
        overlap), ``nan`` elsewhere (also where ``inverse_depth`` is known).

    Examples
    --------
    A plate at 2 m (ρ = 0.5, disparity 50 px) with its two edges matched:

    >>> left = np.full((20, 200), 150, np.uint8); left[:, 60:81] = 40
    >>> right = np.roll(left, -50, axis=1)
    >>> rho = np.full((20, 200), np.nan, np.float32); rho[:, 60] = rho[:, 80] = 0.5
    >>> filled = span_fill(rho, left, focal_px=500.0, right=right, baseline_lr_m=0.2)
    >>> bool(np.isfinite(filled[:, 61:80]).all()), float(filled[5, 70])
    (True, 0.5)
    """
    rho = np.ascontiguousarray(inverse_depth, np.float32)
    if rho.ndim != 2 or left.shape != rho.shape:
        raise ValueError(f"span_fill: inverse depth {rho.shape} and left image {left.shape} "
                         "must be the same 2D shape")
    views, axes, scales = [], [], []
    if right is not None:
        views.append(right)
        axes.append(0)
        scales.append(focal_px * baseline_lr_m)
    if up is not None:
        views.append(up)
        axes.append(1)
        scales.append((focal_ul_px or focal_px) * baseline_ul_m)
    if not views:
        raise ValueError("span_fill: needs the right or the up image")
    for v in views:
        if v.shape != rho.shape:
            raise ValueError(f"span_fill: other view {v.shape} differs from {rho.shape}")
    if min(span_fill_m, max_step_px, max_slope, short_px, noise_ratio, noise_floor,
           photo_offset_max, ground_margin) < 0:
        raise ValueError("span_fill: the span and agreement limits must be >= 0")
    out = np.full(rho.shape, np.nan, np.float32)
    if span_fill_m == 0:
        return out
    other = np.ascontiguousarray(np.stack(views), np.uint8)
    axis_other = np.asarray(axes, np.int64)
    scale = np.asarray(scales, np.float64)
    count = np.zeros(rho.shape, np.uint8)
    args = (float(focal_px), float(span_fill_m), float(max_step_px), float(max_slope),
            int(short_px), float(noise_ratio), float(noise_floor), float(photo_offset_max),
            float(ground_margin), float(scales[0]))
    ref = np.ascontiguousarray(left, np.uint8)
    _fill(rho, ref, other, axis_other, scale, *args, out, count)
    _average(out, count)
    return out


@njit(cache=True)
def _average(out, count):
    """Mean of the row and column values where both filled a pixel (in place)."""
    h, w = out.shape
    for y in range(h):
        for x in range(w):
            if count[y, x] > 1:
                out[y, x] /= count[y, x]


@njit(cache=True)
def _merge(filled, inverse_depth, source, bit):
    h, w = filled.shape
    n = 0
    for y in range(h):
        for x in range(w):
            v = filled[y, x]
            if v == v:
                inverse_depth[y, x] = v
                source[y, x] |= bit
                n += 1
    return n


def merge_fill(filled: np.ndarray, inverse_depth: np.ndarray, source: np.ndarray,
               bit: int) -> int:
    """Write :func:`span_fill`'s values into a fused map, in place.

    Parameters
    ----------
    filled : (h, w) float32
        :func:`span_fill`'s output (nan = not filled).
    inverse_depth : (h, w) float32
        The fused map, modified where ``filled`` has a value.
    source : (h, w) uint8
        Its source bits; ``bit`` is set where filled.
    bit : int

    Returns
    -------
    int
        The number of filled pixels.
    """
    if not (filled.shape == inverse_depth.shape == source.shape):
        raise ValueError(f"merge_fill: shapes differ: {filled.shape}, {inverse_depth.shape}, "
                         f"{source.shape}")
    return int(_merge(np.ascontiguousarray(filled, np.float32), inverse_depth, source,
                      np.uint8(bit)))
