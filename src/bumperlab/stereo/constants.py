"""Named constants of the stereo package: invalid-pixel reasons, sources, pairs.

Every :class:`~bumperlab.stereo.types.DisparityMap` carries an ``invalid``
(h, w) uint8 array whose bits say *why* a pixel has no disparity, so an
evaluation can attribute misses to causes (after Pandora's ``constants.py``).
A pixel may carry several reasons; 0 means valid.
"""

from __future__ import annotations

#: Not on a (dilated) edge of the reference image (sparse-edge), or not a
#: point of interest (POI methods): the method did not try this pixel.
NO_EDGE = 1
#: No candidate of the disparity range lies inside the target image (or every
#: candidate was excluded, e.g. no target edge pixel on the epipolar line).
OUT_OF_RANGE = 2
#: The left–right (mutual) consistency check failed: matching back from the
#: target pixel lands more than ``lr_tolerance`` px from the origin.
LR_CHECK = 4
#: Uniqueness: (C2 − C1) / C1 below ``uniqueness_ratio`` (C2 the best cost
#: outside ±1 of the winner), or a tie.
UNIQUENESS = 8
#: The matching window does not fit inside the reference image.
BORDER = 16
#: Too little texture in the window (zero variance for VNC, below the
#: texture threshold for dense SAD).
LOW_TEXTURE = 32
#: Fusion: found in one pair only, but the edge orientation is not valid for
#: that pair (a near-horizontal edge from Left–Right, a near-vertical edge from
#: Up–Left); in a pair's own map: an edge pixel sparse-edge's orientation gate
#: left to the other pair.
ORIENTATION = 64
#: Dropped by a post filter: the row/column mode filter, or SSD and VNC
#: disagreeing in ``poi-ssd-vnc``; or no value from a matcher that gives no
#: reason (:func:`~bumperlab.stereo.registry.per_pair`).
FILTERED = 128

#: Bit name of every reason, in bit order.
INVALID_REASONS = {
    NO_EDGE: "no_edge",
    OUT_OF_RANGE: "out_of_range",
    LR_CHECK: "lr_check",
    UNIQUENESS: "uniqueness",
    BORDER: "border",
    LOW_TEXTURE: "low_texture",
    ORIENTATION: "orientation",
    FILTERED: "filtered",
}

#: Bits of the fused map's ``source``: which pair(s) a pixel's depth came from.
SOURCE_LR = 1
SOURCE_UL = 2
#: Filled between edges of one depth (:mod:`~bumperlab.stereo.span_fill`).
SOURCE_FILL = 4

#: Search axes: Left–Right pairs search along rows, Up–Left along columns.
AXES = ("horizontal", "vertical")

#: Which pairs of a trinocular capture to use (the scenario's ``pairs``).
PAIRS = ("both", "horizontal", "vertical")

#: "No candidate" in int32 cost rows (int16 rows use 32767); below 2**22 so a
#: cost packs with its disparity index into one int32 WTA key.
INF_COST = (1 << 22) - 1


def describe_invalid(bits: int) -> list[str]:
    """Names of the reasons set in ``bits`` (one pixel's ``invalid`` value).

    Parameters
    ----------
    bits : int
        One pixel's reason bits (an element of ``DisparityMap.invalid``,
        uint8 or int); 0 = valid.

    Returns
    -------
    list of str
        The :data:`INVALID_REASONS` names of the set bits, in bit order;
        empty for 0.

    Examples
    --------
    >>> describe_invalid(LR_CHECK | UNIQUENESS)
    ['lr_check', 'uniqueness']
    """
    return [name for bit, name in INVALID_REASONS.items() if int(bits) & bit]
