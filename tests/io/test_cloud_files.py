"""A user's cloud files: PCD (pypcd4) in all three encodings, PLY, .npy; bad files refused."""

import os

import numpy as np
import pytest
from pypcd4 import Encoding
from pypcd4 import PointCloud as Pcd

from bumperlab.errors import InputError
from bumperlab.io.pointcloud import (finite_points, read_cloud, read_npy_points,
                                     read_pcd_points, write_ply)

XYZI = np.array([[1.0, 2.0, 3.0, 0.5], [np.nan, np.nan, np.nan, 1.0], [4.0, -5.0, 6.25, 2.0],
                 [np.inf, 0.0, 0.0, 3.0]], np.float32)


@pytest.mark.parametrize("encoding", [Encoding.ASCII, Encoding.BINARY,
                                      Encoding.BINARY_COMPRESSED])
def test_pcd_every_encoding_nan_points_dropped(tmp_path, encoding):
    p = tmp_path / "c.pcd"
    Pcd.from_xyzi_points(XYZI).save(p, encoding=encoding)
    assert f"DATA {encoding.value}".encode() in p.read_bytes()
    raw = read_pcd_points(p)
    assert raw.shape == (4, 3) and np.isnan(raw[1]).all()
    assert read_cloud(p).tolist() == [[1, 2, 3], [4, -5, 6.25]]


def test_pcd_field_order_and_types_do_not_matter(tmp_path):
    p = tmp_path / "o.pcd"
    p.write_text("# .PCD v0.7\nVERSION 0.7\nFIELDS intensity z y x\nSIZE 4 8 4 2\nTYPE F F F I\n"
                 "COUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n"
                 "DATA ascii\n9 3.5 2 1\n8 -1 0 7\n")
    assert read_cloud(p).tolist() == [[1, 2, 3.5], [7, 0, -1]]


@pytest.mark.parametrize("header,why", [
    ("VERSION 0.7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
     "POINTS 1\nDATA ascii\n", "broken header or data"),
    ("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH one\nHEIGHT 1\n"
     "POINTS 1\nDATA ascii\n", "invalid literal for int()"),
    ("garbage\n", "header lacks or garbles COUNT, FIELDS, POINTS, SIZE, TYPE, WIDTH"),
])
def test_pcd_broken_header_one_line(tmp_path, header, why):
    p = tmp_path / "b.pcd"
    p.write_text(header + "1 2 3\n")
    with pytest.raises(InputError) as exc:
        read_cloud(p)
    msg = str(exc.value)
    assert msg.startswith(f"{p}: not a readable PCD file: broken header or data (")
    assert why in msg and "\n" not in msg


def test_pcd_truncated_no_xyz_nan_only_empty(tmp_path):
    for enc in (Encoding.BINARY, Encoding.ASCII, Encoding.BINARY_COMPRESSED):
        p = tmp_path / f"t_{enc.value}.pcd"
        Pcd.from_xyzi_points(np.ones((10, 4), np.float32)).save(p, encoding=enc)
        data = p.read_bytes()
        # a whole record (16 bytes, or the last ASCII line) or a part of one missing
        p.write_bytes(data[:data.rindex(b"\n", 0, len(data) - 1) + 1] if enc is Encoding.ASCII
                      else data[:-16])
        expected = ("not a readable PCD file: broken header or data (" if enc is
                    Encoding.BINARY_COMPRESSED else "truncated PCD: 9 of 10 points present")
        with pytest.raises(InputError) as exc:
            read_cloud(p)
        assert str(exc.value).startswith(f"{p}: {expected}")
    p = tmp_path / "f.pcd"
    p.write_text("VERSION 0.7\nFIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
                 "HEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n")
    with pytest.raises(InputError, match=r"f.pcd: PCD has no x, y, z fields \(fields: a b c\)$"):
        read_cloud(p)
    p = tmp_path / "n.pcd"
    Pcd.from_xyz_points(np.full((5, 3), np.nan, np.float32)).save(p)
    with pytest.raises(InputError, match=r"n.pcd: none of the 5 points is finite"):
        read_cloud(p)
    p = tmp_path / "e.pcd"
    Pcd.from_xyz_points(np.zeros((0, 3), np.float32)).save(p)
    with pytest.raises(InputError, match=r"e.pcd: no points$"):
        read_cloud(p)


def test_npy_plain_organized_and_structured(tmp_path):
    pts = np.arange(12, dtype=np.float32).reshape(2, 2, 3)
    pts[1, 0] = np.nan
    np.save(tmp_path / "o.npy", pts)
    assert read_cloud(tmp_path / "o.npy").tolist() == [[0, 1, 2], [3, 4, 5], [9, 10, 11]]
    rec = np.zeros(2, [("x", "f4"), ("y", "f8"), ("intensity", "u1"), ("z", "i2")])
    rec["x"], rec["y"], rec["z"] = [1, 2], [3, 4], [5, 6]
    np.save(tmp_path / "s.npy", rec)
    assert read_npy_points(tmp_path / "s.npy").tolist() == [[1, 3, 5], [2, 4, 6]]
    np.save(tmp_path / "w.npy", np.ones((4, 2)))
    with pytest.raises(InputError, match=r"w.npy: a float64 array of shape \(4, 2\); expected"):
        read_cloud(tmp_path / "w.npy")
    np.save(tmp_path / "p.npy", np.array([{"x": 1}], dtype=object))
    with pytest.raises(InputError, match=r"p.npy: not a readable .npy file \(.*pickle"):
        read_cloud(tmp_path / "p.npy")
    (tmp_path / "t.npy").write_bytes((tmp_path / "o.npy").read_bytes()[:-5])
    with pytest.raises(InputError, match=r"t.npy: not a readable .npy file"):
        read_cloud(tmp_path / "t.npy")


def test_ply_through_read_cloud_and_unknown_suffix(tmp_path):
    write_ply(tmp_path / "a.PLY", np.array([[1.0, 2.0, 3.0]]))
    assert read_cloud(tmp_path / "a.PLY").tolist() == [[1, 2, 3]]
    (tmp_path / "a.xyz").write_text("1 2 3\n")
    with pytest.raises(InputError, match=r"a.xyz: unknown point-cloud format '.xyz'; "
                                         r"expected one of .pcd, .ply, .npy$"):
        read_cloud(tmp_path / "a.xyz")


def test_finite_points_keeps_order_and_counts():
    pts = np.array([[0, 0, 0], [np.nan, 0, 0], [1, 1, np.inf], [2, 2, 2]])
    assert finite_points(pts, "s").tolist() == [[0, 0, 0], [2, 2, 2]]
    with pytest.raises(InputError, match=r"^s: none of the 2 points is finite"):
        finite_points(pts[1:3], "s")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="FIFOs are POSIX")
def test_a_fifo_or_a_device_is_refused_at_once_not_read(tmp_path):
    # found by a review: `decide f.ply` on a FIFO hung, on /dev/zero ran out of memory
    from bumperlab.io.bags import bag_info
    from bumperlab.io.pointcloud import read_cloud

    os.mkfifo(tmp_path / "f.ply")
    os.mkfifo(tmp_path / "f.bag")
    (tmp_path / "z.npy").symlink_to("/dev/zero")
    for name, kind in (("f.ply", "a FIFO"), ("z.npy", "a device")):
        with pytest.raises(InputError, match=f"{name}: cannot read the file \\({kind}, not a "
                                             "regular file\\); expected a point-cloud file"):
            read_cloud(tmp_path / name)
    with pytest.raises(InputError, match="f.bag: cannot read the file \\(a FIFO"):
        bag_info(tmp_path / "f.bag")
