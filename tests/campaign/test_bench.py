"""``run_bench``: which benchmarks it runs, with what, and how it merges them."""

import numpy as np

from bumperlab.campaign import bench


def test_run_bench_runs_each_benchmark_once_single_threaded(monkeypatch):
    """The trinocular frame gets ``repeats`` and the bumper's floor removal and
    decision as ``post``; rendering and the depth sensors 3 frames each; ray
    casting is set to one thread first; the result is their merge."""
    import bumperlab.world.scene as scene_module

    calls = []
    results = {
        "trinocular": {"trinocular_frame_ms": 12.5, "opencv_bm_pair_ms": 5.0, "ratio": 2.5,
                       "resolution": [640, 480], "repeats": 7, "scene": "s5"},
        "render": {"frame_ms": 900.0, "resolution": [640, 480], "repeats": 3, "scene": "s5"},
        "depth": {"kinect_frame_ms": 300.0, "tof_frame_ms": 80.0, "repeats": 3, "scene": "s3"},
        "temporal": {"temporal_update_ms": 1.2, "repeats": 60, "scene": "drive"},
    }

    def fake(name):
        def run(repeats, **kwargs):
            calls.append((name, repeats, sorted(kwargs)))
            if name == "trinocular":
                assert callable(kwargs["post"])
            return dict(results[name])
        return run

    monkeypatch.setattr(scene_module, "set_ray_threads", lambda n: calls.append(("threads", n)))
    for name in ("trinocular", "render", "depth", "temporal"):
        monkeypatch.setattr(bench, f"bench_{name}", fake(name))
    out = bench.run_bench(repeats=7)
    assert calls == [("threads", 1), ("trinocular", 7, ["post"]), ("render", 3, []),
                     ("depth", 3, []), ("temporal", 60, [])]
    assert out == bench.merge_benchmarks(results)
    assert (out["trinocular_frame_ms"], out["ratio"], out["tof_frame_ms"]) == (12.5, 2.5, 80.0)
    assert out["repeats"] == {"trinocular_frame_ms": 7, "opencv_bm_pair_ms": 7, "ratio": 7,
                              "frame_ms": 3, "kinect_frame_ms": 3, "tof_frame_ms": 3,
                              "temporal_update_ms": 60}
    assert "render_resolution" not in out   # the same resolution is not repeated


def test_bench_temporal_times_the_stage_on_both_typical_clouds():
    """Real (small) run: CPU ms per update on 5 000 and 30 000 points, and
    the decision on the confirmed points; the cloud is in image order."""
    out = bench.bench_temporal(repeats=2)
    assert set(out) >= {"temporal_update_ms", "temporal_update_5k_ms", "temporal_decision_ms",
                        "temporal_budget_ms", "repeats", "scene"}
    assert out["temporal_decision_ms"] >= out["temporal_update_ms"] > 0
    assert out["temporal_budget_ms"] == 2.0
    cloud = bench.temporal_cloud(1000)
    assert cloud.shape == (1000, 3) and np.all(np.diff(np.round(cloud[:, 2], 2)) >= 0)
