"""Qualitative matching of sensor points to rig items (Paper IV).

Every sensor point within ``match_radius_m`` (0.25 m, Euclidean, to the
item's exact surface via :meth:`bumperlab.rig.items.RigItem.distance`) of a
ground-truth item is a matched (true-positive) point of the nearest such item;
every other point is a false point. The frame and the reflector are ground
truth too: a point on them is matched (not false) but is not counted for any
evaluated item.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from bumperlab.evaluation.base import check_points, check_positive

#: Paper IV's matching radius, metres.
MATCH_RADIUS_M = 0.25
#: A mesh lies within a millimetre of its exact surface (rig.primitives), so
#: its bounding box, widened by this, holds the exact one.
_BOUNDS_SLACK_M = 1e-3


@dataclass(frozen=True)
class Matching:
    """Which sensor point matches which rig item.

    Attributes
    ----------
    names : tuple of str
        The items matched against, in the order given.
    evaluated : (len(names),) bool
        Which of them are evaluated (rig letters, standard pieces).
    item : (n,) int
        Per sensor point, index into ``names`` of the nearest item within the
        radius; -1 for a false point.
    radius_m : float
    """

    names: tuple
    evaluated: np.ndarray
    item: np.ndarray = field(repr=False)
    radius_m: float = MATCH_RADIUS_M

    @property
    def flags(self) -> np.ndarray:
        """(n,) bool, True for a matched point (within the radius of any item)."""
        return self.item >= 0

    @property
    def n_false(self) -> int:
        """Number of sensor points near no item."""
        return int(np.count_nonzero(self.item < 0))

    def matched_points(self) -> dict:
        """Matched points per evaluated item.

        Returns
        -------
        dict of str to int
            Per evaluated item, in rig order, the sensor points matched to it
            (frame and reflector left out).
        """
        counts = np.bincount(self.item[self.item >= 0], minlength=len(self.names))
        return {n: int(c) for n, c, e in zip(self.names, counts, self.evaluated) if e}


def match_points(points: np.ndarray, items: Sequence, *,
                 radius_m: float = MATCH_RADIUS_M) -> Matching:
    """Match (n, 3) sensor points to the nearest rig item within ``radius_m``.

    Parameters
    ----------
    points : (n, 3) float
        Sensor points, world frame, metres.
    items : sequence of RigItem
        Every ground-truth item, frame and reflector included.
    radius_m : float
        Matching radius, metres.

    Returns
    -------
    Matching

    Raises
    ------
    ValueError
        Non-finite points or a bad radius.
    """
    p = check_points(points)
    radius_m = check_positive(radius_m, "match_radius_m")
    items = tuple(items)
    best = np.full(len(p), np.inf)
    item = np.full(len(p), -1, np.int64)
    for k, it in enumerate(items):     # loop over rig items (about ten)
        lo, hi = it.to_mesh().bounds
        pad = radius_m + _BOUNDS_SLACK_M
        near = np.flatnonzero(((p >= lo - pad) & (p <= hi + pad)).all(axis=1))
        if not len(near):
            continue
        d = it.distance(p[near])
        better = (d <= radius_m) & (d < best[near])
        best[near[better]] = d[better]
        item[near[better]] = k
    return Matching(names=tuple(it.name for it in items),
                    evaluated=np.array([bool(it.evaluated) for it in items], bool),
                    item=item, radius_m=radius_m)
