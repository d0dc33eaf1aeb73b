"""What a stereo method is, and how one is registered under a scenario name.

The names live in :data:`bumperlab.registry.STEREO_METHODS` (so the scenario
reads them without importing this stage); each entry is a :class:`Method`.
A new method is one module that defines a :class:`Method` and one
registration: a line in that table (built in), an entry point (a plugin) or
:func:`register_method` (a test, a script). :func:`per_pair` turns a matcher
of one pair into a method's ``views``. CONTRIBUTING.md shows the recipe.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from bumperlab.registry import STEREO_METHODS
from bumperlab.stereo.constants import FILTERED
from bumperlab.stereo.pairs import from_working, to_working
from bumperlab.stereo.types import DisparityMap, PairSet


@dataclass(frozen=True)
class Method:
    """A stereo method as :func:`~bumperlab.stereo.methods.match_capture` runs it.

    Attributes
    ----------
    views : callable
        ``views(left, pairs: PairSet, **options) -> (d_lr, d_ul, gradients)``:
        the Left–Right and Up–Left :class:`DisparityMap` (None for a pair not
        in ``pairs``) and Left's Sobel ``(gx, gy)`` or None.
    defaults : dict
        The method's own options and their defaults.
    gated : bool
        ``views`` takes ``min_edge_angle`` (sparse-edge's orientation gate,
        which must agree with fusion's).
    min_support : int
        Default of the ``min_support`` option
        (:func:`~bumperlab.stereo.fusion.support_filter`; 0 = off).
    span_fill_m : float
        Default of the ``span_fill_m`` option, metres
        (:func:`~bumperlab.stereo.span_fill.span_fill`; 0 = off).
    point_matcher : bool
        Matches a few points of interest: ``stereo-eval`` also reports its
        ``matches`` and ``false_match_share``.
    """

    views: Callable
    defaults: dict = field(default_factory=dict)
    gated: bool = False
    min_support: int = 0
    span_fill_m: float = 0.0
    point_matcher: bool = False


def register_method(name: str, method: Method | str, *, replace: bool = False) -> Method | str:
    """Register a stereo method under a scenario name (``sensors[].method``).

    Parameters
    ----------
    name : str
        The scenario's name (lower case, digits, ``-``, ``_``, ``.``).
    method : Method or str
        The method, or ``"module:attribute"`` naming one (imported on use).
    replace : bool
        Replace a method of that name.

    Returns
    -------
    Method or str
        ``method``.

    Raises
    ------
    TypeError
        ``method`` is neither a :class:`Method` nor a text.
    ValueError
        A malformed name, or one taken (without ``replace``).
    """
    if not isinstance(method, (Method, str)):
        raise TypeError(f"stereo method {name!r}: expected a Method, got {type(method).__name__}")
    return STEREO_METHODS.register(name, method, replace=replace)


def get_method(name: str) -> Method:
    """The registered :class:`Method` of a name.

    Raises
    ------
    ValueError
        ``name`` is not registered (the message lists the names).
    TypeError
        The entry is not a :class:`Method` (a plugin's mistake).
    """
    if name not in STEREO_METHODS:
        raise ValueError(STEREO_METHODS.unknown(name))
    method = STEREO_METHODS[name]
    if not isinstance(method, Method):
        raise TypeError(f"stereo method {name!r} is registered as a "
                        f"{type(method).__name__}, not a Method")
    return method


def per_pair(match: Callable, defaults: dict | None = None) -> Callable:
    """A method's ``views`` from a matcher of one pair in the working frame.

    Parameters
    ----------
    match : callable
        ``match(ref, target, *, min_disparity, num_disparities, **options)``
        on (h, w) uint8 images in the working frame of
        :mod:`~bumperlab.stereo.pairs` (the target's match of x is at
        x − d, for both pairs), returning (h, w) disparities in pixels
        (``nan`` = none; those pixels get the reason ``FILTERED``).
    defaults : dict, optional
        Its options; others are refused.

    Returns
    -------
    callable
        ``views(left, pairs, **options)`` as :attr:`Method.views` wants.
    """
    defaults = dict(defaults or {})

    def views(left: np.ndarray, pairs: PairSet, **options):
        unknown = set(options) - set(defaults)
        if unknown:
            raise ValueError(f"unknown option(s) {', '.join(sorted(unknown))}; known: "
                             f"{', '.join(defaults) or 'none'}")
        opts = {**defaults, **options}
        maps = {}
        for p in pairs.each():
            d = match(to_working(left, p.axis), to_working(p.target, p.axis),
                      min_disparity=p.min_disparity, num_disparities=p.num_disparities, **opts)
            d = np.ascontiguousarray(from_working(np.asarray(d, np.float32), p.axis))
            d[~np.isfinite(d)] = np.nan
            bits = np.where(np.isfinite(d), 0, FILTERED).astype(np.uint8)
            maps[p.name] = DisparityMap(d, bits, p.axis, p.min_disparity, p.num_disparities,
                                        p.focal_px, p.baseline_m)
        return maps.get("right"), maps.get("up"), None

    return views
