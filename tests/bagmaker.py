"""Bags written with rosbags' own writers, as another tool would write them.

``write_bag(path, fmt, messages)``: ``fmt`` is ``ros1``, ``sqlite3`` or
``mcap``; ``messages`` a list of ``(topic, msgtype, log_time_s, build)``
where ``build(T, header)`` makes the message from the typestore's types ``T``
and a header (ROS 1 headers carry a ``seq``, ROS 2 ones do not).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

FORMATS = ("ros1", "sqlite3", "mcap")
PC2 = "sensor_msgs/msg/PointCloud2"
IMAGE = "sensor_msgs/msg/Image"
INFO = "sensor_msgs/msg/CameraInfo"
SCAN = "sensor_msgs/msg/LaserScan"
TF = "tf2_msgs/msg/TFMessage"


def typestore(fmt: str):
    if fmt != "ros1":
        return get_typestore(Stores.ROS2_HUMBLE)
    ts = get_typestore(Stores.ROS1_NOETIC)
    # noetic's store in rosbags has no tf2_msgs; a ROS 1 bag embeds its definition
    ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms", TF))
    return ts


def header(T, stamp_s: float, frame_id: str):
    sec = int(np.floor(stamp_s))
    stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((stamp_s - sec) * 1e9)))
    fields = T["std_msgs/msg/Header"].__dataclass_fields__
    if "seq" in fields:
        return T["std_msgs/msg/Header"](seq=0, stamp=stamp, frame_id=frame_id)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)


def write_bag(path: Path, fmt: str, messages) -> Path:
    """Write ``messages`` (module notes); returns the bag's path."""
    ts = typestore(fmt)
    T = ts.types
    if fmt == "ros1":
        from rosbags.rosbag1 import Writer

        path = Path(path).with_suffix(".bag")
        writer, ser = Writer(path), ts.serialize_ros1
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.MCAP if fmt == "mcap" else StoragePlugin.SQLITE3
        writer, ser = Writer(path, version=9, storage_plugin=plugin), ts.serialize_cdr
    connections = {}
    with writer:
        for topic, msgtype, t_s, build in messages:
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=ts)
            msg = build(T, lambda stamp_s, frame="sensor": header(T, stamp_s, frame))
            writer.write(connections[topic], int(round(t_s * 1e9)), ser(msg, msgtype))
    return path


def cloud_msg(records: np.ndarray, *, height: int = 1, bigendian: bool = False,
              pad_row: int = 0, stamp_s: float = 1.0, frame: str = "sensor"):
    """A PointCloud2 builder from a numpy record array (its fields and offsets)."""
    codes = {"i1": 1, "u1": 2, "i2": 3, "u2": 4, "i4": 5, "u4": 6, "f4": 7, "f8": 8}
    dt = records.dtype
    width = records.size // height
    rows = records.reshape(height, width).tobytes()
    row = width * dt.itemsize
    data = b"".join(rows[i * row:(i + 1) * row] + b"\xee" * pad_row for i in range(height))

    def build(T, hdr):
        fields = [T["sensor_msgs/msg/PointField"](
            name=n, offset=dt.fields[n][1], datatype=codes[dt.fields[n][0].base.str[1:]],
            count=int(np.prod(dt.fields[n][0].shape) or 1)) for n in dt.names]
        return T[PC2](header=hdr(stamp_s, frame), height=height, width=width, fields=fields,
                      is_bigendian=bigendian, point_step=dt.itemsize, row_step=row + pad_row,
                      data=np.frombuffer(data, np.uint8), is_dense=False)
    return build


def image_msg(pixels: np.ndarray, encoding: str, *, bigendian: bool = False, pad_row: int = 0,
              stamp_s: float = 1.0, frame: str = "camera"):
    """An Image builder from (h, w) or (h, w, 3) pixels in the encoding's order."""
    h, w = pixels.shape[:2]
    arr = pixels.astype(pixels.dtype.newbyteorder(">" if bigendian else "<"))
    raw = arr.reshape(h, -1).view(np.uint8).reshape(h, -1)
    data = np.concatenate([raw, np.full((h, pad_row), 0xEE, np.uint8)], axis=1)

    def build(T, hdr):
        return T[IMAGE](header=hdr(stamp_s, frame), height=h, width=w, encoding=encoding,
                        is_bigendian=int(bigendian), step=raw.shape[1] + pad_row,
                        data=data.reshape(-1))
    return build


def info_msg(width: int, height: int, fx: float, cx: float, cy: float, stamp_s: float = 1.0):
    def build(T, hdr):
        K = np.array([fx, 0, cx, 0, fx, cy, 0, 0, 1], float)
        P = np.array([fx, 0, cx, 0, 0, fx, cy, 0, 0, 0, 1, 0], float)
        Cls = T[INFO]
        keys = Cls.__dataclass_fields__
        upper = "K" in keys
        args = {("D" if upper else "d"): np.zeros(5), ("K" if upper else "k"): K,
                ("R" if upper else "r"): np.eye(3).reshape(-1), ("P" if upper else "p"): P}
        roi = T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0, width=0,
                                                     do_rectify=False)
        return Cls(header=hdr(stamp_s, "camera"), height=height, width=width,
                   distortion_model="plumb_bob", binning_x=0, binning_y=0, roi=roi, **args)
    return build


def scan_msg(ranges, angle_min: float, increment: float, *, range_max: float = 8.0,
             stamp_s: float = 1.0):
    ranges = np.asarray(ranges, np.float32)

    def build(T, hdr):
        return T[SCAN](header=hdr(stamp_s, "laser"), angle_min=angle_min,
                       angle_max=angle_min + increment * (ranges.size - 1),
                       angle_increment=increment, time_increment=0.0, scan_time=0.0,
                       range_min=0.05, range_max=range_max, ranges=ranges,
                       intensities=np.zeros(ranges.size, np.float32))
    return build


def tf_msg(parent: str, child: str, xyz, quat_xyzw, stamp_s: float = 0.0):
    def build(T, hdr):
        tr = T["geometry_msgs/msg/Transform"](
            translation=T["geometry_msgs/msg/Vector3"](x=xyz[0], y=xyz[1], z=xyz[2]),
            rotation=T["geometry_msgs/msg/Quaternion"](x=quat_xyzw[0], y=quat_xyzw[1],
                                                       z=quat_xyzw[2], w=quat_xyzw[3]))
        ts = T["geometry_msgs/msg/TransformStamped"](header=hdr(stamp_s, parent),
                                                     child_frame_id=child, transform=tr)
        return T[TF](transforms=[ts])
    return build
