"""3D-NDT: one Gaussian per grid cell, an alternative spatial model.

After Magnusson's 3D-NDT and Stoyanov et al.'s use of it for sensor
evaluation: the cloud's points are binned into the same world-aligned cells as
the occupancy grid (:mod:`bumperlab.evaluation.grid`); every cell with at least
``min_points`` points (default 5) holds the mean ``μ`` and covariance ``Σ`` of
its points; sparser cells are dropped.

Regularisation: a plane or a line makes ``Σ`` (nearly) singular, so each
eigenvalue is raised to at least ``eigen_ratio`` (0.01) of the cell's largest
one (Magnusson's rule) and to at least ``min_sigma_m²`` (1 cm, of the order of
the ground truth's own uncertainty; it also keeps a cell of coincident points
finite).

Occupancy rule: a point ``x`` scores ``exp(−½ (x−μ)ᵀ Σ⁻¹ (x−μ))`` against
each Gaussian (the likelihood relative to the Gaussian's peak, in (0, 1]); its
likelihood is the maximum over the Gaussians of its own cell and the 26
neighbours (a surface near a cell border spreads its Gaussian into the
next cell). It is occupied when that likelihood is at least ``threshold``,
by default ``exp(−χ²₃(0.99)/2) ≈ 3.4e-3``: the point lies inside the 99 %
ellipsoid of some nearby Gaussian.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bumperlab.evaluation.base import SpatialModel, check_points, check_positive
from bumperlab.evaluation.cells import cell_index, lookup, pack_keys
from bumperlab.evaluation.grid import CELL_M
from bumperlab.geometry import PointCloud

#: 99 % quantile of the χ² distribution with 3 degrees of freedom.
CHI2_3_99 = 11.344866730144373
#: Default likelihood threshold: inside the 99 % ellipsoid.
LIKELIHOOD_THRESHOLD = float(np.exp(-0.5 * CHI2_3_99))
#: Cells with fewer points are dropped.
MIN_POINTS = 5

_NEIGHBOURS = np.stack(np.meshgrid([-1, 0, 1], [-1, 0, 1], [-1, 0, 1], indexing="ij"),
                       axis=-1).reshape(-1, 3)


@dataclass(frozen=True)
class NDTMap(SpatialModel):
    """Gaussians of a cloud's points per cell.

    Build it with :meth:`from_cloud`.

    Attributes
    ----------
    keys : (k,) int64
        Sorted cell keys (:func:`bumperlab.evaluation.cells.cell_keys`).
    counts : (k,) int64
        Points per kept cell.
    means : (k, 3) float
        Mean of each cell's points, metres.
    covariances : (k, 3, 3) float
        Regularised covariance, m².
    precisions : (k, 3, 3) float
        Inverse of ``covariances``, 1/m².
    cell_m : float
    threshold : float
        Likelihood (relative to the peak) at and above which a point is occupied.
    """

    keys: np.ndarray = field(repr=False)
    counts: np.ndarray = field(repr=False)
    means: np.ndarray = field(repr=False)
    covariances: np.ndarray = field(repr=False)
    precisions: np.ndarray = field(repr=False)
    cell_m: float = CELL_M
    threshold: float = LIKELIHOOD_THRESHOLD

    @classmethod
    def from_cloud(cls, cloud: PointCloud, *, cell_m: float = CELL_M,
                   min_points: int = MIN_POINTS, threshold: float = LIKELIHOOD_THRESHOLD,
                   eigen_ratio: float = 0.01, min_sigma_m: float = 0.01) -> "NDTMap":
        """Fit one Gaussian per cell.

        Parameters
        ----------
        cloud : PointCloud
            (n, 3) points, world frame, metres.
        cell_m : float
            Cell edge, metres.
        min_points : int
            Cells with fewer points are dropped (at least 3).
        threshold : float
            Occupancy threshold on the likelihood, in (0, 1].
        eigen_ratio : float
            Smallest eigenvalue allowed, relative to the cell's largest.
        min_sigma_m : float
            Smallest standard deviation allowed along any axis, metres.

        Returns
        -------
        NDTMap

        Raises
        ------
        ValueError
            Non-finite points, or an option out of range.
        """
        points = check_points(cloud.points)
        cell_m = check_positive(cell_m, "cell_m")
        if int(min_points) != min_points or min_points < 3:
            raise ValueError(f"min_points: must be an integer >= 3, got {min_points!r}")
        if not 0 < threshold <= 1:
            raise ValueError(f"threshold: must be in (0, 1], got {threshold!r}")
        eigen_ratio = check_positive(eigen_ratio, "eigen_ratio")
        min_sigma_m = check_positive(min_sigma_m, "min_sigma_m")

        keys, inverse, counts = np.unique(pack_keys(cell_index(points, cell_m)),
                                          return_inverse=True, return_counts=True)
        inverse = inverse.reshape(-1)
        k = len(keys)
        means = np.stack([np.bincount(inverse, points[:, j], minlength=k) for j in range(3)],
                         axis=1) / np.maximum(counts, 1)[:, None]
        d = points - means[inverse]
        cov = np.empty((k, 3, 3))
        for a in range(3):          # the six distinct entries of a 3x3 matrix
            for b in range(a, 3):
                s = np.bincount(inverse, d[:, a] * d[:, b], minlength=k)
                cov[:, a, b] = cov[:, b, a] = s / np.maximum(counts - 1, 1)
        keep = counts >= min_points
        keys, counts, means, cov = keys[keep], counts[keep], means[keep], cov[keep]
        w, v = np.linalg.eigh(cov) if len(cov) else (np.zeros((0, 3)), np.zeros((0, 3, 3)))
        floor = np.maximum(eigen_ratio * w[:, -1:], min_sigma_m ** 2)
        w = np.maximum(w, floor)
        vt = np.swapaxes(v, 1, 2)
        covariances = (v * w[:, None, :]) @ vt
        precisions = (v / w[:, None, :]) @ vt
        return cls(keys=keys, counts=counts.astype(np.int64), means=means,
                   covariances=covariances, precisions=precisions, cell_m=cell_m,
                   threshold=float(threshold))

    def likelihood(self, points: np.ndarray) -> np.ndarray:
        """Best likelihood of each point over its cell and the 26 neighbours.

        Parameters
        ----------
        points : (n, 3) float
            World frame, metres.

        Returns
        -------
        likelihood : (n,) float
            ``max exp(−½ m²)`` with ``m`` the Mahalanobis distance; 0 where no
            Gaussian is near.
        """
        x = check_points(points, "query points")
        best = np.zeros(len(x))
        if not len(self.keys) or not len(x):
            return best
        idx = cell_index(x, self.cell_m)
        m2_best = np.full(len(x), np.inf)
        for off in _NEIGHBOURS:     # the fixed 27-cell stencil, vectorised over points
            pos, found = lookup(self.keys, pack_keys(idx + off))
            if not found.any():
                continue
            sel = np.flatnonzero(found)
            d = x[sel] - self.means[pos[sel]]
            m2 = np.einsum("ni,nij,nj->n", d, self.precisions[pos[sel]], d)
            m2_best[sel] = np.minimum(m2_best[sel], m2)
        hit = np.isfinite(m2_best)
        best[hit] = np.exp(-0.5 * m2_best[hit])
        return best

    def occupied(self, points: np.ndarray) -> np.ndarray:
        """Whether each point lies inside some nearby cell's Gaussian:
        :meth:`likelihood` at least :attr:`threshold` (parameters and result
        as :meth:`SpatialModel.occupied <bumperlab.evaluation.base.SpatialModel.occupied>`)."""
        return self.likelihood(points) >= self.threshold
