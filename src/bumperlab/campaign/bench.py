"""``bumperlab bench``: speed figures as JSON (targets live here, never in tests)."""

from __future__ import annotations


def run_bench(*, repeats: int = 25) -> dict:
    """One trinocular frame against cv2.StereoBM, plus rendering and depth sensors.

    ``repeats`` frames, each followed by one StereoBM pair, give the medians
    (25: under a second in all, and a median a short slow spell of a shared
    machine moves less than it moves one of 5).

    Returns
    -------
    dict
        CONTRACT's keys (``trinocular_frame_ms``, ``opencv_bm_pair_ms``,
        ``ratio``, ``resolution``, ``num_disparities``, ``threads``) and the
        render / sensor timings.
    """
    import importlib
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[3] / "benchmarks"
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    import numpy as np

    from bumperlab.bumper.pipeline import bumper_decision
    from bumperlab.scenario import Vehicle
    from bumperlab.world.scene import set_ray_threads

    set_ray_threads(1)  # CONTRACT: same thread count for every figure
    vehicle = Vehicle()
    rng = np.random.default_rng(0)

    def floor_and_decision(result):
        # the rest of one frame: floor removal, detection volume, decision
        bumper_decision(result.points, vehicle, detector_latency_s=0.05, frame_rate_hz=15.0,
                        rng=rng)

    out: dict = {}
    stereo = importlib.import_module("bench_stereo")
    out.update(stereo.bench_trinocular(repeats=repeats, post=floor_and_decision))
    for mod, fn in (("bench_render", "bench_render"), ("bench_depth", "bench_depth")):
        try:
            m = importlib.import_module(mod)
        except ImportError:
            continue
        out.update(getattr(m, fn)(repeats=3))
    return out
