"""Stereo matching, trinocular fusion and triangulation (SPEC §4).

Methods, registered under the scenario's names in
:data:`bumperlab.registry.STEREO_METHODS` (each a :class:`Method`,
:mod:`.registry`):

- ``sparse-edge`` (:mod:`.sparse_edge`): the virtual bumper's method,
  small-window matching on dilated Canny edges (:mod:`.edges`), Left–Right
  and Up–Left, checked in the third view (:mod:`.third_view`);
- ``dense`` (:mod:`.dense`): dense SAD 11x11;
- ``dense-rowcol`` (:mod:`.rowcol`): dense, then row and column mode filters;
- ``poi-ssd``, ``poi-vnc``, ``poi-ssd-vnc`` (:mod:`.poi`): Shi–Tomasi points.

Kernels: costs (:mod:`.costs`, census codes :mod:`.census`), the running-sum
window kernel (:mod:`.window`), the constraints (:mod:`.constraints`) and
winner-takes-all on cost rows (:mod:`.wta`), word-level helpers
(:mod:`.bits`), image preparation (:mod:`.preprocess`). After matching:
propagation along edges (:mod:`.propagate`), fusion in inverse depth
(:mod:`.fusion`), span filling (:mod:`.span_fill`), triangulation
(:mod:`.triangulation`). Data types in :mod:`.types`, invalid-pixel reasons
in :mod:`.constants`. :func:`match_capture` runs any method on a
:class:`~bumperlab.sensors.base.StereoCapture`, :func:`match_pair` on one
pair; :func:`~bumperlab.stereo.middlebury.evaluate_motorcycle` scores them
all on Middlebury Motorcycle.

Importing this package compiles nothing: the numba kernels compile (or load
from their cache) on first use.
"""

from bumperlab.stereo.constraints import disparity_range
from bumperlab.stereo.dense import dense_sad
from bumperlab.stereo.fusion import fuse
from bumperlab.stereo.methods import METHODS, match_capture, match_pair, options_from_config
from bumperlab.stereo.poi import poi_stereo
from bumperlab.stereo.registry import Method, get_method, per_pair, register_method
from bumperlab.stereo.rowcol import column_filter, row_filter, rowcol_filter
from bumperlab.stereo.triangulation import triangulate, triangulate_inverse_depth
from bumperlab.stereo.types import DisparityMap, FusedDepth, StereoResult
from bumperlab.stereo.wta import winner_takes_all

__all__ = ["METHODS", "DisparityMap", "FusedDepth", "Method", "StereoResult", "column_filter",
           "dense_sad", "disparity_range", "fuse", "get_method", "match_capture", "match_pair",
           "options_from_config", "per_pair", "poi_stereo", "register_method", "row_filter",
           "rowcol_filter", "triangulate", "triangulate_inverse_depth", "winner_takes_all"]
