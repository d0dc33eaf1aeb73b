"""Middlebury 2014 folders: PFM and calib.txt read and written, stereo-eval on a folder."""

import json
import subprocess
import sys

import numpy as np
import pytest

from bumperlab.errors import InputError
from bumperlab.io.middlebury import (MiddleburyPair, pfm_bytes, read_calib, read_middlebury,
                                     read_pfm, write_middlebury)


def test_pfm_round_trip_keeps_rows_infinity_and_reads_big_endian(tmp_path):
    a = np.arange(12, dtype=np.float32).reshape(3, 4)
    a[0, 1] = np.inf
    (tmp_path / "a.pfm").write_bytes(pfm_bytes(a))
    assert np.array_equal(read_pfm(tmp_path / "a.pfm"), a)
    big = b"Pf\n4 3\n1.0\n" + np.ascontiguousarray(a[::-1]).astype(">f4").tobytes()
    (tmp_path / "b.pfm").write_bytes(big)
    assert np.array_equal(read_pfm(tmp_path / "b.pfm"), a)


@pytest.mark.parametrize("data, message", [
    (b"P6\n4 3\n255\n", "not a PFM file"),
    (b"PF\n4 3\n-1.0\n" + bytes(144), "colour PFM"),
    (b"Pf\n4 3\n-1.0\n" + bytes(40), "truncated: 40 data bytes"),
    (b"Pf\n0 3\n-1.0\n", "implausible PFM header"),
])
def test_a_broken_pfm_is_one_line_naming_the_file(tmp_path, data, message):
    (tmp_path / "d.pfm").write_bytes(data)
    with pytest.raises(InputError, match=message) as err:
        read_pfm(tmp_path / "d.pfm")
    assert str(tmp_path / "d.pfm") in str(err.value) and "\n" not in str(err.value)


def test_calib_txt_is_parsed_and_checked(tmp_path):
    p = tmp_path / "calib.txt"
    p.write_text("cam0=[1000 0 300; 0 1000 200; 0 0 1]\ncam1=[1000 0 310; 0 1000 200; 0 0 1]\n"
                 "doffs=10\nbaseline=120.5\nwidth=640\nheight=480\nndisp=90\n")
    c = read_calib(p)
    assert c["cam0"][0, 0] == 1000 and c["cam1"][0, 2] == 310 and c["baseline"] == 120.5
    assert c["ndisp"] == 90 and c["doffs"] == 10
    p.write_text("cam0=[1000 0 300; 0 1000 200; 0 0 1]\nbaseline=abc\n")
    with pytest.raises(InputError, match="calib.txt:2: baseline: not a number"):
        read_calib(p)
    p.write_text("baseline=120\n")
    with pytest.raises(InputError, match="no 'cam0=' line"):
        read_calib(p)
    cam = "cam0=[1000 0 300; 0 1000 200; 0 0 1]\n"
    for text, why in ((cam + "baseline=120\nndisp=nan\n", "calib.txt:3: ndisp: not a finite"),
                      (cam + "baseline=120\nndisp=1e9\n", "ndisp must lie in"),
                      (cam + "baseline=0\n", "must be > 0"),
                      (cam + "baseline=120\ndoffs=inf\n", "doffs: not a finite")):
        p.write_text(text)
        with pytest.raises(InputError, match=why):
            read_calib(p)


def test_a_folder_round_trip_and_its_errors(tmp_path):
    rng = np.random.default_rng(0)
    left = rng.integers(0, 255, (30, 40), dtype=np.uint8)
    truth = np.full((30, 40), 5.5, np.float32)
    truth[:5] = np.nan
    pair = MiddleburyPair(left, np.roll(left, -5, axis=1), truth, focal_px=700.0,
                          baseline_m=0.16, doffs=3.0, ndisp=32)
    folder = write_middlebury(tmp_path / "pair", pair)
    back = read_middlebury(folder)
    assert np.array_equal(back.left, pair.left) and np.array_equal(back.right, pair.right)
    assert np.array_equal(np.isnan(back.truth), np.isnan(truth))
    assert np.nanmax(np.abs(back.truth - truth)) == 0
    assert (back.focal_px, back.baseline_m, back.doffs, back.ndisp) == (700.0, 0.16, 3.0, 32)
    (folder / "im1.png").unlink()
    with pytest.raises(InputError, match="missing im1.png"):
        read_middlebury(folder)
    with pytest.raises(InputError, match="not a folder"):
        read_middlebury(tmp_path / "nowhere")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "bumperlab.cli", *map(str, args)],
                          capture_output=True, text=True)


def test_stereo_eval_on_a_folder_made_from_motorcycle_gives_motorcycle_s_scores(tmp_path):
    folder = tmp_path / "motorcycle"
    a = _cli("stereo-eval", "--dataset", "motorcycle", "--write-folder", folder,
             "--methods", "opencv-bm,sparse-edge", "--json")
    assert a.returncode == 0, a.stderr
    b = _cli("stereo-eval", "--dataset", folder, "--methods", "opencv-bm,sparse-edge", "--json")
    assert b.returncode == 0, b.stderr
    ra, rb = json.loads(a.stdout), json.loads(b.stdout)
    assert rb["dataset"] == str(folder)
    assert (rb["min_disparity"], rb["num_disparities"]) == (ra["min_disparity"], ra["num_disparities"])
    for m in ("opencv-bm", "sparse-edge"):
        assert rb["methods"][m]["bad2"] == ra["methods"][m]["bad2"]
        assert rb["methods"][m]["density"] == ra["methods"][m]["density"]
    # the Motorcycle check: sparse-edge's bad2 below StereoBM's
    assert rb["methods"]["sparse-edge"]["bad2"] < rb["methods"]["opencv-bm"]["bad2"]
    bad = _cli("stereo-eval", "--dataset", tmp_path / "nowhere")
    assert bad.returncode == 2 and "not a folder" in bad.stderr and len(bad.stderr.splitlines()) == 1
