import numpy as np
import pytest

from bumperlab.errors import InputError
from bumperlab.geometry import transform_points
from bumperlab.scenario import StereoConfig, TrinocularConfig
from bumperlab.sensors.base import StereoCapture
from bumperlab.registry import STEREO_METHODS
from bumperlab.scenario.sensors import TrinocularConfig as _Trinocular
from bumperlab.stereo.methods import METHODS, match_capture, options_from_config
from bumperlab.stereo.registry import Method

#: The built-in methods (a test may register more for a while).
METHOD_NAMES = ("sparse-edge", "dense", "dense-rowcol", "poi-ssd", "poi-vnc", "poi-ssd-vnc")
from bumperlab.stereo.synthetic import Layer, planted_capture

OPTIONS = dict(min_distance_m=0.5, max_distance_m=5.0)


@pytest.fixture(scope="module")
def box_scene():
    # a textured wall at 2.5 m (d = 8 at f·B = 20) and a textured box at 1 m (d = 20)
    yy, xx = np.mgrid[0:100, 0:140]
    box = (abs(xx - 90) < 25) & (abs(yy - 50) < 25)
    return planted_capture((100, 140), [Layer(8, seed=1), Layer(20, mask=box, seed=2)],
                           focal_px=100.0, baseline_m=0.2, noise=1.0, seed=4)


def test_every_registered_method_loads_and_the_scenario_takes_its_name():
    assert METHODS is STEREO_METHODS and tuple(METHODS)[:6] == METHOD_NAMES
    for name in METHOD_NAMES:
        assert isinstance(METHODS[name], Method)
        assert _Trinocular(kind="trinocular", method=name).method == name


@pytest.mark.parametrize("method", METHOD_NAMES)
@pytest.mark.parametrize("pairs", ["both", "horizontal", "vertical"])
def test_every_method_recovers_the_planted_depths(box_scene, method, pairs):
    cap, views = box_scene
    res = match_capture(cap, method=method, pairs=pairs,
                        options={**OPTIONS, **({"max_points": 200} if "poi" in method else {})})
    assert (res.disparity_lr is None) == (pairs == "vertical")
    assert (res.disparity_ul is None) == (pairs == "horizontal")
    v = np.isfinite(res.disparity) & np.isfinite(views["truth"])
    assert v.sum() >= 20
    assert np.mean(np.abs(res.disparity[v] - views["truth"][v]) <= 1) > 0.9
    # the points are the depths, in the vehicle frame, from the Left camera
    T = cap.images["left"].T_vehicle_camera
    assert len(res.points) == len(res.points_optical) == len(res.pixels)
    np.testing.assert_allclose(res.points.points, transform_points(T, res.points_optical))
    r, c = res.pixels.T
    np.testing.assert_allclose(res.points_optical[:, 2], 1.0 / res.inverse_depth[r, c], rtol=1e-5)
    np.testing.assert_allclose(res.points.origin, T[:3, 3])
    assert res.timing_ms["total"] > 0


def test_options_come_from_the_scenario_entry():
    cfg = TrinocularConfig(kind="trinocular", block_size=7, num_disparities=64,
                           min_distance_m=2.0)
    assert options_from_config(cfg) == {"num_disparities": 64, "block_size": 7,
                                        "min_distance_m": 2.0, "max_distance_m": 10.0}
    assert "block_size" not in options_from_config(StereoConfig(kind="stereo"))


def test_post_hook_is_called_and_timed(box_scene):
    seen = []
    res = match_capture(box_scene[0], options=OPTIONS, post=seen.append)
    assert seen == [res] and "post" in res.timing_ms


def test_misuse_of_the_api_raises_value_and_type_errors_not_input_errors(box_scene):
    # a user's mistakes are caught where the scenario is read (InputError,
    # exit 2); a bad call here is a caller's bug
    cap, _ = box_scene
    for call, error, match in [
            (lambda: match_capture(cap, method="sgbm"), ValueError, "unknown stereo method"),
            (lambda: match_capture(cap, pairs="diagonal"), ValueError, "pairs"),
            (lambda: match_capture(cap, options={"blocksize": 3}), ValueError, "unknown option"),
            (lambda: match_capture(cap.images, pairs="both"), TypeError, "StereoCapture")]:
        with pytest.raises(error, match=match) as exc:
            call()
        assert not isinstance(exc.value, InputError)
    pair = StereoCapture({k: cap.images[k] for k in ("left", "right")}, cap.baseline_lr_m)
    with pytest.raises(ValueError, match="up"):
        match_capture(pair, pairs="both")
    assert match_capture(pair, pairs="horizontal", options=OPTIONS).disparity_ul is None


def test_limit_depth_equals_numpys_mask_and_product():
    from bumperlab.stereo.methods import limit_depth

    rng = np.random.default_rng(4)
    rho = rng.uniform(0.0, 1.2, (7, 9)).astype(np.float32)
    rho[rng.random(rho.shape) < 0.3] = np.nan
    fb = np.float32(101.7)
    for min_rho in (np.float32(0.1), np.float32(0.55), np.float32(-np.inf)):
        want = rho.copy()
        np.putmask(want, want < min_rho, np.float32(np.nan))
        want_d = np.multiply(want, fb, dtype=np.float32)
        got = rho.copy()
        got_d = np.empty_like(got)
        limit_depth(got, min_rho, fb, got_d)
        np.testing.assert_array_equal(got.view(np.uint32), want.view(np.uint32))
        np.testing.assert_array_equal(got_d.view(np.uint32), want_d.view(np.uint32))


@pytest.mark.parametrize("pairs", ["horizontal", "vertical", "both"])
def test_the_scenario_refuses_exactly_the_ranges_no_matcher_can_search(pairs):
    # the scenario's check (read before any work) and the matchers' own
    # (check_range on pair_ranges) agree on every stereo geometry tried
    from bumperlab.errors import ScenarioError
    from bumperlab.scenario import parse_scenario
    from bumperlab.stereo.constraints import check_range
    from bumperlab.stereo.methods import SEARCH_MAX_DISTANCE_M, pair_ranges
    from bumperlab.stereo.synthetic import planted_capture

    refused = accepted = 0
    for focal, lr, ul, zmin in [(500.0, 0.2, None, 1.0), (2000.0, 0.5, None, 1.0),
                                (2000.0, 0.5, None, 1.92), (2000.0, 0.5, None, 1.91),
                                (1000.0, 0.1, 1.0, 1.0), (8000.0, 0.3, 0.05, 4.8),
                                (20000.0, 10.0, None, 100.0 - 1e-6)]:
        entry = {"kind": "trinocular", "pairs": pairs, "focal_px": focal, "baseline_m": lr,
                 "min_distance_m": zmin, "max_distance_m": 100.0}
        if ul is not None:
            entry["vertical_baseline_m"] = ul
        try:
            parse_scenario({"version": 1, "name": "x", "sensors": [entry]})
            ok_scenario = True
        except ScenarioError as exc:
            assert "disparities" in str(exc) and "min_distance_m" in str(exc)
            ok_scenario = False
        cap, _ = planted_capture((32, 32), [Layer(1, seed=1)], focal_px=focal, baseline_m=lr,
                                 vertical_baseline_m=ul)
        ranges = pair_ranges(cap, min_distance_m=zmin, max_distance_m=SEARCH_MAX_DISTANCE_M)
        used = {"horizontal": ranges[:1], "vertical": ranges[1:], "both": ranges}[pairs]
        try:
            for r in used:
                check_range(*r)
            ok_matcher = True
        except ValueError:
            ok_matcher = False
        assert ok_scenario == ok_matcher, (focal, lr, ul, zmin)
        refused += not ok_scenario
        accepted += ok_scenario
    assert refused and accepted


def test_method_options_split_the_post_steps_from_the_methods_own():
    from bumperlab.stereo.methods import method_options

    sparse, dense = METHODS["sparse-edge"], METHODS["dense"]
    opts, fuse_kw, support, fill = method_options(
        sparse, {"block_size": 7, "min_edge_angle": 0.3, "span_fill_m": 0.5, "max_slope": 0.2})
    assert opts == {"block_size": 7, "min_edge_angle": 0.3}       # gated: the angle goes too
    assert fuse_kw == {"min_edge_angle": 0.3} and support == sparse.min_support > 0
    assert fill == {"span_fill_m": 0.5, "max_slope": 0.2}
    opts, fuse_kw, support, fill = method_options(dense, {"min_edge_angle": 0.3})
    assert opts == {} and support == 0 and fill == {"span_fill_m": 0.0}


def test_get_method_refuses_unknown_names_and_entries_that_are_no_method():
    from bumperlab.stereo.middlebury import eval_methods
    from bumperlab.stereo.registry import get_method, register_method

    assert get_method("dense") is METHODS["dense"]
    with pytest.raises(ValueError, match="unknown stereo method 'sgm'; one of sparse-edge"):
        get_method("sgm")
    with pytest.raises(TypeError, match="expected a Method"):
        register_method("not-a-method", 3)
    with STEREO_METHODS.patched("not-a-method", "math:pi"):
        assert "not-a-method" in eval_methods()
        with pytest.raises(TypeError, match="not a Method"):
            get_method("not-a-method")
    assert eval_methods() == (*METHOD_NAMES, "opencv-bm", "opencv-sgbm")
