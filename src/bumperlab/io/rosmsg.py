"""ROS messages → numpy: PointCloud2, Image, CameraInfo, LaserScan, transforms.

Each function takes a message as ``rosbags`` deserializes it (ROS 1 and
ROS 2 alike) and a ``source`` (the bag and topic) named in every message of
an :class:`InputError`. No Python loop over points or pixels: a cloud's
bytes are viewed through one numpy record type built from its fields.
"""

from __future__ import annotations

import numpy as np

from bumperlab.errors import InputError
from bumperlab.geometry import PinholeCamera

#: PointField datatype codes (sensor_msgs/PointField) → numpy type codes.
POINTFIELD_TYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}

#: Image encodings read (sensor_msgs/image_encodings) → (numpy type, channels).
IMAGE_ENCODINGS = {"mono8": ("u1", 1), "8UC1": ("u1", 1), "mono16": ("u2", 1),
                   "16UC1": ("u2", 1), "32FC1": ("f4", 1), "rgb8": ("u1", 3),
                   "bgr8": ("u1", 3)}


def stamp_s(header) -> float:
    """A header's stamp in seconds (ROS 1 and ROS 2 ``Time`` both have sec, nanosec)."""
    return int(header.stamp.sec) + int(header.stamp.nanosec) / 1e9


def _rows(data, height: int, row_step: int, used: int, source: str, what: str) -> np.ndarray:
    """(height, used) uint8 view of a message's rows (row padding cut)."""
    buf = np.asarray(data, dtype=np.uint8).reshape(-1)
    if used > row_step:
        raise InputError(f"{source}: {what} row_step/step {row_step} bytes is shorter than a "
                         f"row of {used} bytes")
    if buf.size < height * row_step:
        raise InputError(f"{source}: truncated {what}: {buf.size} bytes, the header says "
                         f"{height} rows of {row_step}")
    return buf[:height * row_step].reshape(height, row_step)[:, :used]


def pointcloud2_fields(msg, source: str) -> dict[str, np.ndarray]:
    """Every field of a PointCloud2, rows with a non-finite x, y or z dropped.

    Parameters
    ----------
    msg : sensor_msgs/PointCloud2
        Any field layout, either byte order, organized (height > 1) or not.
    source : str
        Named in messages (e.g. ``"drive.bag /cloud"``).

    Returns
    -------
    dict of str to numpy.ndarray
        Field name → (n,) values (``(n, count)`` for a field with count > 1)
        in native byte order and the field's own type; x, y, z in the
        cloud's frame (``msg.header.frame_id``), metres. An organized cloud
        is read row by row.

    Raises
    ------
    InputError
        No x, y, z; an unknown datatype; a field beyond ``point_step``; data
        shorter than ``height * row_step``.
    """
    order = ">" if msg.is_bigendian else "<"
    names, formats, offsets = [], [], []
    for f in msg.fields:
        code = POINTFIELD_TYPES.get(int(f.datatype))
        if code is None:
            raise InputError(f"{source}: PointCloud2 field '{f.name}' has unknown datatype "
                             f"{f.datatype} (1..8)")
        count = max(int(f.count), 1)
        names.append(f.name)
        formats.append((order + code, (count,)) if count > 1 else order + code)
        offsets.append(int(f.offset))
    if not {"x", "y", "z"} <= set(names):
        raise InputError(f"{source}: PointCloud2 has no x, y, z fields (fields: "
                         f"{', '.join(names) or 'none'})")
    several = [f.name for f in msg.fields if f.name in "xyz" and int(f.count) > 1]
    if several:
        raise InputError(f"{source}: PointCloud2 field(s) {', '.join(several)} hold more than "
                         "one value a point; x, y and z must be one value each")
    step = int(msg.point_step)
    try:
        dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets,
                          "itemsize": step})
    except ValueError as exc:
        raise InputError(f"{source}: PointCloud2 fields do not fit point_step {step} "
                         f"({exc})") from None
    height, width = int(msg.height), int(msg.width)
    rows = _rows(msg.data, height, int(msg.row_step), width * step, source, "PointCloud2")
    records = np.ascontiguousarray(rows).view(dtype).reshape(-1)
    xyz = np.stack([records[c].astype(np.float64) for c in "xyz"], axis=1)
    keep = np.isfinite(xyz).all(axis=1)
    return {name: records[name][keep].astype(records.dtype[name].base.newbyteorder("="))
            for name in names}


def pointcloud2_points(msg, source: str) -> np.ndarray:
    """(n, 3) float64 x, y, z of a PointCloud2, non-finite points dropped, metres.

    See :func:`pointcloud2_fields` (parameters and errors).
    """
    fields = pointcloud2_fields(msg, source)
    return np.stack([fields[c].astype(np.float64) for c in "xyz"], axis=1).reshape(-1, 3)


def image_array(msg, source: str) -> np.ndarray:
    """The pixels of a sensor_msgs/Image in native byte order.

    Parameters
    ----------
    msg : sensor_msgs/Image
        Encoding one of :data:`IMAGE_ENCODINGS`; rows may be padded (``step``).
    source : str
        Named in messages.

    Returns
    -------
    numpy.ndarray
        (h, w) uint8 (mono8), uint16 (mono16, 16UC1) or float32 (32FC1), or
        (h, w, 3) uint8 in RGB order (rgb8 and bgr8 alike).

    Raises
    ------
    InputError
        Another encoding, or fewer bytes than ``height * step``.
    """
    enc = IMAGE_ENCODINGS.get(msg.encoding)
    if enc is None:
        raise InputError(f"{source}: image encoding '{msg.encoding}' is not read (one of "
                         f"{', '.join(IMAGE_ENCODINGS)})")
    code, channels = enc
    dtype = np.dtype(code).newbyteorder(">" if msg.is_bigendian else "<")
    h, w = int(msg.height), int(msg.width)
    rows = _rows(msg.data, h, int(msg.step), w * channels * dtype.itemsize, source, "Image")
    img = np.ascontiguousarray(rows).view(dtype).reshape((h, w, channels) if channels > 1
                                                         else (h, w))
    img = img.astype(dtype.newbyteorder("="))
    return img[..., ::-1].copy() if msg.encoding == "bgr8" else img


def depth_image_m(msg, source: str) -> np.ndarray:
    """A depth image in metres: 16UC1 / mono16 in millimetres, 32FC1 in metres.

    Parameters
    ----------
    msg : sensor_msgs/Image
        Depth along the optical axis (z), REP 118.
    source : str
        Named in messages.

    Returns
    -------
    numpy.ndarray
        (h, w) float64 metres; NaN where there is no return (0, or a
        non-finite or negative 32FC1 value).

    Raises
    ------
    InputError
        Not a depth encoding (16UC1, mono16, 32FC1), or as :func:`image_array`.
    """
    if msg.encoding not in ("16UC1", "mono16", "32FC1"):
        raise InputError(f"{source}: image encoding '{msg.encoding}' is not a depth image "
                         "(16UC1 in mm, 32FC1 in m)")
    img = image_array(msg, source).astype(np.float64)
    if msg.encoding != "32FC1":
        img /= 1000.0
    img[~(np.isfinite(img) & (img > 0))] = np.nan
    return img


def camera_from_info(msg, source: str) -> PinholeCamera:
    """The pinhole camera of a sensor_msgs/CameraInfo (its K matrix).

    Parameters
    ----------
    msg : sensor_msgs/CameraInfo
        ROS 1 (``K``) or ROS 2 (``k``) spelling.
    source : str
        Named in messages.

    Returns
    -------
    PinholeCamera
        Width, height, fx, fy, cx, cy in pixels (distortion not applied: a
        depth image is taken as rectified).

    Raises
    ------
    InputError
        A zero or non-finite focal length, or a zero image size.
    """
    k = np.asarray(msg.k if hasattr(msg, "k") else msg.K, dtype=float).reshape(3, 3)
    fx, fy, cx, cy = k[0, 0], k[1, 1], k[0, 2], k[1, 2]
    if not (np.isfinite([fx, fy, cx, cy]).all() and fx > 0 and fy > 0
            and msg.width > 0 and msg.height > 0):
        raise InputError(f"{source}: CameraInfo has no usable K (fx {fx}, fy {fy}) or size "
                         f"{msg.width}x{msg.height}")
    return PinholeCamera(int(msg.width), int(msg.height), float(fx), float(fy), float(cx),
                         float(cy))


def laserscan_points(msg, source: str) -> np.ndarray:
    """The returns of a sensor_msgs/LaserScan as points in its frame.

    Parameters
    ----------
    msg : sensor_msgs/LaserScan
        Beam ``i`` at ``angle_min + i * angle_increment`` radians (REP 103:
        0 = x forward, counter-clockwise).
    source : str
        Named in messages.

    Returns
    -------
    numpy.ndarray
        (n, 3) float64 ``(r cos a, r sin a, 0)``, metres, for the ranges
        that are finite and within ``[range_min, range_max]``.
    """
    ranges = np.asarray(msg.ranges, dtype=np.float64).reshape(-1)
    angles = float(msg.angle_min) + float(msg.angle_increment) * np.arange(ranges.size)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(ranges) & (ranges >= msg.range_min) & (ranges <= msg.range_max)
    r, a = ranges[ok], angles[ok]
    return np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(r)], axis=1)


def transform_matrix(translation, rotation) -> np.ndarray:
    """(4, 4) ``T_parent_child`` of a geometry_msgs/Transform.

    Parameters
    ----------
    translation : geometry_msgs/Vector3
        Metres.
    rotation : geometry_msgs/Quaternion
        Normalized here (a zero quaternion is refused with ValueError).

    Returns
    -------
    numpy.ndarray
        (4, 4) float64 rigid transform.
    """
    q = np.array([rotation.w, rotation.x, rotation.y, rotation.z], dtype=float)
    norm = float(np.linalg.norm(q))
    if not (np.isfinite(norm) and norm > 0):
        raise ValueError(f"transform rotation {q.tolist()} is not a quaternion")
    w, x, y, z = q / norm
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    T[:3, 3] = [translation.x, translation.y, translation.z]
    return T
