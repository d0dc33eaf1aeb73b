"""3D-NDT: Gaussians per cell, regularisation, the likelihood rule."""

import numpy as np
import pytest

from bumperlab.evaluation.ndt import CHI2_3_99, LIKELIHOOD_THRESHOLD, NDTMap
from bumperlab.geometry import PointCloud, rot_x, rot_z

ORIGIN = np.zeros(3)
CENTER = np.array([3.075, 0.225, 0.675])     # centre of cell (20, 1, 4)


def _planted(n=4000, seed=0):
    R = rot_z(0.4) @ rot_x(0.3)
    cov = R @ np.diag([0.02, 0.012, 0.015]) ** 2 @ R.T
    pts = np.random.default_rng(seed).multivariate_normal(CENTER, cov, size=n)
    inside = (np.abs(pts - CENTER) < 0.075).all(axis=1)
    return pts[inside], cov


def test_mean_and_covariance_are_recovered():
    pts, cov = _planted()
    ndt = NDTMap.from_cloud(PointCloud(pts, ORIGIN))
    assert len(ndt.keys) == 1 and ndt.counts[0] == len(pts)
    np.testing.assert_allclose(ndt.means[0], pts.mean(axis=0), atol=1e-12)
    np.testing.assert_allclose(ndt.covariances[0], np.cov(pts.T), atol=1e-12)  # no clamp hit
    np.testing.assert_allclose(ndt.covariances[0], cov, atol=2e-5)
    np.testing.assert_allclose(ndt.precisions[0] @ ndt.covariances[0], np.eye(3), atol=1e-9)


def test_a_plane_is_regularised():
    rng = np.random.default_rng(1)
    pts = np.column_stack([np.full(500, 3.08), rng.uniform(0.16, 0.29, 500),
                           rng.uniform(0.61, 0.74, 500)])
    ndt = NDTMap.from_cloud(PointCloud(pts, ORIGIN))
    w = np.linalg.eigvalsh(ndt.covariances[0])
    assert w[0] == pytest.approx(max(0.01 * w[-1], 0.01 ** 2))
    assert np.isfinite(ndt.precisions).all()


@pytest.mark.parametrize("n, kept", [(4, 0), (5, 1)])
def test_cells_with_too_few_points_are_dropped(n, kept):
    pts = CENTER + np.random.default_rng(2).normal(0, 0.01, size=(n, 3))
    ndt = NDTMap.from_cloud(PointCloud(pts, ORIGIN), min_points=5)
    assert len(ndt.keys) == kept
    assert ndt.occupied(CENTER[None])[0] == bool(kept)


def test_likelihood_rule_is_the_99_percent_ellipsoid():
    pts, _ = _planted()
    ndt = NDTMap.from_cloud(PointCloud(pts, ORIGIN))
    mu, cov = ndt.means[0], ndt.covariances[0]
    w, v = np.linalg.eigh(cov)
    axis = v[:, 0] * np.sqrt(w[0])              # one σ along the thinnest axis
    limit = np.sqrt(CHI2_3_99)
    q = mu + np.array([0.0, 0.99 * limit, 1.01 * limit])[:, None] * axis
    lik = ndt.likelihood(q)
    assert lik[0] == pytest.approx(1.0)
    np.testing.assert_allclose(lik[1:], np.exp(-0.5 * (np.array([0.99, 1.01]) * limit) ** 2))
    np.testing.assert_array_equal(ndt.occupied(q), [True, True, False])
    assert LIKELIHOOD_THRESHOLD == pytest.approx(np.exp(-0.5 * 11.3449), rel=1e-4)


def test_a_gaussian_reaches_into_the_neighbouring_cell():
    # a surface 1 cm inside cell (20, ., .) near its +x border; a query 1 cm
    # across the border lies in cell (21, ., .), which holds no points
    rng = np.random.default_rng(5)
    pts = np.column_stack([rng.normal(3.14, 0.002, 400), rng.uniform(0.16, 0.29, 400),
                           rng.uniform(0.61, 0.74, 400)])
    ndt = NDTMap.from_cloud(PointCloud(pts, ORIGIN))
    np.testing.assert_array_equal(ndt.occupied(np.array([[3.16, 0.22, 0.67], [3.40, 0.22, 0.67]])),
                                  [True, False])


def test_empty_and_bad_input():
    ndt = NDTMap.from_cloud(PointCloud(np.zeros((0, 3)), ORIGIN))
    assert not ndt.occupied(CENTER[None]).any()
    with pytest.raises(ValueError, match="not finite"):
        NDTMap.from_cloud(PointCloud(np.array([[np.nan, 0, 0]]), ORIGIN))
    with pytest.raises(ValueError, match="min_points"):
        NDTMap.from_cloud(PointCloud(np.zeros((0, 3)), ORIGIN), min_points=2)
