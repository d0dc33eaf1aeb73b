"""``run_bench``: which benchmarks it runs, with what, and how it merges them."""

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
    }

    def fake(name):
        def run(repeats, **kwargs):
            calls.append((name, repeats, sorted(kwargs)))
            if name == "trinocular":
                assert callable(kwargs["post"])
            return dict(results[name])
        return run

    monkeypatch.setattr(scene_module, "set_ray_threads", lambda n: calls.append(("threads", n)))
    for name in ("trinocular", "render", "depth"):
        monkeypatch.setattr(bench, f"bench_{name}", fake(name))
    out = bench.run_bench(repeats=7)
    assert calls == [("threads", 1), ("trinocular", 7, ["post"]), ("render", 3, []),
                     ("depth", 3, [])]
    assert out == bench.merge_benchmarks(results)
    assert (out["trinocular_frame_ms"], out["ratio"], out["tof_frame_ms"]) == (12.5, 2.5, 80.0)
    assert out["repeats"] == {"trinocular_frame_ms": 7, "opencv_bm_pair_ms": 7, "ratio": 7,
                              "frame_ms": 3, "kinect_frame_ms": 3, "tof_frame_ms": 3}
    assert "render_resolution" not in out   # the same resolution is not repeated
