"""Occupancy grid, NDT, test points and rates per rig item.

The uniform evaluation of a 3D sensor against the test rig (SPEC §7): the
sensor's cloud becomes a spatial model (:mod:`.grid`, :mod:`.ndt`); the ground
truth gives positive and negative test points (:mod:`.testpoints`); their
classification gives TPR and FPR per item (:mod:`.rates`); points are also
matched to items within 0.25 m (:mod:`.matching`). :func:`evaluate_sensor`
runs it all for one sensor and scene.
"""

from bumperlab.evaluation.base import SpatialModel
from bumperlab.evaluation.evaluate import MODELS, SensorEvaluation, build_model, evaluate_sensor
from bumperlab.evaluation.grid import OccupancyGrid, cell_max_points, max_points
from bumperlab.evaluation.matching import Matching, match_points
from bumperlab.evaluation.ndt import NDTMap
from bumperlab.evaluation.rates import confusion, rate, summarise
from bumperlab.evaluation.testpoints import (TestPoints, beam_offsets, generate_test_points,
                                             negative_points)
from bumperlab.evaluation.visible import VisibleSurface, visible_surface

__all__ = ["MODELS", "Matching", "NDTMap", "OccupancyGrid", "SensorEvaluation", "SpatialModel",
           "TestPoints", "VisibleSurface", "beam_offsets", "build_model", "cell_max_points",
           "confusion", "evaluate_sensor", "generate_test_points", "match_points", "max_points",
           "negative_points", "rate", "summarise", "visible_surface"]
