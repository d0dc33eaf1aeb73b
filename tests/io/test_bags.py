"""Bags written by another tool (rosbags' writers): ROS 1, ROS 2 sqlite3 and MCAP, read back."""

import numpy as np
import pytest
from bagmaker import (FORMATS, IMAGE, INFO, PC2, SCAN, TF, cloud_msg, image_msg, info_msg,
                      scan_msg, tf_msg, write_bag)

from bumperlab.errors import InputError
from bumperlab.io import bags

NAN = np.nan


def _little_endian_cloud():
    # x y z intensity ring, 2 padding bytes a point; one NaN point
    dt = np.dtype({"names": ["x", "y", "z", "intensity", "ring"],
                   "formats": ["<f4", "<f4", "<f4", "<f4", "<u2"],
                   "offsets": [0, 4, 8, 12, 16], "itemsize": 20})
    rec = np.zeros(4, dt)
    rec["x"], rec["y"], rec["z"] = [1.5, NAN, 3.0, -0.25], [0.5, 0.0, -1.0, 2.0], [0, 1, 2, 0.75]
    rec["intensity"], rec["ring"] = [10, 20, 30, 40], [1, 2, 3, 65535]
    return rec


def _big_endian_organized_cloud():
    # 2 rows x 3 columns, float64 x y z and a float32 intensity before them,
    # rows padded by 4 bytes; NaNs where the sensor saw nothing
    dt = np.dtype({"names": ["intensity", "x", "y", "z"], "formats": [">f4", ">f8", ">f8", ">f8"],
                   "offsets": [0, 8, 16, 24], "itemsize": 32})
    rec = np.zeros(6, dt)
    rec["x"] = [1.0, NAN, 2.0, 3.0, 4.0, NAN]
    rec["y"] = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    rec["z"] = [-1.0, -2.0, -3.0, -4.0, NAN, -6.0]
    rec["intensity"] = np.arange(6)
    return rec


DEPTH_MM = np.array([[1000, 0, 2500], [65535, 1, 800]], np.uint16)
DEPTH_M = np.array([[1.25, NAN, 0.0], [np.inf, -1.0, 7.5]], np.float32)
RGB = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)


def _messages():
    msgs = [("/cloud", PC2, 1.0 + 0.1 * i, cloud_msg(_little_endian_cloud(), stamp_s=1.0 + 0.1 * i,
                                                     frame="lidar"))
            for i in range(5)]
    return msgs + [
        ("/tf_static", TF, 0.5, tf_msg("base_footprint", "mount", (1.0, 0.0, 0.5), (0, 0, 0, 1))),
        ("/tf_static", TF, 0.5, tf_msg("mount", "lidar", (0.5, 0.0, 0.25),
                                       (0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)))),
        ("/organized", PC2, 1.0, cloud_msg(_big_endian_organized_cloud(), height=2, bigendian=True,
                                           pad_row=4, stamp_s=0.75)),
        ("/depth_mm", IMAGE, 1.0, image_msg(DEPTH_MM, "16UC1", bigendian=True, pad_row=2)),
        ("/depth_m", IMAGE, 1.0, image_msg(DEPTH_M, "32FC1")),
        ("/info", INFO, 1.0, info_msg(3, 2, 100.0, 1.0, 0.5)),
        ("/rgb", IMAGE, 1.0, image_msg(RGB, "rgb8", pad_row=3)),
        ("/bgr", IMAGE, 1.0, image_msg(RGB[..., ::-1], "bgr8")),
        ("/mono8", IMAGE, 1.0, image_msg(RGB[..., 0], "mono8")),
        ("/mono16", IMAGE, 1.0, image_msg(DEPTH_MM, "mono16")),
        ("/scan", SCAN, 1.2, scan_msg([1.0, np.inf, 2.0, 0.01, 9.0, NAN], -0.5, 0.25,
                                      stamp_s=1.15)),
    ]


@pytest.fixture(scope="module", params=FORMATS)
def bag(request, tmp_path_factory):
    return write_bag(tmp_path_factory.mktemp("bags") / "rec", request.param, _messages())


def test_clouds_of_any_layout_and_byte_order_are_read_with_nans_dropped(bag):
    frames = list(bags.read_clouds(bag, "/cloud"))
    assert [round(f.stamp_s, 9) for f in frames] == [1.0, 1.1, 1.2, 1.3, 1.4]
    assert frames[2].received_s == pytest.approx(1.2, abs=1e-9) and frames[0].frame_id == "lidar"
    assert frames[0].value.dtype == np.float64
    assert frames[0].value.tolist() == [[1.5, 0.5, 0], [3.0, -1.0, 2.0], [-0.25, 2.0, 0.75]]
    (org,) = bags.read_clouds(bag, "/organized")
    assert org.stamp_s == 0.75
    # row by row, (0, 1), (1, 1) and (1, 2) dropped
    assert org.value.tolist() == [[1.0, 0.1, -1.0], [2.0, 0.3, -3.0], [3.0, 0.4, -4.0]]


def test_extra_fields_come_in_their_own_type(bag):
    from bumperlab.io.bags import iter_messages
    from bumperlab.io.rosmsg import pointcloud2_fields

    (_, msg), *_ = iter_messages(bag, "/cloud", (PC2,))
    fields = pointcloud2_fields(msg, "test")
    assert fields["ring"].dtype == np.uint16 and fields["ring"].tolist() == [1, 3, 65535]
    assert fields["intensity"].tolist() == [10, 30, 40]
    (_, msg), = iter_messages(bag, "/organized", (PC2,))
    fields = pointcloud2_fields(msg, "test")
    assert fields["intensity"].dtype == np.dtype("float32") and fields["intensity"].tolist() == [0, 2, 3]


def test_depth_images_in_metres_nan_for_no_return(bag):
    (mm,) = bags.read_depth_images(bag, "/depth_mm")
    assert np.array_equal(mm.value, [[1.0, NAN, 2.5], [65.535, 0.001, 0.8]], equal_nan=True)
    (m,) = bags.read_depth_images(bag, "/depth_m")
    assert np.array_equal(m.value, [[1.25, NAN, NAN], [NAN, NAN, 7.5]], equal_nan=True)
    cam = bags.read_camera_info(bag, "/info")
    assert (cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy) == (3, 2, 100, 100, 1, 0.5)
    with pytest.raises(InputError, match=r"/rgb: image encoding 'rgb8' is not a depth image"):
        list(bags.read_depth_images(bag, "/rgb"))


def test_images_in_rgb_order_whatever_the_encoding(bag):
    (rgb,), (bgr,) = bags.read_images(bag, "/rgb"), bags.read_images(bag, "/bgr")
    assert rgb.value.shape == (2, 3, 3) and np.array_equal(rgb.value, RGB)
    assert np.array_equal(bgr.value, RGB)
    (mono,) = bags.read_images(bag, "/mono8")
    assert mono.value.dtype == np.uint8 and np.array_equal(mono.value, RGB[..., 0])
    (mono16,) = bags.read_images(bag, "/mono16")
    assert mono16.value.dtype == np.uint16 and np.array_equal(mono16.value, DEPTH_MM)


def test_laserscan_returns_in_range_only(bag):
    (scan,) = bags.read_scans(bag, "/scan")
    assert scan.stamp_s == 1.15 and scan.frame_id == "laser"
    # beams 0 (-0.5 rad, 1 m) and 2 (0.0 rad, 2 m); inf, 0.01 < range_min, 9 > range_max, NaN out
    assert np.allclose(scan.value, [[np.cos(-0.5), np.sin(-0.5), 0], [2.0, 0.0, 0]], atol=1e-6)


def test_static_transforms_chain(bag):
    tfs = bags.read_transforms(bag)
    assert set(tfs) == {("base_footprint", "mount"), ("mount", "lidar")}
    T = bags.lookup_transform(tfs, "base_footprint", "lidar")
    # lidar turned 90° left, 0.5 m ahead of the mount: its x axis is the vehicle's y
    assert np.allclose(T[:3, 3], [1.5, 0.0, 0.75]) and np.allclose(T[:3, 0], [0, 1, 0])
    assert np.allclose(bags.lookup_transform(tfs, "lidar", "base_footprint") @ T, np.eye(4))
    assert bags.lookup_transform(tfs, "base_footprint", "camera") is None


def test_bag_info_topics_types_counts_rates(bag):
    info = bags.bag_info(bag)
    assert info["format"] == ("ros1" if bag.suffix == ".bag" else "ros2")
    assert set(info) >= {"topics", "messages", "duration_s", "start_s", "end_s"}
    cloud = info["topics"]["/cloud"]
    assert cloud["type"] == "sensor_msgs/msg/PointCloud2" and cloud["count"] == 5
    assert cloud["rate_hz"] == pytest.approx(10.0)
    assert info["topics"]["/tf_static"] == {"type": "tf2_msgs/msg/TFMessage", "count": 2,
                                            "rate_hz": None, "first_s": 0.5, "last_s": 0.5}
    assert info["messages"] == len(_messages()) and info["duration_s"] == pytest.approx(0.9)


def test_unknown_topic_and_wrong_type_name_the_bag(bag):
    with pytest.raises(InputError, match=rf"^{bag}: no topic '/clouds' in the bag \(topics: "
                                         r"/bgr \(Image\), /cloud \(PointCloud2\), "):
        list(bags.read_clouds(bag, "/clouds"))
    with pytest.raises(InputError, match=rf"^{bag}: topic '/scan' is sensor_msgs/msg/LaserScan, "
                                         r"expected sensor_msgs/msg/PointCloud2$"):
        list(bags.read_clouds(bag, "/scan"))


@pytest.mark.parametrize("fmt", FORMATS)
def test_truncated_and_empty_bags_are_one_line_errors(tmp_path, fmt):
    msgs = [m for m in _messages() if m[0] == "/cloud"]
    bag = write_bag(tmp_path / "cut", fmt, msgs)
    data_file = bag if bag.is_file() else next(p for p in bag.iterdir()
                                               if p.suffix in (".mcap", ".db3"))
    data_file.write_bytes(data_file.read_bytes()[:len(data_file.read_bytes()) // 2])
    for call in (bags.bag_info, lambda b: list(bags.read_clouds(b, "/cloud"))):
        with pytest.raises(InputError) as exc:
            call(bag)
        assert str(exc.value).startswith(f"{bag}: not a readable bag (")
        assert "\n" not in str(exc.value)
    empty = write_bag(tmp_path / "empty", fmt, [])
    with pytest.raises(InputError, match=rf"^{empty}: the bag holds no messages$"):
        bags.bag_info(empty)
    with pytest.raises(InputError, match=rf"^{empty}: no topic '/cloud' in the bag \(topics: none\)"):
        list(bags.read_clouds(empty, "/cloud"))


def test_not_a_bag(tmp_path):
    with pytest.raises(InputError, match=r"gone.bag: no such bag"):
        bags.bag_info(tmp_path / "gone.bag")
    (tmp_path / "junk.bag").write_bytes(b"hello")
    with pytest.raises(InputError, match=r"junk.bag: not a readable bag \(File magic is invalid"):
        bags.bag_info(tmp_path / "junk.bag")
    (tmp_path / "folder").mkdir()
    with pytest.raises(InputError, match=r"folder: not a readable bag \(FileNotFoundError: "):
        bags.bag_info(tmp_path / "folder")
    (tmp_path / "cloud.pcd").write_text("x")
    with pytest.raises(InputError, match=r"cloud.pcd: not a bag \(a ROS 1 .bag file"):
        bags.bag_info(tmp_path / "cloud.pcd")


def test_a_lone_mcap_file_is_a_bag(tmp_path):
    bag = write_bag(tmp_path / "m", "mcap", [m for m in _messages() if m[0] == "/cloud"])
    (mcap,) = [p for p in bag.iterdir() if p.suffix == ".mcap"]
    assert len(list(bags.read_clouds(mcap, "/cloud"))) == 5


def _pc2(fields, *, data, step=12, width=1, height=1, row_step=None, bigendian=False):
    from types import SimpleNamespace as NS

    return NS(fields=[NS(name=n, offset=o, datatype=d, count=c) for n, o, d, c in fields],
              is_bigendian=bigendian, point_step=step, width=width, height=height,
              row_step=step * width if row_step is None else row_step,
              data=np.frombuffer(data, np.uint8))


XYZ = [("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1)]


def test_pointcloud2_refuses_what_it_cannot_decode():
    from bumperlab.io.rosmsg import pointcloud2_points

    ok = np.array([1, 2, 3], "<f4").tobytes()
    assert pointcloud2_points(_pc2(XYZ, data=ok), "s").tolist() == [[1, 2, 3]]
    assert pointcloud2_points(_pc2(XYZ, data=np.array([1, 2, 3], ">f4").tobytes(),
                                   bigendian=True), "s").tolist() == [[1, 2, 3]]
    with pytest.raises(InputError, match=r"^s: PointCloud2 field 'z' has unknown datatype 9"):
        pointcloud2_points(_pc2(XYZ[:2] + [("z", 8, 9, 1)], data=ok), "s")
    with pytest.raises(InputError, match=r"^s: PointCloud2 has no x, y, z fields \(fields: x, y\)"):
        pointcloud2_points(_pc2(XYZ[:2], data=ok), "s")
    with pytest.raises(InputError, match=r"^s: PointCloud2 fields do not fit point_step 8"):
        pointcloud2_points(_pc2(XYZ, data=ok, step=8), "s")
    with pytest.raises(InputError, match=r"^s: truncated PointCloud2: 12 bytes, the header says "
                                         r"2 rows of 12"):
        pointcloud2_points(_pc2(XYZ, data=ok, height=2), "s")
    with pytest.raises(InputError, match=r"^s: PointCloud2 row_step/step 6 bytes is shorter"):
        pointcloud2_points(_pc2(XYZ, data=ok, row_step=6), "s")
    # found by a review: an x of two values a point made `replay` exit 1
    with pytest.raises(InputError, match=r"^s: PointCloud2 field\(s\) x hold more than one"):
        pointcloud2_points(_pc2([("x", 0, 7, 2)] + XYZ[1:], data=ok * 2, step=16), "s")


def test_image_and_camera_info_refusals():
    from types import SimpleNamespace as NS

    from bumperlab.io.rosmsg import camera_from_info, image_array, transform_matrix

    img = NS(encoding="yuv422", height=1, width=1, step=2, is_bigendian=0,
             data=np.zeros(2, np.uint8))
    with pytest.raises(InputError, match=r"^s: image encoding 'yuv422' is not read \(one of mono8"):
        image_array(img, "s")
    info = NS(k=[0.0] * 9, width=640, height=480)
    with pytest.raises(InputError, match=r"^s: CameraInfo has no usable K \(fx 0.0"):
        camera_from_info(info, "s")
    q0 = NS(x=0.0, y=0.0, z=0.0, w=0.0)
    with pytest.raises(ValueError, match="is not a quaternion"):
        transform_matrix(NS(x=0, y=0, z=0), q0)
    # a quaternion not of unit length is normalized: 90° about z, 1 m up
    T = transform_matrix(NS(x=0, y=0, z=1), NS(x=0, y=0, z=2.0, w=2.0))
    assert np.allclose(T, [[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]])
