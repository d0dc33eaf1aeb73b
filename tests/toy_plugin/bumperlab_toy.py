"""A toy stereo method, the whole of it: OpenCV's block matcher on each pair.

What adding a method takes (CONTRIBUTING.md): a matcher of one pair in the
working frame, made a :class:`~bumperlab.stereo.registry.Method` by
:func:`~bumperlab.stereo.registry.per_pair`, and one registration:
``register_method("toy-bm", METHOD)`` in a script or a test, or an entry
point ``toy-bm = "bumperlab_toy:METHOD"`` in the group
``bumperlab.stereo_methods`` of an installed package.
"""

import cv2
import numpy as np

from bumperlab.stereo import Method, per_pair

#: The method's options (the scenario's ``block_size`` reaches it).
DEFAULTS = {"block_size": 11}


def block_match(ref, tgt, *, min_disparity, num_disparities, block_size):
    """``cv2.StereoBM`` on one pair (match at x − d): disparities, pixels; nan = none."""
    bm = cv2.StereoBM_create(numDisparities=-(-num_disparities // 16) * 16, blockSize=block_size)
    bm.setMinDisparity(min_disparity)
    d = bm.compute(ref, tgt).astype(np.float32) / 16
    return np.where(d >= min_disparity, d, np.nan)


METHOD = Method(per_pair(block_match, DEFAULTS), DEFAULTS)
