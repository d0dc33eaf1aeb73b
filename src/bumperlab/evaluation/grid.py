"""A sparse 3D occupancy grid with the sensor's maximum point count per cell.

The thesis' grid (3.2.2, after Stoyanov et al. [1]_): cells of ``cell_m`` =
0.15 m aligned to the world origin, only non-empty cells stored, one key each
(:mod:`bumperlab.evaluation.cells`). A cell is occupied when it holds at least
``occupied_fraction`` (0.1) of the most points the sensor could return from
it, ``N_max = min(N_face, n_gt)``: ``N_face`` the face-on count from the
sensor's angular resolution and the cell's distance (SPEC §7), ``n_gt`` the
ground truth's visible samples in the cell at that resolution (a thin cable
cannot return more than its own samples). Without a ground truth every cell
gets ``N_face``, the thesis' rule. Why: ``docs/decisions/013-test-points-and-occupancy.md``.

References
----------
.. [1] T. Stoyanov, A. Mojtahedzadeh, H. Andreasson, A. J. Lilienthal,
   "Comparative evaluation of range sensor accuracy for indoor mobile robotics
   and automated logistics applications", Robotics and Autonomous Systems 61
   (2013).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bumperlab.evaluation.cells import cell_centers, cell_keys, lookup
from bumperlab.evaluation.base import (SpatialModel, check_angular_resolution, check_origin,
                                       check_points, check_positive)
from bumperlab.geometry import PointCloud

#: Cell edge of the thesis' grid, metres (absorbs the ground truth's uncertainty).
CELL_M = 0.15
#: Share of a cell's expected point count that makes it occupied (thesis: 0.1).
OCCUPIED_FRACTION = 0.1
#: How far the ground truth may misplace a surface, metres: the lidar ground
#: truth's pose error (SPEC: a few millimetres; 3σ ≈ 8 mm at 3 m) rounded up.
#: A ground-truth sample counts for every cell within this distance, and a
#: positive test point is judged over a box at least this wide, so a surface
#: lying on a cell face is judged the same whether the ground truth puts it a
#: few millimetres in front of the face or behind it.
TRUTH_TOLERANCE_M = 0.01

def max_points(centers: np.ndarray, origin: np.ndarray, *, cell_m: float = CELL_M,
               angular_resolution: tuple[float, float]) -> np.ndarray:
    """Face-on count ``N_face``: a sensor's points in filled cells (module docstring).

    The maximum possible number of points of a cell without ground-truth
    surface; :func:`cell_max_points` caps it by the ground truth's samples.

    Parameters
    ----------
    centers : (k, 3) float
        Cell centres, world frame, metres.
    origin : (3,) float
        Sensor origin, metres.
    cell_m : float
        Cell edge, metres.
    angular_resolution : (float, float)
        Horizontal and vertical angle between neighbouring measurements, rad.

    Returns
    -------
    n_max : (k,) float
        ``(c/(r·Δθ_h))·(c/(r·Δθ_v))`` with ``r = max(|centre − origin|, c)``,
        at least 1.

    Examples
    --------
    >>> max_points(np.array([[3.075, 0.075, 0.075]]), np.array([0.075, 0.075, 0.075]),
    ...            cell_m=0.15, angular_resolution=(0.002, 0.002))
    array([625.])
    """
    dh, dv = check_angular_resolution(angular_resolution)
    cell_m = check_positive(cell_m, "cell_m")
    r = np.linalg.norm(np.asarray(centers, float).reshape(-1, 3) - check_origin(origin), axis=1)
    r = np.maximum(r, cell_m)
    return np.maximum((cell_m / (r * dh)) * (cell_m / (r * dv)), 1.0)


def reach_keys(points: np.ndarray, cell_m: float,
               tolerance_m: float = TRUTH_TOLERANCE_M) -> tuple[np.ndarray, np.ndarray]:
    """The cells each point may lie in when it may be off by ``tolerance_m``.

    Every cell that the box ``point ± tolerance_m`` (every axis) touches: the
    point's own cell, and its neighbours across the faces, edges and corners
    within ``tolerance_m``.

    Parameters
    ----------
    points : (n, 3) float
        Metres.
    cell_m : float
        Cell edge, metres.
    tolerance_m : float
        In ``[0, cell_m / 2]``, metres.

    Returns
    -------
    keys : (m,) int64
        Cell keys, each point's cells once (``n <= m <= 8 n``).
    point : (m,) int64
        Index of the point each key belongs to.
    """
    p = np.asarray(points, float).reshape(-1, 3)
    t = float(tolerance_m)
    if not (0 <= t <= cell_m / 2):
        raise ValueError(f"tolerance_m: must lie in [0, cell_m/2 = {cell_m / 2}], got {t!r}")
    corners = np.array([[sx, sy, sz] for sx in (-t, t) for sy in (-t, t) for sz in (-t, t)])
    keys = np.sort(np.stack([cell_keys(p + c, cell_m) for c in corners], axis=1), axis=1)
    first = np.ones(keys.shape, bool)
    first[:, 1:] = keys[:, 1:] != keys[:, :-1]          # each cell once per point
    point = np.broadcast_to(np.arange(len(p))[:, None], keys.shape)
    return keys[first], point[first]


def surface_counts(keys: np.ndarray, surface: np.ndarray, cell_m: float,
                   tolerance_m: float = TRUTH_TOLERANCE_M) -> np.ndarray:
    """(k,) int64 number of ground-truth samples that may lie in each cell.

    A sample counts for every cell within ``tolerance_m`` of it
    (:func:`reach_keys`): the ground truth places the surface to a few
    millimetres, and a surface lying on a cell face may be in either cell.

    Parameters
    ----------
    keys : (k,) int64
        Cell keys (:func:`~bumperlab.evaluation.cells.cell_keys`), any order.
    surface : (m, 3) float
        Visible ground-truth samples at the sensor's angular resolution
        (:func:`bumperlab.evaluation.visible.visible_surface`), metres.
    cell_m : float
        Cell edge, metres.
    tolerance_m : float
        The ground truth's position tolerance, metres.

    Returns
    -------
    counts : (k,) int64
        Samples per cell of ``keys`` (0 for a cell no sample may lie in).
    """
    reach, _ = reach_keys(check_points(surface, "ground-truth surface"), cell_m, tolerance_m)
    skeys, scounts = np.unique(reach, return_counts=True)
    pos, found = lookup(skeys, np.asarray(keys, np.int64))
    return np.where(found, scounts[pos] if len(skeys) else 0, 0).astype(np.int64)


def cell_max_points(keys: np.ndarray, origin: np.ndarray, *, cell_m: float = CELL_M,
                    angular_resolution: tuple[float, float],
                    surface: np.ndarray | None = None,
                    tolerance_m: float = TRUTH_TOLERANCE_M) -> np.ndarray:
    """Maximum possible number of a sensor's points in cells (module docstring).

    Parameters
    ----------
    keys : (k,) int64
        Cell keys (:func:`~bumperlab.evaluation.cells.cell_keys`).
    origin, cell_m, angular_resolution
        As in :func:`max_points`.
    surface : (m, 3) float or None
        The visible ground-truth samples cast from ``origin`` at
        ``angular_resolution``; None: no ground truth, every cell ``N_face``.
    tolerance_m : float
        A sample counts for every cell within this distance
        (:func:`surface_counts`), metres.

    Returns
    -------
    n_max : (k,) float
        ``min(N_face, n_gt)`` for cells that ``n_gt >= 1`` ground-truth
        samples may lie in, ``N_face`` (:func:`max_points`) for the others;
        at least 1.

    Examples
    --------
    >>> keys = cell_keys(np.array([[3.01, 0.01, 0.01], [3.01, 0.2, 0.01]]), 0.15)
    >>> cable = np.array([[3.05, 0.05, z] for z in np.linspace(0.02, 0.13, 30)])
    >>> n = cell_max_points(keys, np.array([0.075, 0.075, 0.075]), cell_m=0.15,
    ...                     angular_resolution=(0.002, 0.002), surface=cable)
    >>> n.round(1)            # the cable's cell, an empty one beside it (face-on)
    array([ 30. , 623.4])
    """
    keys = np.asarray(keys, np.int64).reshape(-1)
    face = max_points(cell_centers(keys, cell_m), origin, cell_m=cell_m,
                      angular_resolution=angular_resolution)
    if surface is None:
        return face
    n_gt = surface_counts(keys, surface, cell_m, tolerance_m)
    return np.where(n_gt > 0, np.minimum(face, n_gt), face)


@dataclass(frozen=True)
class OccupancyGrid(SpatialModel):
    """A sparse occupancy grid of one sensor's point cloud.

    Build it with :meth:`from_cloud`.

    Attributes
    ----------
    keys : (k,) int64
        Sorted keys (:func:`~bumperlab.evaluation.cells.cell_keys`) of the non-empty cells.
    counts : (k,) int64
        Points per non-empty cell.
    n_max : (k,) float
        Maximum possible points per cell (:func:`cell_max_points`).
    cell_m : float
        Cell edge, metres.
    occupied_fraction : float
        A cell is occupied when ``counts >= occupied_fraction · n_max``
        (and ``counts >= 1``: only non-empty cells are stored).
    """

    keys: np.ndarray = field(repr=False)
    counts: np.ndarray = field(repr=False)
    n_max: np.ndarray = field(repr=False)
    cell_m: float = CELL_M
    occupied_fraction: float = OCCUPIED_FRACTION

    @classmethod
    def from_cloud(cls, cloud: PointCloud, *, angular_resolution: tuple[float, float],
                   cell_m: float = CELL_M,
                   occupied_fraction: float = OCCUPIED_FRACTION,
                   surface: np.ndarray | None = None,
                   truth_tolerance_m: float = TRUTH_TOLERANCE_M) -> "OccupancyGrid":
        """Count a cloud's points per cell.

        Parameters
        ----------
        cloud : PointCloud
            Points (n, 3) and the sensor origin, world frame, metres.
        angular_resolution : (float, float)
            The sensor's (horizontal, vertical) radians per point.
        cell_m : float
            Cell edge, metres (thesis: 0.15).
        occupied_fraction : float
            Threshold on ``count / n_max`` (thesis: 0.1), in (0, 1].
        surface : (m, 3) float or None
            The visible ground-truth samples cast from the cloud's origin at
            ``angular_resolution`` (:attr:`VisibleSurface.points
            <bumperlab.evaluation.visible.VisibleSurface>`): caps each
            cell's ``n_max`` by what this sensor could return from the
            surface in it. None: the face-on count everywhere.
        truth_tolerance_m : float
            A ground-truth sample counts for every cell within this distance
            (:func:`surface_counts`), metres.

        Returns
        -------
        OccupancyGrid

        Raises
        ------
        ValueError
            Non-finite points or origin, bad resolution, cell or fraction.
        """
        points = check_points(cloud.points)
        origin = check_origin(cloud.origin)
        cell_m = check_positive(cell_m, "cell_m")
        fraction = check_positive(occupied_fraction, "occupied_fraction")
        if fraction > 1:
            raise ValueError(f"occupied_fraction: must be in (0, 1], got {occupied_fraction!r}")
        keys, counts = np.unique(cell_keys(points, cell_m), return_counts=True)
        n_max = cell_max_points(keys, origin, cell_m=cell_m,
                                angular_resolution=angular_resolution, surface=surface,
                                tolerance_m=min(truth_tolerance_m, cell_m / 2))
        return cls(keys=keys, counts=counts.astype(np.int64), n_max=n_max, cell_m=cell_m,
                   occupied_fraction=fraction)

    @property
    def occupied_cells(self) -> np.ndarray:
        """(k,) bool: which of the non-empty cells are occupied."""
        return (self.counts >= 1) & (self.counts >= self.occupied_fraction * self.n_max)

    def count(self, points: np.ndarray) -> np.ndarray:
        """The number of the cloud's points in each query point's cell.

        Parameters
        ----------
        points : (n, 3) float
            Query points, world frame, metres.

        Returns
        -------
        (n,) int64
            0 for an empty cell.
        """
        pos, found = lookup(self.keys, cell_keys(check_points(points, "query points"),
                                                 self.cell_m))
        return np.where(found, self.counts[pos] if len(self.keys) else 0, 0)

    def occupied_against(self, points: np.ndarray, n_max: np.ndarray) -> np.ndarray:
        """(n,) bool: each query point's cell judged against a given maximum.

        Parameters
        ----------
        points
            As :meth:`count`.
        n_max : (n,) float
            The maximum possible number of points to judge each query's cell
            by (instead of the cell's own :attr:`n_max`).

        Returns
        -------
        occupied : (n,) bool
            ``count >= 1`` and ``count >= occupied_fraction · n_max``.
        """
        counts = self.count(points)
        n_max = np.asarray(n_max, float).reshape(-1)
        if n_max.shape != counts.shape:
            raise ValueError(f"n_max: expected {counts.shape[0]} values, got {n_max.shape[0]}")
        return (counts >= 1) & (counts >= self.occupied_fraction * n_max)

    def occupied(self, points: np.ndarray) -> np.ndarray:
        """Whether each query point's cell is occupied.

        Parameters
        ----------
        points
            As :meth:`count`.

        Returns
        -------
        (n,) bool
            :attr:`occupied_cells` of the point's cell; False for an empty one.
        """
        pos, found = lookup(self.keys, cell_keys(check_points(points, "query points"),
                                                 self.cell_m))
        return found & (self.occupied_cells[pos] if len(self.keys) else False)
