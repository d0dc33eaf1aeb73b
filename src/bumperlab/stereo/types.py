"""The data types the stereo stages hand over: frozen dataclasses of arrays."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from bumperlab.geometry import PointCloud
from bumperlab.stereo.constants import AXES


@dataclass(frozen=True)
class DisparityMap:
    """Disparities of one rectified pair, on the reference (Left) image's grid.

    Attributes
    ----------
    disparity : (h, w) float32
        Disparity in pixels along the pair's search axis, positive; ``nan``
        where invalid. Horizontal pair: the Right image's match of Left pixel
        (y, x) is at (y, x − d). Vertical pair (Up above Left): the Up image's
        match is at (y + d, x), because optical y points down and the Up
        camera's centre is higher, so a point appears lower in Up.
    invalid : (h, w) uint8
        Reason bits (:mod:`bumperlab.stereo.constants`); 0 where valid.
    axis : {"horizontal", "vertical"}
        The search axis.
    min_disparity, num_disparities : int
        The searched range ``min_disparity ... min_disparity + num_disparities - 1``.
    focal_px : float or None
        Focal length along the search axis (fx for horizontal, fy for
        vertical), pixels; needed for depth.
    baseline_m : float or None
        The pair's baseline, metres; needed for depth.
    candidates : (h, w, 2) float32 or None
        Where ``invalid`` is exactly ``UNIQUENESS``: the two candidate
        disparities the pixel could not choose between (the winner, the best
        outside ±1 of it); undefined elsewhere. Kept by sparse-edge for
        :func:`~bumperlab.stereo.propagate.propagate_along_edges`.
    """

    disparity: np.ndarray
    invalid: np.ndarray
    axis: str
    min_disparity: int = 0
    num_disparities: int = 0
    focal_px: float | None = None
    baseline_m: float | None = None
    candidates: np.ndarray | None = field(default=None, repr=False, compare=False)

    def __post_init__(self):
        d = np.asarray(self.disparity)
        bits = np.asarray(self.invalid)
        if d.ndim != 2 or d.dtype != np.float32:
            raise TypeError(f"DisparityMap: disparity must be a 2D float32 array, got "
                            f"{d.dtype} {d.shape}")
        if bits.shape != d.shape or bits.dtype != np.uint8:
            raise ValueError(f"DisparityMap: invalid must be uint8 of shape {d.shape}, got "
                             f"{bits.dtype} {bits.shape}")
        if self.axis not in AXES:
            raise ValueError(f"DisparityMap: axis must be one of {AXES}, got {self.axis!r}")
        c = self.candidates
        if c is not None and (c.shape != d.shape + (2,) or c.dtype != np.float32):
            raise ValueError(f"DisparityMap: candidates must be float32 of shape "
                             f"{d.shape + (2,)}, got {c.dtype} {c.shape}")

    @property
    def shape(self) -> tuple[int, int]:
        """(h, w) of the map."""
        return self.disparity.shape

    @property
    def valid(self) -> np.ndarray:
        """(h, w) bool, True where a disparity was accepted."""
        return np.isfinite(self.disparity)

    def count(self) -> int:
        """Number of valid pixels.

        Returns
        -------
        int
            Pixels with a finite disparity.
        """
        return int(np.count_nonzero(self.valid))

    def inverse_depth(self) -> np.ndarray:
        """The map as inverse depth.

        Returns
        -------
        (h, w) float32
            1/Z = d / (f·B), 1/m, with ``f = focal_px`` (pixels) and
            ``B = baseline_m`` (metres); ``nan`` where invalid.

        Raises
        ------
        ValueError
            When the map has no focal length or baseline.
        """
        if not self.focal_px or not self.baseline_m:
            raise ValueError("DisparityMap: inverse depth needs focal_px and baseline_m")
        return (self.disparity / np.float32(self.focal_px * self.baseline_m)).astype(np.float32)


@dataclass(frozen=True)
class FusedDepth:
    """The trinocular combination of D_LR and D_UL (:func:`~bumperlab.stereo.fusion.fuse`).

    Attributes
    ----------
    inverse_depth : (h, w) float32
        1/Z in 1/m; ``nan`` where no pair gave an accepted value.
    source : (h, w) uint8
        ``SOURCE_LR`` / ``SOURCE_UL`` bits of the pairs that contributed.
    rejected : (h, w) uint8
        ``ORIENTATION`` where a single-pair value was dropped for its edge
        orientation, else 0.
    """

    inverse_depth: np.ndarray
    source: np.ndarray
    rejected: np.ndarray


@dataclass(frozen=True)
class StereoResult:
    """What one stereo method made of one capture (:func:`~bumperlab.stereo.methods.match_capture`).

    Attributes
    ----------
    method : str
        The method's registered name.
    pairs : {"both", "horizontal", "vertical"}
    disparity_lr : DisparityMap or None
        Left–Right map (None when the pair was not used).
    disparity_ul : DisparityMap or None
        Up–Left map (None when the pair was not used or there is no Up image).
    inverse_depth : (h, w) float32
        Fused 1/Z, 1/m, ``nan`` = no depth (on the Left image grid).
    disparity : (h, w) float32
        The same in Left–Right pixel units, d = f_x·B_LR / Z (``nan`` = none),
        whichever pair a pixel's depth came from.
    source : (h, w) uint8
        Which pair(s) each pixel's depth came from (``SOURCE_*`` bits).
    points : PointCloud
        Triangulated points in the vehicle frame; origin = Left camera centre.
    points_optical : (n, 3) float
        The same points in the Left camera's optical frame, metres.
    pixels : (n, 2) int
        (row, column) of each point in the Left image.
    timing_ms : dict
        Wall time of the stages, milliseconds.
    """

    method: str
    pairs: str
    disparity_lr: DisparityMap | None
    disparity_ul: DisparityMap | None
    inverse_depth: np.ndarray
    disparity: np.ndarray
    source: np.ndarray
    points: PointCloud
    points_optical: np.ndarray
    pixels: np.ndarray
    timing_ms: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Pair:
    """One target image of Left with its search range and calibration.

    Attributes
    ----------
    name : {"right", "up"}
    target : (h, w) uint8
    axis : {"horizontal", "vertical"}
        Right searches along rows, Up along columns.
    min_disparity, num_disparities : int
    focal_px, baseline_m : float or None
        Stored in the pair's DisparityMap (for inverse depth).
    """

    name: str
    target: np.ndarray
    axis: str
    min_disparity: int
    num_disparities: int
    focal_px: float | None = None
    baseline_m: float | None = None

    def match_kwargs(self) -> dict:
        """The keywords every pair matcher takes.

        Returns
        -------
        dict
            ``axis``, ``min_disparity``, ``num_disparities``, ``focal_px``
            and ``baseline_m`` of this pair.
        """
        return {"axis": self.axis, "min_disparity": self.min_disparity,
                "num_disparities": self.num_disparities, "focal_px": self.focal_px,
                "baseline_m": self.baseline_m}


@dataclass(frozen=True)
class PairSet:
    """The pairs of a trinocular (or binocular) set that a method matches.

    Attributes
    ----------
    right, up : Pair or None
        Left–Right and Up–Left; None skips that pair.
    """

    right: Pair | None = None
    up: Pair | None = None

    @classmethod
    def from_images(cls, *, right=None, up=None, lr_range, ul_range=None, focal_lr=None,
                    focal_ul=None, baseline_lr=None, baseline_ul=None) -> "PairSet":
        """Both pairs from images and ranges.

        Parameters
        ----------
        right, up : (h, w) uint8, optional
            The targets; None leaves that pair out.
        lr_range, ul_range : (int, int)
            ``(min_disparity, num_disparities)`` of each pair, pixels
            (``ul_range`` defaults to ``lr_range``).
        focal_lr, focal_ul : float, optional
            Focal length along each pair's search axis (fx, fy), pixels.
        baseline_lr, baseline_ul : float, optional
            Baselines, metres.

        Returns
        -------
        PairSet
            ``right`` a horizontal :class:`Pair` named ``"right"``, ``up`` a
            vertical one named ``"up"``.
        """
        ul = ul_range or lr_range
        return cls(
            None if right is None else Pair("right", right, "horizontal", int(lr_range[0]),
                                            int(lr_range[1]), focal_lr, baseline_lr),
            None if up is None else Pair("up", up, "vertical", int(ul[0]), int(ul[1]),
                                         focal_ul, baseline_ul))

    @property
    def both(self) -> bool:
        """True when both the Right and the Up pair are present."""
        return self.right is not None and self.up is not None

    def each(self) -> tuple:
        """The present pairs, Right first.

        Returns
        -------
        tuple of Pair
            0, 1 or 2 pairs.
        """
        return tuple(p for p in (self.right, self.up) if p is not None)
