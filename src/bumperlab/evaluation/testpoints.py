"""Positive and negative test points from the ground truth (thesis 2.3.2).

Visible surface
    The ground truth's rig items (frame and reflector included: they occlude)
    are ray cast from the sensor origin on a lattice of azimuth x elevation
    angles at the sensor's own angular resolution (``az = a·Δθ_h``,
    ``el = e·Δθ_v``, integers ``a, e``: the lattice is anchored at azimuth and
    elevation 0, so a beam keeps its index ``(a, e)`` whatever the rig's
    pose) over the angular box of the rig; the first hit of each beam on an
    evaluated item is a visible surface point of that item. So the number of
    points per item is what this sensor could see of it: it scales with the
    item's visible solid angle, shrinks with occlusion and distance. The
    sensor's field of view and range limits are not applied (the evaluation
    judges the sensor on the whole rig). The same samples give each grid
    cell's maximum possible count (:mod:`bumperlab.evaluation.grid`).

Positive test points
    SPEC §7 puts them "at the ground truth's occupied places (on each item's
    sensor-visible surface)": every visible surface point of an evaluated item
    is one. The grid's rule makes them occupied places of the ground truth's
    own model: a cell's maximum possible count is its number of visible
    ground-truth samples (capped by the face-on count), so the ground truth
    reaches its own maximum in the cells it fills (and, through the tolerance
    box below, at its slivers: a cell whose few samples are outnumbered by
    samples within 1 cm across its face). Thin items are judged too: a 13 mm
    cable in a 0.15 m cell is held against its own samples, not against the
    face-on count it could never reach. A sensor that misses the cable gets
    TPR = 0 for it; no item in view is left undefined.

    Each positive is judged by the item's own occupancy
    (:func:`bumperlab.evaluation.evaluate.evaluate_sensor`: the sensor's points
    matched to the item, against the item's samples) over a small box around
    it, :attr:`TestPoints.positive_tolerance`: per axis the larger of the
    lattice's step on the surface there (:func:`sampling_steps`) and the
    ground truth's position tolerance
    (:data:`~bumperlab.evaluation.grid.TRUTH_TOLERANCE_M`, 1 cm). A sensor
    whose beams point elsewhere than the lattice's samples the same surface
    within one step of every lattice point, and the ground truth places it to
    a few millimetres; without the box a sliver of surface clipping a cell
    (the top of a lying cylinder, a bar lying on a cell face) would be a Fn or
    a Tp depending on the sampling phase or a millimetre of pose, not on the
    sensor.

Negative test points
    One per visible point of an evaluated item, on the same beam, ``u`` closer
    to the sensor (SPEC §7, Örebro's evaluation code)::

        p_neg = o + ((|p − o| − u) / |p − o|) · (p − o),  u ~ U[lo, hi] = U[0.3, 1] m

    with ``|p − o|`` the range from the origin ``o`` (not ``|p|``, which only
    equals it for a sensor at the world origin). ``u`` belongs to the beam:
    one seed is drawn from the evaluation's generator and each beam's ``u`` is
    a hash of that seed and the beam's lattice index ``(a, e)``
    (:func:`beam_offsets`), so two ground truths that differ by a few
    millimetres (the lidar's estimate and the exact pose) put the negatives of
    the beams they share at the same offsets, and the generator's state after
    the evaluation does not depend on how many points the rig showed. Before
    the first hit a beam crosses free space, but a negative may still lie
    next to another surface: it is dropped where it is not free space in the
    ground truth, i.e. where its cell may hold a visible ground-truth point
    of any rig item (one within the position tolerance of the cell,
    :func:`~bumperlab.evaluation.grid.reach_keys`), or where it lies within
    ``cell_m / 2`` of any item's surface (the band the cell size was chosen
    to absorb the ground truth's uncertainty in), or where ``u >= |p − o|``
    (it would lie behind the sensor). Negatives are judged by the sensor's
    whole model (any point makes free space occupied), at the point itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import trimesh

from bumperlab.errors import InputError
from bumperlab.evaluation.base import (SpatialModel, check_angular_resolution, check_origin,
                                       check_points, check_positive)
from bumperlab.evaluation.grid import CELL_M, TRUTH_TOLERANCE_M, cell_keys, reach_keys
from bumperlab.geometry import PointCloud
from bumperlab.world.scene import Material, Scene, SceneObject

#: Range of the random offset u of the negative test points, metres (SPEC §7).
NEGATIVE_OFFSET_M = (0.3, 1.0)
#: The ground-truth scene's only material (the evaluator reads owners only).
_GT_MATERIAL = Material("ground-truth", albedo=1.0, ir_albedo=1.0)
#: Rig meshes are subdivided to this edge length before their angular box is
#: taken, so that the box holds every silhouette point (a long bar is closest
#: to the sensor between its end vertices), metres.
_BOX_EDGE_M = 0.05


@dataclass(frozen=True)
class VisibleSurface:
    """The ground truth as a sensor at ``origin`` could see it.

    Attributes
    ----------
    points : (n, 3) float
        First hits of the beams on any rig item, world frame, metres.
    item : (n,) int
        Index into ``names`` of the item hit.
    names : tuple of str
        Every rig item's name, rig order.
    evaluated : (len(names),) bool
        Which items the evaluation reports rates for.
    origin : (3,) float
        Sensor origin, metres.
    n_beams : int
        Beams cast.
    beam_index : (n, 2) int64
        Lattice index ``(a, e)`` of each point's beam (:func:`beam_directions`).
    """

    points: np.ndarray = field(repr=False)
    item: np.ndarray = field(repr=False)
    names: tuple
    evaluated: np.ndarray
    origin: np.ndarray
    n_beams: int = 0
    beam_index: np.ndarray = field(default=None, repr=False)

    def cloud(self) -> PointCloud:
        """All visible points as a point cloud.

        Returns
        -------
        PointCloud
            :attr:`points` (metres, world frame), origin :attr:`origin`.
        """
        return PointCloud(self.points, self.origin)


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
        (:func:`sampling_steps`), metres: the box in which a sensor with the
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


def _subdivided_vertices(items) -> np.ndarray:
    """Vertices of every item's mesh, edges split to at most ``_BOX_EDGE_M``."""
    out = [np.zeros((0, 3))]
    for it in items:    # loop over rig items (about ten)
        mesh = it.to_mesh()
        v, _ = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces,
                                                max_edge=_BOX_EDGE_M, max_iter=30)
        out.append(np.asarray(v, float))
    return np.vstack(out)


def beam_directions(origin: np.ndarray, targets: np.ndarray, *,
                    angular_resolution: tuple[float, float],
                    margin_steps: int = 2, return_index: bool = False):
    """Unit beams on an azimuth x elevation lattice covering some targets.

    Parameters
    ----------
    origin : (3,) float
        Sensor origin, metres.
    targets : (m, 3) float
        Points whose angular box (seen from ``origin``) the beams must cover.
    angular_resolution : (float, float)
        Lattice steps (horizontal, vertical), radians.
    margin_steps : int
        Extra lattice steps on every side of the box.
    return_index : bool
        Also return each beam's lattice index.

    Returns
    -------
    directions : (n, 3) float
        Unit vectors, world frame, elevation-major. The lattice is anchored at
        elevation 0 and azimuth 0 (azimuths ``a·Δθ_h`` counted from a multiple
        of ``Δθ_h`` near the targets' mean azimuth), so the same origin gives
        the same beams whatever the targets.
    index : (n, 2) int64
        Only with ``return_index``: ``(a, e)`` with ``az = a·Δθ_h`` (modulo
        2π), ``el = e·Δθ_v``.
    """
    dh, dv = check_angular_resolution(angular_resolution)
    o = check_origin(origin)
    rel = np.asarray(targets, float).reshape(-1, 3) - o
    rel = rel[np.linalg.norm(rel, axis=1) > 1e-9]
    if not len(rel):
        return (np.zeros((0, 3)), np.zeros((0, 2), np.int64)) if return_index else np.zeros((0, 3))
    az = np.arctan2(rel[:, 1], rel[:, 0])
    el = np.arctan2(rel[:, 2], np.hypot(rel[:, 0], rel[:, 1]))
    mean = rel.sum(axis=0)
    a0 = np.round(np.arctan2(mean[1], mean[0]) / dh)
    az0 = a0 * dh
    daz = np.angle(np.exp(1j * (az - az0)))        # relative azimuth in (−π, π]
    i = np.arange(np.floor(daz.min() / dh) - margin_steps,
                  np.ceil(daz.max() / dh) + margin_steps + 1)
    i = i[np.abs(i * dh) <= np.pi]
    j = np.arange(np.floor(el.min() / dv) - margin_steps,
                  np.ceil(el.max() / dv) + margin_steps + 1)
    j = j[np.abs(j * dv) <= np.pi / 2]
    e, a = np.meshgrid(j * dv, az0 + i * dh, indexing="ij")
    e, a = e.ravel(), a.ravel()
    d = np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=1)
    if not return_index:
        return d
    je, ia = np.meshgrid(j, a0 + i, indexing="ij")
    return d, np.stack([ia.ravel(), je.ravel()], axis=1).astype(np.int64)


def visible_surface(items: Sequence, origin: np.ndarray, *,
                    angular_resolution: tuple[float, float]) -> VisibleSurface:
    """Ray cast the rig items from the sensor origin at the sensor's resolution.

    Parameters
    ----------
    items : sequence of RigItem
        Every item of the ground truth's rig (world frame), frame included.
    origin : (3,) float
        Sensor origin, metres.
    angular_resolution : (float, float)
        The sensor's (horizontal, vertical) radians per point.

    Returns
    -------
    VisibleSurface
    """
    o = check_origin(origin)
    angular_resolution = check_angular_resolution(angular_resolution)
    items = tuple(items)
    names = tuple(it.name for it in items)
    evaluated = np.array([bool(it.evaluated) for it in items], bool)
    dirs, index = beam_directions(o, _subdivided_vertices(items),
                                  angular_resolution=angular_resolution, return_index=True)
    scene = Scene.from_objects([SceneObject(it.to_mesh(), _GT_MATERIAL, owner=it.name)
                                for it in items])
    hits, owner = scene.cast_owner(np.broadcast_to(o, dirs.shape), dirs)
    hit = hits.hit
    owners, inverse = np.unique(owner[hit].astype(str), return_inverse=True)
    lut = np.array([names.index(n) for n in owners], np.int64)   # one entry per item hit
    item = lut[inverse.reshape(-1)] if hit.any() else np.zeros(0, np.int64)
    return VisibleSurface(points=hits.points[hit], item=item, names=names,
                          evaluated=evaluated, origin=o, n_beams=len(dirs),
                          beam_index=index[hit])


def sampling_steps(surface: VisibleSurface, *, angular_resolution: tuple[float, float],
                   cell_m: float = CELL_M) -> np.ndarray:
    """Per visible point, the lattice's step on the surface around it, per axis.

    A sensor of the same angular resolution whose beams point anywhere within
    half a step of the lattice's has a sample of the surface around a lattice
    point ``p`` in the box ``p ± step``, where ``step`` is, per axis, the
    largest of:

    * along each lattice direction (azimuth, elevation) whose neighbour beams
      (``(a ± 1, e)``, ``(a, e ± 1)``) hit the same item: the largest
      ``|Δx|, |Δy|, |Δz|`` from ``p`` to those hits. It grows where the
      surface is seen obliquely (the top of a lying cylinder, a tine seen
      along its length);
    * along a direction whose neighbours both miss the item (a cable thinner
      than the step, an edge row): the beam spacing there,
      ``r·Δθ_v`` along the elevation direction or ``r·cos(el)·Δθ_h`` along
      the azimuth direction (``r`` the range): the surface ends within one
      step, and another sensor's sample of it may lie on either side.

    Clipped to ``cell_m`` (a box never spans more than three cells per axis).

    Parameters
    ----------
    surface : VisibleSurface
    angular_resolution : (float, float)
        The lattice's steps, radians.
    cell_m : float
        Cell edge, metres.

    Returns
    -------
    steps : (n, 3) float
        Metres.
    """
    dh, dv = check_angular_resolution(angular_resolution)
    cell_m = check_positive(cell_m, "cell_m")
    p, item = surface.points, surface.item
    n = len(p)
    steps = np.zeros((n, 3))
    if not n:
        return steps
    idx = np.asarray(surface.beam_index, np.int64)
    key = (idx[:, 0] << 32) + idx[:, 1]          # |e| < 2^31: one key per beam
    order = np.argsort(key)
    skey = key[order]
    v = p - surface.origin
    r = np.linalg.norm(v, axis=1)
    az = np.arctan2(v[:, 1], v[:, 0])
    el = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]))
    spacing = {   # beam spacing vectors at the point, per lattice direction
        "az": (r * np.cos(el) * dh)[:, None] * np.stack([-np.sin(az), np.cos(az),
                                                         np.zeros(n)], axis=1),
        "el": (r * dv)[:, None] * np.stack([-np.sin(el) * np.cos(az), -np.sin(el) * np.sin(az),
                                            np.cos(el)], axis=1)}
    for direction, offsets in (("az", ((1, 0), (-1, 0))), ("el", ((0, 1), (0, -1)))):
        found = np.zeros(n, bool)
        for da, de in offsets:     # the two neighbours along this lattice direction
            q = ((idx[:, 0] + da) << 32) + (idx[:, 1] + de)
            pos = np.minimum(np.searchsorted(skey, q), n - 1)
            nb = order[pos]
            ok = (skey[pos] == q) & (item[nb] == item)
            steps[ok] = np.maximum(steps[ok], np.abs(p[nb[ok]] - p[ok]))
            found |= ok
        steps[~found] = np.maximum(steps[~found], np.abs(spacing[direction][~found]))
    return np.minimum(steps, cell_m)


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
        raise InputError(f"offset_range: expected 0 <= lo <= hi metres, got {offset_range!r}")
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
            raise InputError("negative_points: give rng (a numpy.random.Generator) or offsets")
        u = rng.uniform(lo, hi, size=len(p))
    else:
        u = np.asarray(offsets, float).reshape(-1)
        if u.shape != (len(p),) or not np.isfinite(u).all():
            raise InputError(f"offsets: expected {len(p)} finite values, got shape {u.shape}")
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
        raise InputError(f"rng: expected a numpy.random.Generator, got {type(rng).__name__}")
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
        raise InputError("truth_tolerance_m: must be a finite number >= 0, "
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
