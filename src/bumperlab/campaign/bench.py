"""``bumperlab bench``: speed figures as JSON (targets live here, never in tests).

Four benchmarks, each also a script in the source tree's ``benchmarks/``
(thin wrappers over the functions here, so that an installed bumperlab has
the command too):

- :func:`bench_trinocular`: one trinocular frame against ``cv2.StereoBM`` on
  one pair (CONTRACT ``bench``);
- :func:`bench_render`: rendering one trinocular frame set;
- :func:`bench_depth`: one frame of each depth sensor (Kinect v1, SR3000 TOF);
- :func:`bench_temporal`: the temporal bumper stage per frame.

:func:`run_bench` runs the four; its JSON names, per figure, the scene the
figure was measured on (``scenes``) and the timed runs its median is of
(``repeats``), as the benchmarks do not share one scene.
"""

from __future__ import annotations

import time

import numpy as np

#: The scene every benchmark builds on: the workshop preset's own textures.
WORKSHOP = "workshop (brick walls, concrete floor)"

# -- one trinocular frame against cv2.StereoBM ----------------------------------

BM_BLOCK_SIZE = 9
RESOLUTION = (640, 480)
#: Rig distance of the trinocular frame's scene (CONTRACT's example scene), metres.
TRINOCULAR_DISTANCE_M = 5.0
#: Scenario seed of the trinocular frame's images.
TRINOCULAR_SEED = 3


def _rendered_capture():
    """The workshop-5m scene's trinocular capture (CONTRACT's example scene)."""
    from bumperlab import pipeline
    from bumperlab.scenario import parse_scenario

    scenario = parse_scenario({
        "version": 1, "name": "bench", "seed": TRINOCULAR_SEED,
        "environment": {"preset": "workshop", "wall_texture": "brick",
                        "floor_texture": "concrete"},
        "rig": {"model": "paper4", "distance_m": TRINOCULAR_DISTANCE_M},
        "sensors": [{"kind": "trinocular", "name": "trino"}], "ground_truth": "exact"})
    sim = pipeline.build(scenario)
    sensor = sim.sensors["trino"]
    return sensor.capture(sim.scene, pipeline.stream(scenario.seed, pipeline.STREAM_SENSOR, 0))


def bench_trinocular(repeats: int = 5, *, post=None, method: str = "sparse-edge",
                     capture=None) -> dict:
    """Median time of one trinocular frame and of StereoBM on one pair.

    The frame is what the virtual bumper does per capture: sparse edge stereo
    on both pairs, fusion, triangulation and ``post``. The reference is
    ``cv2.StereoBM`` (block 9) on the same Left–Right pair over the
    disparities the frame searches (1 m to
    :data:`~bumperlab.stereo.methods.SEARCH_MAX_DISTANCE_M`: 112 at f = 500 px,
    B = 0.2 m). One thread for OpenCV and numba, the two timed alternately
    under the same load; medians.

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
        Images to use (default: the CONTRACT's example scene, the paper4 rig
        at 5 m in the workshop, rendered by the simulator).

    Returns
    -------
    dict
        ``trinocular_frame_ms``, ``opencv_bm_pair_ms``, ``ratio`` (frame / BM),
        ``resolution`` [w, h], ``num_disparities``, ``threads`` (1), and
        ``images`` ("rendered" | "given"), ``method``, ``points``,
        ``frame_stages_ms``, ``calibration_check_ms`` (the bumper's
        calibration-health check of the same images,
        :func:`~bumperlab.bumper.calibration.calibration_faults`, timed
        apart), ``floor_check_ms`` (the floor's disparity against the mount,
        :func:`~bumperlab.bumper.floor_disparity.floor_disparities`, timed
        apart), ``repeats``, ``scene`` (what the images show).
    """
    import cv2

    from bumperlab.bumper.calibration import calibration_faults
    from bumperlab.bumper.floor_disparity import floor_disparities
    from bumperlab.stereo.methods import (DEFAULT_DISTANCES_M, SEARCH_MAX_DISTANCE_M,
                                          match_capture, pair_ranges)
    from bumperlab.stereo.middlebury import single_thread

    if capture is None:
        capture, source = _rendered_capture(), "rendered"
        scene = (f"{WORKSHOP}, paper4 rig at {TRINOCULAR_DISTANCE_M:g} m, rendered with "
                 f"seed {TRINOCULAR_SEED}")
    else:
        source, scene = "given", "the images given"
    left = capture.images["left"].image
    right = capture.images["right"].image
    # the disparities match_capture searches by default (see above)
    (dmin, num), _ = pair_ranges(capture, min_distance_m=DEFAULT_DISTANCES_M[0],
                                 max_distance_m=SEARCH_MAX_DISTANCE_M)
    bm = cv2.StereoBM_create(numDisparities=num, blockSize=BM_BLOCK_SIZE)
    bm.setMinDisparity(dmin)
    frame_ms, bm_ms, stages, calib_ms, floor_ms = [], [], [], [], []
    runs = max(1, repeats)
    with single_thread():
        match_capture(capture, method=method, pairs="both", post=post)  # warm-up / JIT
        bm.compute(left, right)
        calibration_faults(capture)
        floor_disparities(capture)
        for _ in range(runs):
            t0 = time.perf_counter()
            res = match_capture(capture, method=method, pairs="both", post=post)
            t1 = time.perf_counter()
            bm.compute(left, right)
            t2 = time.perf_counter()
            calibration_faults(capture)   # the bumper's per-frame calibration check
            t3 = time.perf_counter()
            floor_disparities(capture)    # the bumper's per-frame floor check
            floor_ms.append((time.perf_counter() - t3) * 1e3)
            frame_ms.append((t1 - t0) * 1e3)
            bm_ms.append((t2 - t1) * 1e3)
            calib_ms.append((t3 - t2) * 1e3)
            stages.append(res.timing_ms)
    frame = float(np.median(frame_ms))
    ref = float(np.median(bm_ms))
    return {"trinocular_frame_ms": round(frame, 3), "opencv_bm_pair_ms": round(ref, 3),
            "ratio": round(frame / ref, 3), "resolution": [int(left.shape[1]), int(left.shape[0])],
            "num_disparities": int(num), "threads": 1, "images": source, "method": method,
            "points": int(len(res.points)),
            "frame_stages_ms": {k: round(float(np.median([s[k] for s in stages])), 3)
                                for k in stages[0]},
            "calibration_check_ms": round(float(np.median(calib_ms)), 3),
            "floor_check_ms": round(float(np.median(floor_ms)), 3),
            "repeats": runs, "scene": scene}


# -- rendering one trinocular frame set -------------------------------------------

#: Rig distance of the rendering benchmark's scene, metres.
RENDER_DISTANCE_M = 5.0


def bench_render(repeats: int = 3) -> dict:
    """Time ``TrinocularCamera.capture`` at the default configuration.

    One trinocular frame set (3 x 640x480, 4 rays per pixel) of the workshop
    environment (:func:`bumperlab.world.build_scene`) with the Paper IV rig
    at 5 m (:func:`bumperlab.rig.catalogue.build_rig`). Target (issue 13,
    campaigns): at most 700 ms per frame set on one thread, as
    :func:`run_bench` times it (``frame_cpu_ms``: a busy machine inflates
    the wall time, not the CPU time).

    Parameters
    ----------
    repeats : int
        Timed frames (after one warm-up frame).

    Returns
    -------
    dict
        ``frame_ms`` (median wall time of the frames), ``frame_cpu_ms``
        (median CPU time, all threads: on a busy machine the wall time
        inflates, this does not), ``split_ms`` (median per stage:
        rays, cast, shade, sensor = vignetting + exposure + noise + encoding),
        ``resolution``, ``rays_per_pixel``, ``cameras``, ``repeats``, ``scene``.
    """
    from bumperlab.rig.catalogue import build_rig
    from bumperlab.scenario import Environment, TrinocularConfig
    from bumperlab.sensors.trinocular import TrinocularCamera
    from bumperlab.world import build_scene

    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    scene = build_scene(Environment(), build_rig("paper4", distance_m=RENDER_DISTANCE_M))
    sensor = TrinocularCamera(name="trino", config=TrinocularConfig(kind="trinocular"))
    sensor.capture(scene, np.random.default_rng(0))  # warm-up (page faults, caches)
    totals, cpu, splits = [], [], []
    for i in range(repeats):
        timings: dict = {}
        t0, c0 = time.perf_counter(), time.process_time()
        sensor.capture(scene, np.random.default_rng(i + 1), timings=timings)
        totals.append(1e3 * (time.perf_counter() - t0))
        cpu.append(1e3 * (time.process_time() - c0))
        splits.append(timings)
    return {
        "frame_ms": float(np.median(totals)),
        "frame_cpu_ms": float(np.median(cpu)),
        "split_ms": {k: float(np.median([s[k] for s in splits])) for k in splits[0]},
        "resolution": [sensor.camera.width, sensor.camera.height],
        "rays_per_pixel": sensor.config.rays_per_pixel,
        "cameras": len(sensor.camera_names),
        "repeats": repeats,
        "scene": f"{WORKSHOP}, paper4 rig at {RENDER_DISTANCE_M:g} m",
    }


# -- one frame of each depth sensor -------------------------------------------------

#: Rig distance of the depth sensors' scene, metres (within the Kinect's 4 m).
DEPTH_DISTANCE_M = 3.0


def bench_depth(repeats: int = 3) -> dict:
    """Time ``Kinect.capture`` and ``TofCamera.capture`` at their defaults.

    The workshop environment (:func:`bumperlab.world.build_scene`) with the
    Paper IV rig at 3 m (:func:`bumperlab.rig.catalogue.build_rig`). Target:
    under 2000 ms per frame for each sensor on a 2-core machine.

    Parameters
    ----------
    repeats : int
        Timed frames per sensor (after one warm-up frame, which also compiles
        the numba kernels on a cold cache).

    Returns
    -------
    dict
        ``kinect_frame_ms`` and ``tof_frame_ms`` (medians), ``kinect_valid``
        and ``tof_valid`` (share of pixels with a depth in the last frame),
        ``resolution`` per sensor, ``repeats``, ``scene``.
    """
    from bumperlab.rig.catalogue import build_rig
    from bumperlab.scenario import Environment, KinectConfig, TofConfig
    from bumperlab.sensors.kinect import Kinect
    from bumperlab.sensors.tof import TofCamera
    from bumperlab.world import build_scene

    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    scene = build_scene(Environment(), build_rig("paper4", distance_m=DEPTH_DISTANCE_M))
    sensors = {"kinect": Kinect(name="kinect", config=KinectConfig(kind="kinect")),
               "tof": TofCamera(name="tof", config=TofConfig(kind="tof"))}
    out: dict = {}
    for key, sensor in sensors.items():
        sensor.capture(scene, np.random.default_rng(0))  # warm-up
        times = []
        for i in range(repeats):
            t0 = time.perf_counter()
            cap = sensor.capture(scene, np.random.default_rng(i + 1))
            times.append(1e3 * (time.perf_counter() - t0))
        out[f"{key}_frame_ms"] = float(np.median(times))
        out[f"{key}_valid"] = float(np.isfinite(cap.depth).mean())
        out[f"{key}_resolution"] = [sensor.camera.width, sensor.camera.height]
    out["repeats"] = repeats
    out["scene"] = f"{WORKSHOP}, paper4 rig at {DEPTH_DISTANCE_M:g} m"
    return out


# -- the temporal bumper stage -------------------------------------------------------

#: Points of the temporal stage's typical clouds (the issue's 5 000-30 000).
TEMPORAL_POINTS = (5000, 30000)
TEMPORAL_SCENE = ("synthetic obstacle cloud in image order (a wall 10 m ahead, racks both "
                  "sides, a bar 3 m ahead), truck at 1 m/s, 15 Hz")


def temporal_cloud(n: int, seed: int = 0) -> np.ndarray:
    """(n, 3) obstacle points, vehicle frame, z above the floor, in image order.

    Half on a wall 10 m ahead, 40 % on rack faces 1.5 m to both sides, 10 %
    on a bar 3 m ahead; sorted by height, then bearing, as a camera's rows
    hand them over (the grid's memory access follows that order).
    """
    rng = np.random.default_rng(seed)
    n_wall, n_rack = n // 2, (2 * n) // 5
    wall = np.column_stack([10.0 + rng.normal(0, 0.05, n_wall), rng.uniform(-4, 4, n_wall),
                            rng.uniform(0.1, 2.5, n_wall)])
    side = np.where(rng.random(n_rack) < 0.5, -1.5, 1.5)
    rack = np.column_stack([rng.uniform(1.0, 10.0, n_rack), side + rng.normal(0, 0.02, n_rack),
                            rng.uniform(0.1, 2.5, n_rack)])
    n_bar = n - n_wall - n_rack
    bar = np.column_stack([3.0 + rng.normal(0, 0.01, n_bar), rng.uniform(-0.03, 0.03, n_bar),
                           rng.uniform(0.1, 1.5, n_bar)])
    pts = np.vstack([wall, rack, bar])
    order = np.lexsort((np.arctan2(pts[:, 1], pts[:, 0]), np.round(pts[:, 2], 2)))
    return pts[order]


def bench_temporal(repeats: int = 60) -> dict:
    """CPU time of the temporal stage per frame (:mod:`bumperlab.bumper.temporal`).

    A drive at 1 m/s and 15 Hz past :func:`temporal_cloud` (the cloud moves
    toward the truck as the truck drives), default settings, free space over
    the detection volume; ``repeats`` frames after ``repeats`` warm-up
    frames (JIT, a filled grid). Target: at most 2 ms per frame (the
    processing budget S counts, ``TemporalSettings.processing_s``).

    Returns
    -------
    dict
        ``temporal_update_ms`` (median CPU ms of ``TemporalFilter.update``
        on 30 000 points), ``temporal_update_5k_ms`` (on 5 000),
        ``temporal_decision_ms`` (update and :func:`decide` on the confirmed
        points, 30 000), ``temporal_budget_ms``, ``repeats``, ``scene``.
    """
    from bumperlab.bumper.decision import decide
    from bumperlab.bumper.temporal import TemporalFilter, TemporalSettings
    from bumperlab.bumper.volume import DetectionVolume
    from bumperlab.geometry import PointCloud

    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats}")
    volume = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=4.0)
    origin = np.array([0.0, 0.0, 0.9])
    out: dict = {}
    for n in TEMPORAL_POINTS:
        cloud = temporal_cloud(n)
        f = TemporalFilter(TemporalSettings())
        update_ms, decision_ms = [], []
        for k in range(2 * repeats):
            x = k / 15.0                      # 1 m/s: the scene comes 6.7 cm closer a frame
            pts = cloud - [x, 0.0, 0.0]
            c0 = time.process_time()
            conf = f.update(pts, (x, 0.0, 0.0), k / 15.0, volume=volume, origin=origin,
                            range_m=12.0)
            c1 = time.process_time()
            decide(PointCloud(conf.points, origin), volume)
            c2 = time.process_time()
            if k >= repeats:
                update_ms.append(1e3 * (c1 - c0))
                decision_ms.append(1e3 * (c2 - c0))
        full = n == max(TEMPORAL_POINTS)
        key = "temporal_update_ms" if full else f"temporal_update_{n // 1000}k_ms"
        out[key] = round(float(np.median(update_ms)), 4)
        if full:
            out["temporal_decision_ms"] = round(float(np.median(decision_ms)), 4)
    out["temporal_budget_ms"] = 1e3 * TemporalSettings().processing_s
    out["repeats"] = repeats
    out["scene"] = TEMPORAL_SCENE
    return out


# -- the command --------------------------------------------------------------------

#: The figures of each benchmark that :func:`run_bench` names a scene for.
FIGURES = {
    "trinocular": ("trinocular_frame_ms", "opencv_bm_pair_ms", "ratio", "frame_stages_ms",
                   "calibration_check_ms"),
    "render": ("frame_ms", "frame_cpu_ms", "split_ms"),
    "depth": ("kinect_frame_ms", "kinect_valid", "tof_frame_ms", "tof_valid"),
    "temporal": ("temporal_update_ms", "temporal_update_5k_ms", "temporal_decision_ms"),
}


def merge_benchmarks(parts: dict) -> dict:
    """One flat JSON of several benchmarks' results, each figure's scene kept.

    Parameters
    ----------
    parts : dict
        Benchmark name (a key of :data:`FIGURES`) → its result, each with a
        ``scene`` and a ``repeats``.

    Returns
    -------
    dict
        Every result's keys but ``scene`` and ``repeats``, flat (CONTRACT's
        keys at the top level; a key an earlier part gave with another value
        is prefixed with the part's name, ``render_resolution``), then ``scenes`` and ``repeats``: figure →
        the scene it was measured on / the timed runs of its median, and
        ``scene``: the same in one line (``"trinocular_frame_ms,
        opencv_bm_pair_ms, ...: <scene>; frame_ms, ...: <scene>"``).
    """
    out: dict = {}
    scenes: dict = {}
    repeats: dict = {}
    for name, res in parts.items():
        for k, v in res.items():
            if k in ("scene", "repeats"):
                continue
            if k in out and out[k] != v:
                k = f"{name}_{k}"  # e.g. another resolution: the first part's is CONTRACT's
            out.setdefault(k, v)
        for key in FIGURES[name]:
            if key in res:
                scenes[key] = res["scene"]
                repeats[key] = res["repeats"]
    out["scenes"] = scenes
    out["repeats"] = repeats
    by_scene: dict = {}
    for key, scene in scenes.items():
        by_scene.setdefault(scene, []).append(key)
    out["scene"] = "; ".join(f"{', '.join(keys)}: {scene}" for scene, keys in by_scene.items())
    return out


def run_bench(*, repeats: int = 25) -> dict:
    """One trinocular frame against cv2.StereoBM, plus rendering and depth sensors.

    ``repeats`` frames, each followed by one StereoBM pair, give the medians
    (25: under a second in all, and a median a short slow spell of a shared
    machine moves less than it moves one of 5); rendering and each depth
    sensor are timed over 3 frames.

    Parameters
    ----------
    repeats : int
        Timed trinocular frames.

    Returns
    -------
    dict
        CONTRACT's keys (``trinocular_frame_ms``, ``opencv_bm_pair_ms``,
        ``ratio``, ``resolution``, ``num_disparities``, ``threads``), the
        render / sensor timings, and per figure its scene and repeats
        (:func:`merge_benchmarks`).
    """
    from bumperlab.bumper.frame import bumper_decision
    from bumperlab.scenario import Vehicle
    from bumperlab.world.scene import set_ray_threads

    set_ray_threads(1)  # CONTRACT: same thread count for every figure
    vehicle = Vehicle()
    rng = np.random.default_rng(0)

    def floor_and_decision(result):
        # the rest of one frame: floor removal, detection volume, decision
        bumper_decision(result.points, vehicle, detector_latency_s=0.05, frame_rate_hz=15.0,
                        rng=rng)

    return merge_benchmarks({
        "trinocular": bench_trinocular(repeats=repeats, post=floor_and_decision),
        "render": bench_render(repeats=3),
        "depth": bench_depth(repeats=3),
        "temporal": bench_temporal(repeats=60),
    })
