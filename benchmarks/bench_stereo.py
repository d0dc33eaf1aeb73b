"""Benchmark: one trinocular frame against cv2.StereoBM on one pair (CONTRACT ``bench``).

The frame is what the virtual bumper does per capture: sparse edge stereo on
both pairs (Left–Right and Up–Left), fusion, triangulation into the vehicle
frame, and ``post`` (the bumper's floor removal and decision, a callable the
caller passes; timed as part of the frame). The reference is
``cv2.StereoBM`` (block size 9) on the Left–Right pair of the same images,
searching the disparities the frame's matchers search: the distances of
interest start at 1 m, and the matchers search out to
:data:`~bumperlab.stereo.methods.SEARCH_MAX_DISTANCE_M` (100 m) before they
keep what lies within 10 m (so that a far wall does not match a repeated
structure inside the range), i.e. 112 disparities from 1 at f = 500 px,
B = 0.2 m; StereoBM on only the 96 of 1–10 m would do 14 % less work than
the frame it is compared with. Same process, one thread for OpenCV and
numba, the two timed alternately so both see the same machine load; medians.

Images: the CONTRACT's example scene (the paper4 rig at 5 m in the workshop,
rendered by the simulator) when the renderer is available, else a synthetic
textured scene with planted disparities (:mod:`bumperlab.stereo.synthetic`).

Run ``python benchmarks/bench_stereo.py`` for the JSON.
"""

from __future__ import annotations

import json
import time

import cv2
import numpy as np

from bumperlab.stereo.methods import (DEFAULT_DISTANCES_M, SEARCH_MAX_DISTANCE_M, match_capture,
                                      pair_ranges)
from bumperlab.stereo.middlebury import single_thread

BM_BLOCK_SIZE = 9
RESOLUTION = (640, 480)


def _rendered_capture():
    """The workshop-5m scene's trinocular capture, or None without a renderer."""
    try:
        from bumperlab import pipeline
        from bumperlab.scenario import parse_scenario
    except ImportError:
        return None
    scenario = parse_scenario({
        "version": 1, "name": "bench", "seed": 3,
        "environment": {"preset": "workshop", "wall_texture": "brick",
                        "floor_texture": "concrete"},
        "rig": {"model": "paper4", "distance_m": 5.0},
        "sensors": [{"kind": "trinocular", "name": "trino"}], "ground_truth": "exact"})
    try:
        sim = pipeline.build(scenario)
    except (ImportError, AttributeError):
        return None
    sensor = sim.sensors["trino"]
    return sensor.capture(sim.scene, pipeline.stream(scenario.seed, pipeline.STREAM_SENSOR, 0))


def _synthetic_capture():
    """A textured wall at 8 m with bars and a box nearer (planted disparities)."""
    from bumperlab.stereo.synthetic import Layer, planted_capture

    w, h = RESOLUTION
    yy, xx = np.mgrid[0:h, 0:w]
    layers = [Layer(13, seed=1),                                        # wall, 7.7 m
              Layer(40, mask=(xx > 300) & (xx < 304), value=25.0),      # vertical bar, 2.5 m
              Layer(33, mask=(yy > 200) & (yy < 204) & (xx > 100), value=25.0),  # horizontal bar
              Layer(25, mask=(abs(xx - 480) < 60) & (abs(yy - 320) < 80), seed=2)]  # a box, 4 m
    cap, _ = planted_capture((h, w), layers, noise=2.0, seed=5)
    return cap


def bench_trinocular(repeats: int = 5, *, post=None, method: str = "sparse-edge",
                     capture=None) -> dict:
    """Median time of one trinocular frame and of StereoBM on one pair.

    Parameters
    ----------
    repeats : int
        Timed runs of each (after one warm-up).
    post : callable, optional
        ``post(result)`` after triangulation (the bumper's floor removal and
        decision), timed with the frame.
    method : str
        The stereo method of the frame.
    capture : StereoCapture, optional
        Images to use (default: rendered, else synthetic).

    Returns
    -------
    dict
        ``trinocular_frame_ms``, ``opencv_bm_pair_ms``, ``ratio`` (frame / BM),
        ``resolution`` [w, h], ``num_disparities``, ``threads`` (1), and
        ``images`` ("rendered" | "synthetic"), ``frame_stages_ms``.
    """
    source = "given"
    if capture is None:
        capture = _rendered_capture()
        source = "rendered"
        if capture is None:
            capture = _synthetic_capture()
            source = "synthetic"
    left = capture.images["left"].image
    right = capture.images["right"].image
    # the disparities match_capture searches by default (see the module notes)
    (dmin, num), _ = pair_ranges(capture, min_distance_m=DEFAULT_DISTANCES_M[0],
                                 max_distance_m=SEARCH_MAX_DISTANCE_M)
    bm = cv2.StereoBM_create(numDisparities=num, blockSize=BM_BLOCK_SIZE)
    bm.setMinDisparity(dmin)
    frame_ms, bm_ms, stages = [], [], []
    with single_thread():
        match_capture(capture, method=method, pairs="both", post=post)  # warm-up / JIT
        bm.compute(left, right)
        for _ in range(max(1, repeats)):
            t0 = time.perf_counter()
            res = match_capture(capture, method=method, pairs="both", post=post)
            t1 = time.perf_counter()
            bm.compute(left, right)
            t2 = time.perf_counter()
            frame_ms.append((t1 - t0) * 1e3)
            bm_ms.append((t2 - t1) * 1e3)
            stages.append(res.timing_ms)
    frame = float(np.median(frame_ms))
    ref = float(np.median(bm_ms))
    return {"trinocular_frame_ms": round(frame, 3), "opencv_bm_pair_ms": round(ref, 3),
            "ratio": round(frame / ref, 3), "resolution": [int(left.shape[1]), int(left.shape[0])],
            "num_disparities": int(num), "threads": 1, "images": source, "method": method,
            "points": int(len(res.points)),
            "frame_stages_ms": {k: round(float(np.median([s[k] for s in stages])), 3)
                                for k in stages[0]}}


if __name__ == "__main__":  # pragma: no cover
    print(json.dumps(bench_trinocular(), indent=2))
