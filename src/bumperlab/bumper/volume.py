"""The detection volume ahead of the truck: a stop zone and a slow-down zone.

Both zones are boxes in the vehicle frame (REP 103: x forward, y left, z up):

- across: the B56.5 path width, vehicle width + 0.5 m, centred on the path;
- up: from a floor margin above the floor to the vehicle height;
- along: the stop zone from the vehicle front to the stopping distance S,
  then the slow-down zone of length ``slow_length_m`` (default: another S).

Why another S: an obstacle in the slow zone is reached by the stop zone after
the truck has covered ``slow_length_m``; with that length equal to S the truck
has at least one full braking distance (with all of S's margins) to slow down
smoothly before an emergency stop would be needed, at any speed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from bumperlab.bumper.floor import FLOOR_MARGIN_M

#: ANSI/ITSDF B56.5-2012: path width = vehicle width + 0.5 m.
PATH_MARGIN_M = 0.5


class Zone(IntEnum):
    """Zone code of a point: what it asks the truck to do."""

    OUTSIDE = 0
    SLOW = 1
    STOP = 2


@dataclass(frozen=True)
class DetectionVolume:
    """The volume in front of the truck that must be free of obstacles.

    Attributes
    ----------
    vehicle_width_m : float
        Width of the truck, metres; the path is ``path_margin_m`` wider.
    vehicle_height_m : float
        Height of the truck, metres: the top of the volume.
    stop_length_m : float
        Length of the stop zone, metres: the stopping distance S.
    slow_length_m : float or None
        Length of the slow-down zone beyond the stop zone, metres; None means
        ``stop_length_m`` (see the module notes); 0 disables it.
    front_x_m : float
        x of the vehicle front in the vehicle frame, metres; both zones start
        there.
    floor_margin_m : float
        Bottom of the volume above the floor, metres.
    path_margin_m : float
        Path width minus vehicle width, metres (B56.5: 0.5).
    center_y_m : float
        y of the path's centre line, metres.
    """

    vehicle_width_m: float
    vehicle_height_m: float
    stop_length_m: float
    slow_length_m: float | None = None
    front_x_m: float = 0.0
    floor_margin_m: float = FLOOR_MARGIN_M
    path_margin_m: float = PATH_MARGIN_M
    center_y_m: float = 0.0

    def __post_init__(self):
        if self.slow_length_m is None:
            object.__setattr__(self, "slow_length_m", float(self.stop_length_m))
        for name in ("vehicle_width_m", "vehicle_height_m", "stop_length_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        for name in ("slow_length_m", "floor_margin_m", "path_margin_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
        if not (math.isfinite(self.front_x_m) and math.isfinite(self.center_y_m)):
            raise ValueError("front_x_m and center_y_m must be finite")
        if self.floor_margin_m >= self.vehicle_height_m:
            raise ValueError(f"floor_margin_m ({self.floor_margin_m}) must be below "
                             f"vehicle_height_m ({self.vehicle_height_m})")

    @classmethod
    def from_vehicle(cls, vehicle_cfg, *, stop_length_m: float, **options) -> "DetectionVolume":
        """The volume for a scenario's ``vehicle`` block.

        Parameters
        ----------
        vehicle_cfg : bumperlab.scenario.Vehicle
            Anything with ``width_m`` and ``height_m``.
        stop_length_m : float
            The stopping distance S, metres.
        **options
            Any other attribute of :class:`DetectionVolume`.
        """
        return cls(vehicle_width_m=float(vehicle_cfg.width_m),
                   vehicle_height_m=float(vehicle_cfg.height_m),
                   stop_length_m=float(stop_length_m), **options)

    @property
    def path_width_m(self) -> float:
        """Width of both zones, metres: vehicle width + path margin."""
        return self.vehicle_width_m + self.path_margin_m

    @property
    def stop_end_x_m(self) -> float:
        """x where the stop zone ends, metres."""
        return self.front_x_m + self.stop_length_m

    @property
    def slow_end_x_m(self) -> float:
        """x where the slow-down zone ends, metres."""
        return self.stop_end_x_m + self.slow_length_m

    def far_section(self, *, x_m: float | None = None, floor_height_m: float = 0.0,
                    n: int = 5) -> np.ndarray:
        """Points spanning the volume's cross-section, where the sensor must see.

        A grid of ``n`` x ``n`` points across the path width and from the
        floor margin to the vehicle height, at ``x = x_m`` (default the stop
        zone's far end): a sensor that sees the whole cross-section there sees
        every obstacle before it enters the stop zone as the truck drives on
        (the near part of the volume may lie below its field of view, as the
        floor in front of any forward-looking camera).

        Parameters
        ----------
        x_m : float, optional
            Where, vehicle frame, metres; default :attr:`stop_end_x_m`.
        floor_height_m : float
            Height of the floor in the vehicle frame, metres (the volume's
            heights are above the floor).
        n : int
            Points per side (>= 2).

        Returns
        -------
        (n², 3) float
            Vehicle frame, metres.

        Examples
        --------
        >>> vol = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=6.0)
        >>> vol.far_section(n=2).tolist()
        [[6.0, -0.75, 0.05], [6.0, -0.75, 2.0], [6.0, 0.75, 0.05], [6.0, 0.75, 2.0]]
        """
        half = 0.5 * self.path_width_m
        y, z = np.meshgrid(np.linspace(self.center_y_m - half, self.center_y_m + half, n),
                           np.linspace(self.floor_margin_m, self.vehicle_height_m, n),
                           indexing="ij")
        x = self.stop_end_x_m if x_m is None else float(x_m)
        return np.column_stack([np.full(y.size, x), y.ravel(), z.ravel() + float(floor_height_m)])

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Zone code of every point.

        Parameters
        ----------
        points : (n, 3) float
            Vehicle frame, metres; z is height above the floor. Non-finite
            points are coded :attr:`Zone.OUTSIDE` (the fault monitor rejects
            them before).

        Returns
        -------
        zones : (n,) int8
            0 outside, 1 slow-down zone, 2 stop zone (:class:`Zone` values).
            The bounds are ``front_x_m <= x <= stop_end_x_m`` (stop),
            ``stop_end_x_m < x <= slow_end_x_m`` (slow),
            ``|y - center_y_m| <= path_width_m / 2`` and
            ``floor_margin_m < z <= vehicle_height_m``.

        Examples
        --------
        >>> vol = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=6.0)
        >>> vol.contains(np.array([[4.0, 0.0, 1.0], [9.0, 0.7, 0.5], [4.0, 0.8, 1.0]])).tolist()
        [2, 1, 0]
        """
        p = np.asarray(points, dtype=float).reshape(-1, 3)
        x, y, z = p[:, 0], p[:, 1], p[:, 2]
        across = ((np.abs(y - self.center_y_m) <= 0.5 * self.path_width_m)
                  & (z > self.floor_margin_m) & (z <= self.vehicle_height_m)
                  & (x >= self.front_x_m))
        zones = np.zeros(len(p), dtype=np.int8)
        zones[across & (x <= self.slow_end_x_m)] = Zone.SLOW
        zones[across & (x <= self.stop_end_x_m)] = Zone.STOP
        return zones
