"""Positive and negative test points from the ground truth (thesis 2.3.2, SPEC §7).

Every visible surface point of an evaluated item (:mod:`~bumperlab.evaluation.visible`)
is a positive test point, judged by the item's own occupancy over a box of the
lattice step (at least the ground truth's 1 cm tolerance). A negative lies on
the same beam ``u ~ U[0.3, 1] m`` closer to the sensor, ``u`` a hash of one
drawn seed and the beam's index (:func:`beam_offsets`); negatives where the
ground truth is not free space are dropped. Why each rule:
``docs/decisions/013-test-points-and-occupancy.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from bumperlab.evaluation.base import SpatialModel, check_origin, check_points, check_positive
from bumperlab.evaluation.cells import cell_keys
from bumperlab.evaluation.grid import CELL_M, TRUTH_TOLERANCE_M, reach_keys
from bumperlab.evaluation.visible import VisibleSurface, sampling_steps, visible_surface
from bumperlab.geometry import PointCloud

#: Range of the random offset u of the negative test points, metres (SPEC §7).
NEGATIVE_OFFSET_M = (0.3, 1.0)

@dataclass(frozen=True)
class TestPoints:
    """Positive and negative test points per evaluated item.

    Attributes
    ----------
    names : tuple of str
        The evaluated items, rig order.
    positives : (p, 3) float
        Positive test points, world frame, metres.
    positive_item : (p,) int
        Index into ``names``.
    negatives : (q, 3) float
        Negative test points (free space), metres.
    negative_item : (q,) int
        Index into ``names`` of the item whose beam made the point.
    n_visible : (len(names),) int
        Visible surface points per item (0: not in view).
    surface : VisibleSurface
    positive_tolerance : (p, 3) float
        Per positive, the sensor's sampling step on the surface around it
        (:func:`~bumperlab.evaluation.visible.sampling_steps`), metres: the box in which a sensor with the
        same angular resolution but other beam directions has a sample of
        the same surface. A positive is a Tp when the sensor's model is
        occupied anywhere in that box
        (:meth:`~bumperlab.evaluation.base.SpatialModel.occupied_near`).
    negative_source : (q,) int
        Per negative, the index into ``surface.points`` of the visible
        sample whose beam made it (the item's surface the negative stands
        in front of).
    """

    __test__ = False   # not a pytest test class

    names: tuple
    positives: np.ndarray = field(repr=False)
    positive_item: np.ndarray = field(repr=False)
    negatives: np.ndarray = field(repr=False)
    negative_item: np.ndarray = field(repr=False)
    n_visible: np.ndarray = field(repr=False)
    surface: VisibleSurface = field(repr=False)
    positive_tolerance: np.ndarray = field(default=None, repr=False)
    negative_source: np.ndarray = field(default=None, repr=False)

    def n_positive(self) -> np.ndarray:
        """Positive test points per item.

        Returns
        -------
        (len(names),) int64
            Counts in the order of :attr:`names`.
        """
        return np.bincount(self.positive_item, minlength=len(self.names))

    def n_negative(self) -> np.ndarray:
        """Negative test points per item.

        Returns
        -------
        (len(names),) int64
            Counts in the order of :attr:`names` (after dropping the
            negatives that are not free space).
        """
        return np.bincount(self.negative_item, minlength=len(self.names))


_U64 = np.uint64
_GOLDEN = _U64(0x9E3779B97F4A7C15)
_MIX1 = _U64(0xBF58476D1CE4E5B9)
_MIX2 = _U64(0x94D049BB133111EB)
_ODD_E = _U64(0xD6E8FEB86659FD93)


def _splitmix64(x: np.ndarray) -> np.ndarray:
    """SplitMix64's finaliser on uint64 arrays (wrapping arithmetic)."""
    z = x + _GOLDEN
    z = (z ^ (z >> _U64(30))) * _MIX1
    z = (z ^ (z >> _U64(27))) * _MIX2
    return z ^ (z >> _U64(31))


def beam_offsets(beam_index: np.ndarray, seed: int, *,
                 offset_range: tuple[float, float] = NEGATIVE_OFFSET_M) -> np.ndarray:
    """The negative offset ``u`` of each beam: uniform, fixed by seed and beam.

    ``u = lo + (hi − lo)·h``, ``h`` in [0, 1) from a 64-bit hash of ``seed``
    and the beam's lattice index ``(a, e)``: independent, uniformly
    distributed draws that a beam keeps whichever other beams are cast.

    Parameters
    ----------
    beam_index : (n, 2) int
        Lattice indices (:attr:`VisibleSurface.beam_index`).
    seed : int
        Drawn once from the evaluation's generator.
    offset_range : (float, float)
        ``(lo, hi)``, metres.

    Returns
    -------
    u : (n,) float

    Examples
    --------
    >>> u = beam_offsets(np.array([[3, -2], [4, -2], [3, -2]]), 7)
    >>> bool(u[0] == u[2] != u[1]), bool(((u >= 0.3) & (u < 1.0)).all())
    (True, True)
    """
    lo, hi = _check_offset_range(offset_range)
    idx = np.asarray(beam_index, np.int64).reshape(-1, 2)
    a = np.ascontiguousarray(idx[:, 0]).view(_U64)        # two's complement bits
    e = np.ascontiguousarray(idx[:, 1]).view(_U64)
    with np.errstate(over="ignore"):
        key = _splitmix64(np.full(len(idx), int(seed) & 0xFFFFFFFFFFFFFFFF, _U64))
        h = _splitmix64(_splitmix64(key ^ a) ^ (e * _ODD_E))
    return lo + (hi - lo) * ((h >> _U64(11)).astype(np.float64) * 2.0 ** -53)


def _check_offset_range(offset_range) -> tuple[float, float]:
    lo, hi = (float(v) for v in offset_range)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi):
        raise ValueError(f"offset_range: expected 0 <= lo <= hi metres, got {offset_range!r}")
    return lo, hi


def negative_points(points: np.ndarray, origin: np.ndarray, *,
                    rng: np.random.Generator | None = None,
                    offset_range: tuple[float, float] = NEGATIVE_OFFSET_M,
                    offsets: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Points on each beam ``o → p``, a random ``u`` closer to the sensor.

    ``p_neg = o + ((|p − o| − u) / |p − o|) · (p − o)``, ``u ~ U[lo, hi]``.

    Parameters
    ----------
    points : (n, 3) float
        Surface points ``p``, metres.
    origin : (3,) float
        Sensor origin ``o``, metres.
    rng : numpy.random.Generator
        Source of ``u`` (one draw of n values); not used when ``offsets`` is
        given.
    offset_range : (float, float)
        ``(lo, hi)`` of ``u``, metres (SPEC §7: 0.3, 1).
    offsets : (n,) float or None
        ``u`` per point, e.g. :func:`beam_offsets`; None: drawn from ``rng``.

    Returns
    -------
    negatives : (n, 3) float
    valid : (n,) bool
        False where ``u >= |p − o|`` (the point would lie behind the sensor);
        those rows hold the origin.

    Examples
    --------
    >>> neg, ok = negative_points(np.array([[5.0, 1.0, 1.0]]), np.array([1.0, 1.0, 1.0]),
    ...                           rng=np.random.default_rng(0), offset_range=(0.5, 0.5))
    >>> neg
    array([[4.5, 1. , 1. ]])
    """
    p = check_points(points, "surface points")
    o = check_origin(origin)
    lo, hi = _check_offset_range(offset_range)
    if offsets is None:
        if not isinstance(rng, np.random.Generator):
            raise ValueError("negative_points: give rng (a numpy.random.Generator) or offsets")
        u = rng.uniform(lo, hi, size=len(p))
    else:
        u = np.asarray(offsets, float).reshape(-1)
        if u.shape != (len(p),) or not np.isfinite(u).all():
            raise ValueError(f"offsets: expected {len(p)} finite values, got shape {u.shape}")
    v = p - o
    r = np.linalg.norm(v, axis=1)
    valid = r > u
    scale = np.where(valid, (r - u) / np.where(r > 0, r, 1.0), 0.0)
    return o + scale[:, None] * v, valid


def generate_test_points(items: Sequence, origin: np.ndarray, *,
                         angular_resolution: tuple[float, float],
                         rng: np.random.Generator, cell_m: float = CELL_M,
                         offset_range: tuple[float, float] = NEGATIVE_OFFSET_M,
                         model_factory: Callable[[PointCloud], SpatialModel] | None = None,
                         surface: VisibleSurface | None = None,
                         truth_tolerance_m: float = TRUTH_TOLERANCE_M) -> TestPoints:
    """Positive and negative test points of every evaluated rig item.

    Parameters
    ----------
    items : sequence of RigItem
        Every item of the ground truth's rig, world frame.
    origin : (3,) float
        Sensor origin, metres.
    angular_resolution : (float, float)
        The sensor's (horizontal, vertical) radians per point.
    rng : numpy.random.Generator
        Source of the negatives' offsets: exactly one draw (the seed of
        :func:`beam_offsets`), however many points the rig shows.
    cell_m : float
        Cell edge, metres (the free-space test of the negatives).
    offset_range : (float, float)
        Range of the negatives' offset ``u``, metres.
    model_factory : callable or None
        Not used any more (the positives used to be filtered by a model of
        each item's own points; every visible point is a positive now);
        accepted for callers of the earlier signature.
    surface : VisibleSurface or None
        ``visible_surface(items, origin, angular_resolution=...)`` when the
        caller has cast it already (the grid needs it too); None: cast here.
    truth_tolerance_m : float
        Least half-size of the positives' boxes
        (:attr:`TestPoints.positive_tolerance`), metres, >= 0.

    Returns
    -------
    TestPoints
    """
    del model_factory   # kept in the signature only
    cell_m = check_positive(cell_m, "cell_m")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng: expected a numpy.random.Generator, got {type(rng).__name__}")
    lo_hi = _check_offset_range(offset_range)
    surf = (visible_surface(items, origin, angular_resolution=angular_resolution)
            if surface is None else surface)
    items = tuple(items)
    ev_index = np.flatnonzero(surf.evaluated)
    names = tuple(surf.names[k] for k in ev_index)
    to_eval = np.full(len(surf.names), -1, np.int64)
    to_eval[ev_index] = np.arange(len(ev_index))
    label = to_eval[surf.item] if len(surf.item) else np.zeros(0, np.int64)
    on_item = label >= 0

    tol = float(truth_tolerance_m)
    if not np.isfinite(tol) or tol < 0:
        raise ValueError("truth_tolerance_m: must be a finite number >= 0, "
                         f"got {truth_tolerance_m!r}")
    seed = int(rng.integers(0, np.iinfo(np.int64).max, dtype=np.int64))
    src = np.flatnonzero(on_item)
    u = beam_offsets(surf.beam_index[src], seed, offset_range=lo_hi)
    neg, valid = negative_points(surf.points[src], surf.origin, offsets=u,
                                 offset_range=lo_hi)
    truth_cells, _ = reach_keys(surf.points, cell_m, min(tol, cell_m / 2))
    free = valid & ~np.isin(cell_keys(neg, cell_m), truth_cells)
    if free.any() and items:
        cand = np.flatnonzero(free)
        near = np.min([it.distance(neg[cand]) for it in items], axis=0)   # per item
        free[cand[near < cell_m / 2]] = False
    steps = np.minimum(np.maximum(sampling_steps(surf, angular_resolution=angular_resolution,
                                                 cell_m=cell_m), tol), cell_m)
    return TestPoints(names=names, positives=surf.points[on_item],
                      positive_item=label[on_item], negatives=neg[free],
                      negative_item=label[src][free],
                      n_visible=np.bincount(label[on_item], minlength=len(names)),
                      surface=surf, positive_tolerance=steps[on_item],
                      negative_source=src[free])
