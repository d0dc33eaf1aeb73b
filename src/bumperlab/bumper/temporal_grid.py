"""The temporal bumper's evidence grid: numba kernels over a rolling 2D world grid.

The grid is a square of ``side`` x ``side`` slots that tiles the world
frame periodically: world cell (i, j) = floor(x / cell), floor(y / cell)
lives in slot (i mod side, j mod side), and the slot remembers which cell it
holds; a slot met with another cell's key is that cell's first observation
(the old one lies more than ``side * cell / 2`` away, beyond every point the
filter is given). So the vehicle moves through the grid and nothing is ever
copied.

Per slot: the log-odds of "occupied" (hits add, misses subtract, clamped),
the hit history of the last 32 frames as bits (bit 0 = the frame the slot
was last touched in; aged lazily by shifting), and the last frame with a
hit. Frames are counted by the caller (one per update).
"""

from __future__ import annotations

import numba
import numpy as np

#: Key of a slot that holds no cell yet.
NO_CELL = np.iinfo(np.int32).min
#: Cells beside a hit cell (either side) whose past hits count for an object
#: crossing the path (see :func:`_approach_confirmed`; more let the layers of
#: a rendered rig's phantoms confirm each other).
LATERAL_CELLS = 2
#: Bearing bins of the nearest hit per bearing: 0.5 degrees each (a 0.1 m
#: cell at 11 m).
BEARING_BINS = 720


def new_state(side: int) -> dict:
    """Fresh slot arrays for a ``side`` x ``side`` grid (see the module notes)."""
    n = int(side) * int(side)
    return {"key_x": np.full(n, NO_CELL, np.int32), "key_y": np.full(n, NO_CELL, np.int32),
            "log_odds": np.zeros(n, np.float32), "history": np.zeros(n, np.uint32),
            "last_frame": np.full(n, -1, np.int64), "hit_frame": np.full(n, -1, np.int64),
            "count": np.zeros(n, np.int32), "count_frame": np.full(n, -1, np.int64),
            "conf": np.zeros(n, np.bool_), "conf_frame": np.full(n, -1, np.int64)}


@numba.njit(cache=True, inline="always")
def _slot(wx, wy, cell, side):
    kx = np.int64(np.floor(wx / cell))
    ky = np.int64(np.floor(wy / cell))
    m = side - 1                       # side is a power of two: & wraps negatives too
    return (kx & m) * side + (ky & m), np.int32(kx), np.int32(ky)


@numba.njit(cache=True, inline="always")
def world_cell(wx, wy, cell):
    """Integer world cell of (x, y), metres."""
    return np.int32(np.floor(wx / cell)), np.int32(np.floor(wy / cell))


@numba.njit(cache=True, inline="always")
def _touch(s, kx, ky, frame, key_x, key_y, log_odds, history, last_frame, hit_frame):
    """Bring slot s to this frame: a new cell starts empty, an old one ages."""
    if key_x[s] != kx or key_y[s] != ky:
        key_x[s] = kx
        key_y[s] = ky
        log_odds[s] = 0.0
        history[s] = 0
        hit_frame[s] = -1
    else:
        age = frame - last_frame[s]
        history[s] = history[s] << np.uint32(age) if age < 32 else np.uint32(0)
    last_frame[s] = frame


@numba.njit(cache=True, inline="always")
def _popcount(v):
    v = v - ((v >> 1) & 0x55555555)
    v = (v & 0x33333333) + ((v >> 2) & 0x33333333)
    return (((v + (v >> 4)) & 0x0F0F0F0F) * 0x01010101 & 0xFFFFFFFF) >> 24


@numba.njit(cache=True, inline="always")
def _confirmed(s, frame, confirm, window, log_odds, history, last_frame):
    """N of the last M frames hit, and the log-odds above even."""
    age = frame - last_frame[s]
    if age >= window or log_odds[s] <= 0.0:
        return False
    bits = (np.int64(history[s]) << age) & ((np.int64(1) << window) - 1)
    return _popcount(bits) >= confirm


@numba.njit(cache=True, inline="always")
def _aged_bits(s, frame, window, history, last_frame):
    age = frame - last_frame[s]
    if age >= window:
        return np.int64(0)
    return (np.int64(history[s]) << age) & ((np.int64(1) << window) - 1)


@numba.njit(cache=True)
def _approach_confirmed(s, kx, ky, frame, cell, side, confirm, window, heading, approach,
                        key_x, key_y, history, last_frame, hit_frame, lateral=LATERAL_CELLS):
    """N of M with the hits an object coming at up to the approach speed
    could have left in the cells ahead of this one (along ``heading``) or
    beside it (either side), never behind (a phantom that drifts forward
    with the truck left its past hits behind), and only from cells it has
    left (not hit this frame)."""
    own = _aged_bits(s, frame, window, history, last_frame)
    acc = own
    cx, cy = (kx + 0.5) * cell, (ky + 0.5) * cell
    for arm in range(3):               # ahead, left, right
        if arm == 0:
            dx, dy = heading[0], heading[1]
        elif arm == 1:
            dx, dy = -heading[1], heading[0]
        else:
            dx, dy = heading[1], -heading[0]
        for j in range(len(approach) if arm == 0 else min(len(approach), lateral)):
            s2, kx2, ky2 = _slot(cx + (j + 1) * cell * dx, cy + (j + 1) * cell * dy, cell, side)
            if key_x[s2] != kx2 or key_y[s2] != ky2 or s2 == s:
                continue
            bits = _aged_bits(s2, frame, window, history, last_frame)
            # a mover has left the cells it came from; something still there
            # now (a farther layer of the same phantoms) vouches for nothing
            if not bits & 1 and hit_frame[s2] != frame:
                acc |= bits & np.int64(approach[j])
    return acc != own and _popcount(acc) >= confirm


@numba.njit(cache=True, nogil=True)
def hit_cells(points, band, footprint, pose, origin_xy, frame, cell, side, confirm, window,
              min_points, hit_lo, max_lo, approach, key_x, key_y, log_odds, history,
              last_frame, hit_frame, count, count_frame, conf, conf_frame, nearest):
    """Add this frame's hits; which points are confirmed, and the nearest hit per bearing.

    Parameters
    ----------
    points : (K, 3) float
        Vehicle frame, z = height above the floor, metres.
    band : (3,) float
        Points count if ``band[0] < z <= band[1]``, within ``band[2]`` of the
        vehicle origin (horizontally), metres.
    footprint : (4,) float
        x0, x1, y0, y1 (vehicle frame, metres) of the box whose points cast
        :func:`miss_cells`' shadows (the detection volume's footprint).
    pose : (3,) float
        Vehicle in the world: x, y (metres), yaw (radians).
    origin_xy : (2,) float
        Sensor origin in the vehicle frame, metres (for the bearings).
    frame, cell, side
        Frame number; cell side, metres; slots per grid side (a power of 2).
    confirm, window : int
        N of M (:func:`_confirmed`).
    min_points : int
        A cell is hit when it holds this many of the frame's points (a lone
        point in a cell is the scattered mismatch every frame has).
    approach : (J,) int64
        Bit masks (bit k = k frames ago) of the hits that count from the
        cells 1..J ahead of a hit cell along the truck's heading and beside
        it (:func:`approach_masks`); empty: none.
    hit_lo, max_lo, key_x ... count_frame
        Log-odds per hit frame, its clamp; slot arrays (:func:`new_state`, in place).
    nearest : (BEARING_BINS,) float
        Set to the horizontal range of the nearest footprint point per
        bearing bin from ``origin_xy`` (inf where none), metres.

    Returns
    -------
    confirmed : (K,) bool
        Points in a confirmed cell.
    world_xy : (K, 2) float
        World (x, y) of every point, metres.
    """
    c, s_ = np.cos(pose[2]), np.sin(pose[2])
    heading = np.array([c, s_])
    n = len(points)
    confirmed = np.zeros(n, np.bool_)
    world_xy = np.empty((n, 2))
    slots = np.full(n, -1, np.int64)
    nearest[:] = np.inf
    for i in range(n):                 # where each point falls, and the count per cell
        x, y, z = points[i, 0], points[i, 1], points[i, 2]
        wx, wy = c * x - s_ * y + pose[0], s_ * x + c * y + pose[1]
        world_xy[i, 0] = wx
        world_xy[i, 1] = wy
        if not (z > band[0] and z <= band[1] and x * x + y * y <= band[2] * band[2]
                and np.isfinite(x) and np.isfinite(y)):
            continue
        s, kx, ky = _slot(wx, wy, cell, side)
        slots[i] = s
        if count_frame[s] != frame:
            count_frame[s] = frame
            count[s] = 0
        count[s] += 1
        if footprint[0] <= x <= footprint[1] and footprint[2] <= y <= footprint[3]:
            dx, dy = x - origin_xy[0], y - origin_xy[1]
            b = int((np.arctan2(dy, dx) + np.pi) * (BEARING_BINS / (2.0 * np.pi)))
            b = b % BEARING_BINS
            r = np.sqrt(dx * dx + dy * dy)
            if r < nearest[b]:
                nearest[b] = r
    for i in range(n):                 # the hits, and what they confirm
        s = slots[i]
        if s < 0:
            continue
        kx, ky = world_cell(world_xy[i, 0], world_xy[i, 1], cell)
        same = key_x[s] == kx and key_y[s] == ky
        if count[s] >= min_points and not (same and hit_frame[s] == frame):
            _touch(s, kx, ky, frame, key_x, key_y, log_odds, history, last_frame, hit_frame)
            history[s] |= np.uint32(1)
            log_odds[s] = min(log_odds[s] + hit_lo, max_lo)
            hit_frame[s] = frame
            same = True
        # final for this frame: later points of the cell change nothing, misses skip it
        if not same:
            continue
        if conf_frame[s] != frame:
            conf_frame[s] = frame
            conf[s] = _confirmed(s, frame, confirm, window, log_odds, history, last_frame)
            if not conf[s] and hit_frame[s] == frame and len(approach):
                conf[s] = _approach_confirmed(s, kx, ky, frame, cell, side, confirm, window,
                                              heading, approach, key_x, key_y, history,
                                              last_frame, hit_frame)
        confirmed[i] = conf[s]
    return confirmed, world_xy


@numba.njit(cache=True, nogil=True)
def miss_cells(samples, sample_range, sample_bin, nearest, margin, pose, frame, cell, side,
               miss_lo, min_lo, key_x, key_y, log_odds, history, last_frame, hit_frame):
    """Subtract a miss from every seen cell in front of the nearest hit on its bearing.

    Parameters
    ----------
    samples : (S, 2) float
        Vehicle-frame (x, y) of the places the sensor sees (spaced at most
        half a cell apart), metres.
    sample_range : (S,) float
        Their horizontal range from the sensor origin, metres.
    sample_bin : (S,) int64
        Their bearing bin.
    nearest : (BEARING_BINS,) float
        Nearest hit per bearing bin, metres (from :func:`hit_cells`, widened).
    margin : float
        A sample counts as free only this much in front of the nearest hit, metres.
    pose, frame, cell, side, key_x ... hit_frame
        As :func:`hit_cells`.
    miss_lo, min_lo : float
        Log-odds subtracted per miss frame; its lower clamp.

    Returns
    -------
    int
        Cells missed.
    """
    c, s_ = np.cos(pose[2]), np.sin(pose[2])
    n_missed = 0
    for i in range(len(samples)):
        if sample_range[i] >= nearest[sample_bin[i]] - margin:
            continue
        x, y = samples[i, 0], samples[i, 1]
        s, kx, ky = _slot(c * x - s_ * y + pose[0], s_ * x + c * y + pose[1], cell, side)
        if key_x[s] == kx and key_y[s] == ky and last_frame[s] == frame:
            continue                       # hit, or missed already, this frame
        _touch(s, kx, ky, frame, key_x, key_y, log_odds, history, last_frame, hit_frame)
        log_odds[s] = max(log_odds[s] - miss_lo, min_lo)
        n_missed += 1
    return n_missed


@numba.njit(cache=True, nogil=True)
def held_points(world, frame, cell, side, confirm, window, key_x, key_y, log_odds, history,
                last_frame, hit_frame):
    """Which remembered points (world x, y) lie in cells still confirmed but not hit this frame."""
    keep = np.zeros(len(world), np.bool_)
    for i in range(len(world)):
        s, kx, ky = _slot(world[i, 0], world[i, 1], cell, side)
        if key_x[s] != kx or key_y[s] != ky or hit_frame[s] == frame:
            continue
        keep[i] = _confirmed(s, frame, confirm, window, log_odds, history, last_frame)
    return keep


@numba.njit(cache=True, nogil=True)
def gather(points, world_xy, mask):
    """The masked points, in the vehicle frame and in the world (x, y; z kept)."""
    k = 0
    for i in range(len(mask)):
        k += mask[i]
    vehicle = np.empty((k, 3))
    world = np.empty((k, 3))
    j = 0
    for i in range(len(mask)):
        if mask[i]:
            vehicle[j, 0], vehicle[j, 1], vehicle[j, 2] = points[i, 0], points[i, 1], points[i, 2]
            world[j, 0], world[j, 1], world[j, 2] = world_xy[i, 0], world_xy[i, 1], points[i, 2]
            j += 1
    return vehicle, world


def approach_masks(cell_m: float, window: int, frame_period_s: float,
                   approach_mps: float) -> np.ndarray:
    """Which past hits of the cells ahead count for a hit cell (see :func:`hit_cells`).

    An object coming toward the truck at up to ``approach_mps`` that is in
    a cell now was, k frames ago, at most ``approach_mps * k * period``
    farther ahead: the hit of cell j ahead (j >= 1) counts from the age k at
    which its near edge, ``(j - 1) * cell_m`` beyond the cell's far edge,
    is within that reach.

    Returns
    -------
    (J,) int64
        Mask of ages per cell ahead, j = 1..J (empty if the reach is nil).
    """
    reach = approach_mps * frame_period_s
    if not (reach > 0 and np.isfinite(reach)):
        return np.zeros(0, np.int64)
    masks = []
    for j in range(1, 33):
        ages = [k for k in range(1, window) if (j - 1) * cell_m < reach * k]
        if not ages:
            break
        masks.append(sum(1 << k for k in ages))
    return np.array(masks, np.int64)


def widen_nearest(nearest: np.ndarray, bins: int = 1) -> np.ndarray:
    """Nearest hit per bearing bin, the minimum over ``bins`` neighbours each side.

    A sparse cloud leaves bins empty between the points of one obstacle;
    widening keeps the space just behind it from counting as seen.
    """
    out = nearest.copy()
    for k in range(1, bins + 1):
        np.minimum(out, np.roll(nearest, k), out=out)
        np.minimum(out, np.roll(nearest, -k), out=out)
    return out


def bearing_bins(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Bearing bin of horizontal offsets from the sensor origin (as :func:`hit_cells`)."""
    b = ((np.arctan2(dy, dx) + np.pi) * (BEARING_BINS / (2.0 * np.pi))).astype(np.int64)
    return b % BEARING_BINS
