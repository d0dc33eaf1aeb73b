"""Evaluate one sensor's point cloud against the ground truth: the API function.

Steps (SPEC §7, thesis 3.2.2):

1. Ray cast the ground-truth rig from the sensor's origin at its angular
   resolution (:func:`~bumperlab.evaluation.visible.visible_surface`).
2. Build the sensor's spatial model from its cloud: the occupancy grid
   (``evaluation.model: grid``, :mod:`~bumperlab.evaluation.grid`; each
   cell's maximum possible count is capped by the ground-truth samples in it)
   or 3D-NDT (``ndt``, :mod:`~bumperlab.evaluation.ndt`), both with
   ``cell_m`` cells.
3. Every visible point of an evaluated item is a positive test point; the
   negative ones lie on the same beams, 0.3–1 m closer
   (:mod:`~bumperlab.evaluation.testpoints`).
4. Match the sensor's points to the items within ``match_radius_m``
   (:mod:`~bumperlab.evaluation.matching`).
5. Classify the test points (``evaluation.occupancy: item``, the default):
   a negative by the sensor's whole model at the
   point, against the same maximum as its item's positives (Fp / Tn,
   :func:`_judge_negatives`); an item's positives by the model of the sensor's points
   matched to that item, capped by that item's own ground-truth samples, over
   each positive's tolerance box (Tp / Fn; the box is a sampling step or the
   ground truth's 1 cm, :mod:`~bumperlab.evaluation.testpoints`). Then TPR
   and FPR per item (:mod:`~bumperlab.evaluation.rates`). The thesis' rule
   (``occupancy: thesis``, always computed too) judges every test point by
   the whole cloud's grid, each cell held to its face-on count. Why item by
   item: ``docs/decisions/013-test-points-and-occupancy.md``.

An item is in view when the ray cast sees any of it; ``objects`` holds every
evaluated item in view and omits the others (hidden behind another item, or
outside the rig's angular box). An item in view has positive test points, so
its ``tpr`` is defined (a missed thin cable gets 0); ``fpr`` is ``None`` only
where every negative of the item was dropped (none in free space).

The ground truth's pose uncertainty is not dilated into the test points: the
0.15 m cell was chosen to absorb it (thesis 3.2.2). It is reported as
:attr:`SensorEvaluation.truth_sigma_m`, the 1-σ displacement of the farthest
visible item point, and :attr:`SensorEvaluation.uncertainty_absorbed` tells
whether its 3 σ fits in half a cell.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from bumperlab.evaluation.base import (SpatialModel, check_angular_resolution, check_origin,
                                       check_points)
from bumperlab.evaluation.cells import cell_centers, cell_keys
from bumperlab.evaluation.grid import OccupancyGrid, max_points
from bumperlab.evaluation.matching import match_points
from bumperlab.evaluation.ndt import NDTMap
from bumperlab.evaluation.rates import confusion
from bumperlab.evaluation.testpoints import TestPoints, generate_test_points
from bumperlab.evaluation.visible import visible_surface
from bumperlab.geometry import PointCloud
from bumperlab.registry import EVALUATION_MODELS
from bumperlab.scenario import Evaluation


def grid_model(cloud: PointCloud, angular_resolution, settings: Evaluation,
               surface: np.ndarray | None = None) -> SpatialModel:
    """The occupancy grid (:mod:`~bumperlab.evaluation.grid`) of ``cloud``, cells capped by ``surface``."""
    return OccupancyGrid.from_cloud(cloud, angular_resolution=angular_resolution,
                                    cell_m=settings.cell_m,
                                    occupied_fraction=settings.occupied_fraction,
                                    surface=surface)


def ndt_model(cloud: PointCloud, angular_resolution, settings: Evaluation,
              surface: np.ndarray | None = None) -> SpatialModel:
    """The 3D-NDT map (:mod:`~bumperlab.evaluation.ndt`) of ``cloud``; ``surface`` is not used."""
    return NDTMap.from_cloud(cloud, cell_m=settings.cell_m)


#: Spatial models by the name the scenario's ``evaluation.model`` uses (the
#: registry's; a view): ``(cloud, angular_resolution, settings, surface=None)
#: -> SpatialModel``.
MODELS = EVALUATION_MODELS


def build_model(cloud: PointCloud, *, angular_resolution: tuple[float, float],
                settings: Evaluation, surface: np.ndarray | None = None) -> SpatialModel:
    """The spatial model ``settings.model`` names, built from ``cloud``.

    Parameters
    ----------
    cloud : PointCloud
    angular_resolution : (float, float)
        The sensor's (horizontal, vertical) radians per point.
    settings : bumperlab.scenario.Evaluation
    surface : (m, 3) float or None
        The visible ground-truth samples at the sensor's resolution
        (:attr:`~bumperlab.evaluation.visible.VisibleSurface.points`); the
        grid caps each cell's maximum possible count by them. NDT ignores it.

    Returns
    -------
    SpatialModel
    """
    if settings.model not in MODELS:
        raise ValueError(f"evaluation.model: must be one of {', '.join(MODELS)}, "
                         f"got {settings.model!r}")
    return MODELS[settings.model](cloud, angular_resolution, settings, surface=surface)


@dataclass(frozen=True)
class SensorEvaluation:
    """One sensor's evaluation in one scene.

    Attributes
    ----------
    objects : dict of str to dict
        CONTRACT's ``objects`` rows per item in view, rig order:
        ``tp, fn, fp, tn, matched_points`` (int), ``tpr, fpr`` (float or None).
    model : str
        ``"grid"`` or ``"ndt"``.
    n_points : int
        Points in the sensor's cloud.
    n_visible, n_positive, n_negative : dict of str to int
        Per item in view: ray-cast surface points, positive and negative test points.
    n_false_points : int
        Sensor points farther than ``match_radius_m`` from every rig item.
    point_matched : (n_points,) bool
        Per sensor point: True when matched to a rig item (report's 3D view).
    point_item : (n_points,) int
        Index into ``item_names`` of the matched item, -1 for a false point.
    item_names : tuple of str
        Every rig item, frame included.
    test_points : TestPoints
    positive_occupied, negative_occupied : (p,) bool, (q,) bool
        The sensor model's verdict on each test point (Tp / Fn, Fp / Tn).
    truth_sigma_m : float
        1-σ displacement of the farthest visible ground-truth point from the
        propagated pose covariance, metres.
    cell_m : float
    occupancy : str
        The rule ``objects`` follows (``"item"`` or ``"thesis"``).
    objects_by_occupancy : dict
        Rule → ``objects`` rows under that rule (both rules).
    """

    objects: dict
    model: str
    n_points: int
    n_visible: dict
    n_positive: dict
    n_negative: dict
    n_false_points: int
    point_matched: np.ndarray = field(repr=False)
    point_item: np.ndarray = field(repr=False)
    item_names: tuple = ()
    test_points: TestPoints | None = field(default=None, repr=False)
    positive_occupied: np.ndarray = field(default=None, repr=False)
    negative_occupied: np.ndarray = field(default=None, repr=False)
    truth_sigma_m: float = 0.0
    cell_m: float = 0.15
    occupancy: str = "item"
    objects_by_occupancy: dict = field(default_factory=dict, repr=False)

    @property
    def uncertainty_absorbed(self) -> bool:
        """Whether 3 σ of the ground truth's displacement fits in half a cell."""
        return 3.0 * self.truth_sigma_m <= self.cell_m / 2.0

    def to_dict(self) -> dict:
        """CONTRACT's ``objects`` block.

        Returns
        -------
        dict of str to dict
            A copy of :attr:`objects`: per item in view ``tp, fn, fp, tn,
            matched_points`` (int) and ``tpr, fpr`` (float or None).
        """
        return {name: dict(row) for name, row in self.objects.items()}

    def extras(self) -> dict:
        """What else the evaluation found, as plain JSON data.

        Returns
        -------
        dict
            ``model``, ``n_points``, ``n_false_points``, ``n_visible``,
            ``n_positive``, ``n_negative`` (per item), ``truth_sigma_m``
            (metres) and ``uncertainty_absorbed``.
        """
        return {"model": self.model, "n_points": self.n_points,
                "n_false_points": self.n_false_points,
                "n_visible": dict(self.n_visible), "n_positive": dict(self.n_positive),
                "n_negative": dict(self.n_negative), "truth_sigma_m": self.truth_sigma_m,
                "uncertainty_absorbed": self.uncertainty_absorbed}


def _truth_sigma_m(truth, surface_points: np.ndarray) -> float:
    """1-σ displacement of the farthest point from the (x, y, yaw) covariance."""
    cov = getattr(truth, "pose_covariance", None)
    cov = np.zeros((3, 3)) if cov is None else np.asarray(cov, float).reshape(3, 3)
    if not np.isfinite(cov).all():
        raise ValueError("ground truth: pose_covariance is not finite")
    pose = np.asarray(getattr(truth, "pose_xyyaw", np.zeros(3)), float).reshape(3)
    lever = (np.hypot(*(surface_points[:, :2] - pose[:2]).T).max()
             if len(surface_points) else 0.0)
    var = max(cov[0, 0] + cov[1, 1], 0.0) + max(cov[2, 2], 0.0) * lever ** 2
    return float(np.sqrt(var))


def _judge_positives(points: np.ndarray, origin: np.ndarray, point_item: np.ndarray,
                     surf, tps: TestPoints, *, angular_resolution, settings: Evaluation
                     ) -> np.ndarray:
    """Tp (True) or Fn per positive test point, item by item.

    An item's positives are judged by the model of the sensor's points that
    belong to that item (matched to it, :mod:`~bumperlab.evaluation.matching`),
    with the item's own ground-truth samples as the grid's cap: a cell the
    cable shares with the frame's top bar is not the cable's because the
    sensor saw the bar.
    """
    out = np.zeros(len(tps.positives), bool)
    for k, name in enumerate(tps.names):     # loop over evaluated items (about ten)
        mine = np.flatnonzero(tps.positive_item == k)
        if not len(mine):
            continue
        full = surf.names.index(name)
        own = PointCloud(points[point_item == full], origin)
        model = build_model(own, angular_resolution=angular_resolution, settings=settings,
                            surface=surf.points[surf.item == full])
        out[mine] = model.occupied_near(tps.positives[mine], tps.positive_tolerance[mine])
    return out


def _judge_negatives(model: SpatialModel, surf, tps: TestPoints, *, angular_resolution,
                     settings: Evaluation) -> np.ndarray:
    """Fp (True) or Tn per negative test point: the whole cloud's model there.

    With the occupancy grid, a negative is judged against the maximum its
    item's positives are judged against: what the item returns in a cell,
    counted as its own ground-truth samples in a cell-sized cube centred on
    the sample whose beam made the negative (centred, so that where the grid's
    faces cut the item does not change it), scaled to the negative's distance
    (the same surface nearer the sensor returns ``(r_item/r_negative)²``
    times as many points) and capped by the cell's face-on count. Judged
    against the face-on count alone, a free cell would need a tenth of a
    full cell (tens of points) to be a false positive while a thin item's
    cell is occupied with one or two: a ghost copy of a cable half a metre in
    front of it would count as found and never as false.
    """
    neg = tps.negatives
    if not isinstance(model, OccupancyGrid) or tps.negative_source is None or not len(neg):
        return model.occupied(neg)
    cell = settings.cell_m
    source = surf.points[tps.negative_source]
    n_item = np.zeros(len(neg))
    for k, name in enumerate(tps.names):     # loop over evaluated items (about ten)
        mine = np.flatnonzero(tps.negative_item == k)
        own = surf.points[surf.item == surf.names.index(name)]
        if len(mine) and len(own):
            n_item[mine] = cKDTree(own).query_ball_point(source[mine], cell / 2, p=np.inf,
                                                         return_length=True)
    r_item = np.linalg.norm(source - surf.origin, axis=1)
    r_neg = np.maximum(np.linalg.norm(neg - surf.origin, axis=1), cell)
    face = max_points(cell_centers(cell_keys(neg, cell), cell), surf.origin, cell_m=cell,
                      angular_resolution=angular_resolution)
    cap = np.minimum(face, np.maximum(n_item, 1.0) * (r_item / r_neg) ** 2)
    return model.occupied_against(neg, cap)


def evaluate_sensor(cloud: PointCloud, truth, *, angular_resolution: tuple[float, float],
                    settings: Evaluation, rng: np.random.Generator) -> SensorEvaluation:
    """Rates per rig item and point matching of one sensor's cloud.

    Parameters
    ----------
    cloud : PointCloud
        The sensor's obstacle points (n, 3) and its origin, world frame,
        metres (floor removed, as the detection pipeline hands it over).
    truth : bumperlab.groundtruth.model.GroundTruth
        The rig as the ground truth places it.
    angular_resolution : (float, float)
        The sensor's (horizontal, vertical) angle between neighbouring
        measurements, radians (``Sensor.angular_resolution``).
    settings : bumperlab.scenario.Evaluation
        ``model``, ``cell_m``, ``occupied_fraction``, ``match_radius_m``.
    rng : numpy.random.Generator
        Source of the negative test points' offsets (one draw per call).

    Returns
    -------
    SensorEvaluation

    Raises
    ------
    ValueError
        NaN or inf in the cloud or its origin, a bad angular resolution or
        settings.
    """
    if not isinstance(cloud, PointCloud):
        raise ValueError(f"cloud: expected a PointCloud, got {type(cloud).__name__}")
    points = check_points(cloud.points)
    check_origin(cloud.origin)
    angular_resolution = check_angular_resolution(angular_resolution)
    if not isinstance(settings, Evaluation):
        raise ValueError(f"settings: expected bumperlab.scenario.Evaluation, "
                         f"got {type(settings).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise ValueError(f"rng: expected a numpy.random.Generator, got {type(rng).__name__}")
    rig = getattr(truth, "rig", None)
    if rig is None or not hasattr(rig, "items"):
        raise ValueError("truth: expected a GroundTruth with a placed rig (a scene without a "
                         "rig has nothing to evaluate)")
    items = tuple(rig.items)

    surf = visible_surface(items, cloud.origin, angular_resolution=angular_resolution)
    model = build_model(cloud, angular_resolution=angular_resolution, settings=settings,
                        surface=surf.points)
    tps = generate_test_points(items, cloud.origin, angular_resolution=angular_resolution,
                               rng=rng, cell_m=settings.cell_m, surface=surf)
    match = match_points(points, items, radius_m=settings.match_radius_m)
    pos_occ = _judge_positives(points, cloud.origin, match.item, surf, tps,
                               angular_resolution=angular_resolution, settings=settings)
    neg_occ = _judge_negatives(model, surf, tps, angular_resolution=angular_resolution,
                               settings=settings)
    # the thesis' rule: every cell held to its face-on count, the whole cloud's model
    thesis = build_model(cloud, angular_resolution=angular_resolution, settings=settings)
    by_rule = {
        "item": (pos_occ, neg_occ),
        "thesis": (thesis.occupied_near(tps.positives, tps.positive_tolerance),
                   thesis.occupied(tps.negatives)),
    }
    pos_occ, neg_occ = by_rule[settings.occupancy]
    rows = {rule: confusion(tps.names, tps.positive_item, p, tps.negative_item, n)
            for rule, (p, n) in by_rule.items()}
    matched = match.matched_points()
    n_pos, n_neg = tps.n_positive(), tps.n_negative()

    in_view = [k for k in range(len(tps.names)) if tps.n_visible[k] > 0]
    objects, n_visible, n_positive, n_negative = {}, {}, {}, {}
    by_occupancy: dict = {rule: {} for rule in rows}
    for k in in_view:       # loop over evaluated items
        name = tps.names[k]
        for rule in rows:
            by_occupancy[rule][name] = {**rows[rule][name], "matched_points": matched.get(name, 0)}
        objects[name] = by_occupancy[settings.occupancy][name]
        n_visible[name] = int(tps.n_visible[k])
        n_positive[name] = int(n_pos[k])
        n_negative[name] = int(n_neg[k])
    return SensorEvaluation(
        objects=objects, model=settings.model, n_points=len(points), n_visible=n_visible,
        n_positive=n_positive, n_negative=n_negative, n_false_points=match.n_false,
        point_matched=match.flags, point_item=match.item, item_names=match.names,
        test_points=tps, positive_occupied=pos_occ, negative_occupied=neg_occ,
        truth_sigma_m=_truth_sigma_m(truth, tps.surface.points), cell_m=settings.cell_m,
        occupancy=settings.occupancy, objects_by_occupancy=by_occupancy)
