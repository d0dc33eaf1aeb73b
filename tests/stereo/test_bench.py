import importlib.util
from pathlib import Path

from bumperlab.stereo.synthetic import Layer, planted_capture

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_stereo.py"


def test_bench_reports_the_contract_keys_on_a_given_capture():
    spec = importlib.util.spec_from_file_location("bench_stereo", BENCH)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    cap, _ = planted_capture((96, 128), [Layer(12, seed=1)], focal_px=100.0, noise=1.0)
    called = []
    res = bench.bench_trinocular(repeats=1, capture=cap, post=called.append)
    assert {"trinocular_frame_ms", "opencv_bm_pair_ms", "ratio", "resolution",
            "num_disparities", "threads"} <= set(res)
    assert res["resolution"] == [128, 96] and res["threads"] == 1
    assert res["ratio"] > 0 and len(called) == 2          # warm-up + one timed frame
    assert "post" in res["frame_stages_ms"]
    # the bumper's calibration-health check is timed on the same images
    assert res["calibration_check_ms"] > 0
    assert res["floor_check_ms"] > 0
