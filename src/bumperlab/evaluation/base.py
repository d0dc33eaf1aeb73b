"""The spatial-model interface of the evaluation and its shared input checks.

A spatial model (the thesis' occupancy grid, or 3D-NDT) is built from a sensor's
point cloud and answers one question for any point of space: is it occupied?
The test points of :mod:`bumperlab.evaluation.testpoints` are classified by
that answer (:mod:`bumperlab.evaluation.rates`).
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np



_PROBES = np.array([[sx, sy, sz] for sx in (-1.0, 0.0, 1.0) for sy in (-1.0, 0.0, 1.0)
                    for sz in (-1.0, 0.0, 1.0) if (sx, sy, sz) != (0.0, 0.0, 0.0)])


class SpatialModel(ABC):
    """A model of occupied space built from a point cloud."""

    @abstractmethod
    def occupied(self, points: np.ndarray) -> np.ndarray:
        """Whether each query point is occupied.

        Parameters
        ----------
        points : (n, 3) float
            World frame, metres.

        Returns
        -------
        occupied : (n,) bool
        """

    def occupied_near(self, points: np.ndarray, tolerance: np.ndarray) -> np.ndarray:
        """Whether the model is occupied anywhere in a small box around each point.

        The box of point ``p`` is ``[p − t, p + t]`` (``t`` its row of
        ``tolerance``, per axis); it is probed at ``p + s ⊙ t`` for the 27
        ``s`` in ``{−1, 0, 1}³``. With ``t`` at most one cell along every axis
        the probes fall in every grid cell the box overlaps, so for the grid
        this is exact: some cell the box touches is occupied. The evaluator
        asks it for the positive test points, with ``t`` the sensor's sampling
        step on the surface or the ground truth's position tolerance, the
        larger (:attr:`~bumperlab.evaluation.testpoints.TestPoints.positive_tolerance`).

        Parameters
        ----------
        points : (n, 3) float
            World frame, metres.
        tolerance : (n, 3) or (3,) float
            Non-negative half-sizes of the boxes, metres.

        Returns
        -------
        occupied : (n,) bool
        """
        p = check_points(points, "query points")
        t = np.broadcast_to(np.asarray(tolerance, float), p.shape)
        if not np.isfinite(t).all() or (t < 0).any():
            raise ValueError("tolerance: expected finite, non-negative half-sizes")
        out = self.occupied(p)
        for probe in _PROBES:      # the 26 other probes of the box, vectorised over points
            rest = np.flatnonzero(~out)
            if not len(rest):
                break
            out[rest] = self.occupied(p[rest] + probe * t[rest])
        return out


def check_points(points, what: str = "point cloud") -> np.ndarray:
    """(n, 3) finite float points, or ValueError.

    Parameters
    ----------
    points : array_like, (n, 3)
        Points in metres.
    what : str
        Name used in the message.

    Returns
    -------
    points : (n, 3) float
    """
    p = np.asarray(points, dtype=float)
    if p.size == 0:
        return p.reshape(0, 3)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{what}: expected (n, 3) points, got shape {p.shape}")
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        raise ValueError(f"{what}: {int(bad.sum())} of {len(p)} points are not finite "
                         "(NaN or inf); drop them before evaluating")
    return p


def check_origin(origin, what: str = "sensor origin") -> np.ndarray:
    """A finite (3,) float origin, or ValueError.

    Parameters
    ----------
    origin : array_like
        3 coordinates, metres (any shape that flattens to 3).
    what : str
        Name used in the message.

    Returns
    -------
    origin : (3,) float
    """
    o = np.asarray(origin, dtype=float).reshape(-1)
    if o.shape != (3,) or not np.isfinite(o).all():
        raise ValueError(f"{what}: expected 3 finite coordinates, got {origin!r}")
    return o


def check_angular_resolution(angular_resolution) -> tuple[float, float]:
    """A sensor's angular resolution as two positive finite angles, or ValueError.

    Parameters
    ----------
    angular_resolution : array_like of 2 float
        (horizontal, vertical) angle between neighbouring measurements,
        radians.

    Returns
    -------
    horizontal, vertical : float
        Radians.
    """
    a = np.asarray(angular_resolution, dtype=float).reshape(-1)
    if a.shape != (2,) or not np.isfinite(a).all() or (a <= 0).any():
        raise ValueError("angular_resolution: expected (horizontal, vertical) radians per "
                         f"point, both positive and finite, got {angular_resolution!r}")
    return float(a[0]), float(a[1])


def check_positive(value, name: str) -> float:
    """A positive finite float, or ValueError naming ``name``.

    Parameters
    ----------
    value : float-like
    name : str
        The option's name, for the message.

    Returns
    -------
    float
        ``float(value)``.
    """
    v = float(value)
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name}: must be a positive finite number, got {value!r}")
    return v
