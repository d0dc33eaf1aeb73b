"""A hand-built test rig (no catalogue) and its exact ground truth.

Sensor origin 0.5 m above the floor at the world origin, looking along +x;
the rig's front plane about 3 m ahead. Items are > 0.3 m apart.
"""

import numpy as np
import pytest

from bumperlab.groundtruth.model import GroundTruth
from bumperlab.rig.items import Rig, RigItem
from bumperlab.rig.primitives import Box, Cylinder, Tube, pose_tuple

ORIGIN = np.array([0.0, 0.0, 0.5])
RES = (0.003, 0.003)          # rad per point, horizontal and vertical


def box(center, size):
    T = np.eye(4)
    T[:3, 3] = center
    return Box(pose=pose_tuple(T), size=tuple(size))


def _make_items():
    frame = RigItem("frame", "frame", (box((3.1, 0.0, 1.8), (0.025, 1.85, 0.025)),
                                       box((3.1, 0.9, 0.9), (0.025, 0.025, 1.8)),
                                       box((3.1, -0.9, 0.9), (0.025, 0.025, 1.8))),
                    surface="frame", evaluated=False)
    a = RigItem("A", "lying human", (Cylinder((3.0, 0.45, 0.1), (0, 1, 0), 0.1, 0.6),))
    b = RigItem("B", "standing human", (Cylinder((3.0, -0.45, 0.2), (0, 0, 1), 0.035, 0.4),))
    c = RigItem("C", "flat target", (box((2.9, 0.05, 0.95), (0.02, 0.5, 0.1)),))
    f = RigItem("F", "hanging cable", (Tube(((3.05, 0.55, 1.79), (3.05, 0.55, 0.9)), 0.0065),))
    g = RigItem("G", "vertical bar", (box((3.05, -0.7, 1.1), (0.025, 0.025, 0.8)),))
    return (frame, a, b, c, f, g)


def _make_truth(items, covariance=None):
    cov = np.zeros((3, 3)) if covariance is None else np.asarray(covariance)
    rig = Rig("test", tuple(items), pose_tuple(np.eye(4)))
    return GroundTruth(rig=rig, method="exact", pose_xyyaw=np.array([3.0, 0.0, 0.0]),
                       pose_covariance=cov)


@pytest.fixture(scope="session")
def truth():
    return _make_truth(_make_items())


@pytest.fixture(scope="session")
def items():
    return _make_items()


@pytest.fixture(scope="session")
def truth_factory():
    """``(items, covariance=None) -> GroundTruth`` with an identity rig pose."""
    return _make_truth


@pytest.fixture(scope="session")
def oracle(truth):
    """The visible ground-truth surface at the sensor's angular resolution."""
    from bumperlab.evaluation.visible import visible_surface

    return visible_surface(truth.rig.items, ORIGIN, angular_resolution=RES).cloud()


@pytest.fixture(scope="session")
def run(truth):
    """evaluate_sensor on the test rig with default settings and a fixed seed."""
    from bumperlab.evaluation.evaluate import evaluate_sensor
    from bumperlab.scenario import Evaluation

    def _run(cloud, *, model="grid", seed=0, gt=None, res=RES, **settings):
        return evaluate_sensor(cloud, gt or truth, angular_resolution=res,
                               settings=Evaluation(model=model, **settings),
                               rng=np.random.default_rng(seed))

    return _run
