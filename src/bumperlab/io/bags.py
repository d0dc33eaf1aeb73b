"""ROS bags through ``rosbags`` (no ROS installation): ROS 1 ``.bag``, ROS 2 sqlite3 and MCAP.

Plain functions: :func:`bag_info` (topics, types, counts, rates) and
iterators of :class:`Stamped` frames of one topic (clouds, depth images,
images, scans), plus the bag's static transforms. Whatever ``rosbags`` or a
decoder raises on a truncated, empty or foreign bag, an unknown topic or a
topic of another type becomes one :class:`InputError` line naming the bag.
The messages are decoded by :mod:`bumperlab.io.rosmsg`.
"""

from __future__ import annotations

import os
from collections import deque
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, NamedTuple

import numpy as np

from bumperlab.errors import InputError
from bumperlab.yaml12 import open_regular_file
from bumperlab.io import rosmsg
from bumperlab.text import shorten

POINTCLOUD2 = "sensor_msgs/msg/PointCloud2"
IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
LASERSCAN = "sensor_msgs/msg/LaserScan"
TF = "tf2_msgs/msg/TFMessage"
#: Old ROS 1 bags carry tf as tf/tfMessage (the same ``transforms`` list).
TF_TYPES = (TF, "tf/msg/tfMessage")


class Stamped(NamedTuple):
    """One decoded message of a topic.

    Attributes
    ----------
    stamp_s : float
        The header's stamp (capture time), seconds.
    received_s : float
        When the bag recorded it (its log time), seconds, same clock.
    frame_id : str
        The header's frame.
    value : object
        The decoded data (numpy arrays; see the reading function).
    """

    stamp_s: float
    received_s: float
    frame_id: str
    value: Any


def _why(exc: Exception) -> str:
    """A library's exception in a few words on one line (rosbags' own class
    names add nothing; another's says what failed: a struct.error, ...)."""
    text = " ".join(str(exc).split())
    name = type(exc).__name__
    if not text or not name.startswith("AnyReader"):
        text = f"{name}: {text}" if text else name
    return shorten(text, 200)


def _bag_paths(path: Path) -> list[Path]:
    """What AnyReader opens: a ROS 1 file, or a ROS 2 folder (a lone .mcap/.db3 file too)."""
    if not path.exists():
        raise InputError(f"{path}: no such bag (a ROS 1 .bag file or a ROS 2 bag folder)")
    if path.is_dir():
        return [path]
    if path.suffix in (".bag", ".mcap", ".db3"):
        # a FIFO or a device would block or feed the reader without end
        os.close(open_regular_file(path, what="a bag"))
        return [path]
    raise InputError(f"{path}: not a bag (a ROS 1 .bag file, a ROS 2 bag folder, or its "
                     ".mcap / .db3 file)")


@contextmanager
def open_bag(path: str | Path):
    """An open ``rosbags.highlevel.AnyReader`` of a bag; one-line InputError otherwise.

    Parameters
    ----------
    path : str or Path
        A ROS 1 ``.bag``, a ROS 2 bag folder (sqlite3 or MCAP), or its
        ``.mcap`` / ``.db3`` file.

    Yields
    ------
    rosbags.highlevel.AnyReader
        ROS 2 messages without embedded definitions decode with the
        ``rosbags`` typestore of the latest ROS 2 release.

    Raises
    ------
    InputError
        Missing, not a bag, truncated or unreadable: ``"<path>: not a
        readable bag (<reason>)"``.
    """
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    paths = _bag_paths(path)
    try:
        reader = AnyReader(paths, default_typestore=get_typestore(Stores.LATEST))
        reader.open()
    except Exception as exc:  # rosbags' reader errors, sqlite3 and I/O errors alike
        raise InputError(f"{path}: not a readable bag ({_why(exc)})") from None
    try:
        yield reader
    finally:
        reader.close()


def _topics(reader) -> dict[str, str]:
    """Topic → message type of an open bag."""
    return {c.topic: c.msgtype for c in reader.connections}


def bag_info(path: str | Path) -> dict:
    """``bumperlab bag-info``: the topics of a bag with their types, counts and rates.

    Parameters
    ----------
    path : str or Path
        The bag (see :func:`open_bag`).

    Returns
    -------
    dict
        ``{"bag", "format" ("ros1" | "ros2"), "start_s", "end_s",
        "duration_s", "messages", "topics": {TOPIC: {"type", "count",
        "rate_hz", "first_s", "last_s"}}}``: times are log times, seconds;
        ``rate_hz`` = (count − 1) / (last − first), None for fewer than two
        messages or one instant.

    Raises
    ------
    InputError
        As :func:`open_bag`, a bag whose messages cannot be read to the end
        (truncated), or a bag with no messages.
    """
    path = Path(path)
    with open_bag(path) as reader:
        types = _topics(reader)
        times: dict[str, list[int]] = {t: [] for t in types}
        try:
            for connection, t_ns, _raw in reader.messages():
                times[connection.topic].append(t_ns)
        except Exception as exc:
            raise InputError(f"{path}: not a readable bag ({_why(exc)})") from None
        fmt = "ros2" if reader.is2 else "ros1"
    total = sum(len(v) for v in times.values())
    if total == 0:
        raise InputError(f"{path}: the bag holds no messages")
    topics = {}
    for topic in sorted(types):
        t = np.asarray(times[topic], dtype=np.int64) / 1e9
        span = float(t.max() - t.min()) if t.size else 0.0
        topics[topic] = {"type": types[topic], "count": int(t.size),
                         "rate_hz": (t.size - 1) / span if t.size > 1 and span > 0 else None,
                         "first_s": float(t.min()) if t.size else None,
                         "last_s": float(t.max()) if t.size else None}
    starts = [v["first_s"] for v in topics.values() if v["first_s"] is not None]
    ends = [v["last_s"] for v in topics.values() if v["last_s"] is not None]
    return {"bag": str(path), "format": fmt, "start_s": min(starts), "end_s": max(ends),
            "duration_s": max(ends) - min(starts), "messages": total, "topics": topics}


def iter_messages(path: str | Path, topic: str, msgtypes: tuple[str, ...]) -> Iterator:
    """The messages of one topic, deserialized, in log-time order.

    Parameters
    ----------
    path : str or Path
        The bag.
    topic : str
        E.g. ``"/cloud"``.
    msgtypes : tuple of str
        The accepted types (ROS 2 spelling, ``sensor_msgs/msg/PointCloud2``;
        a ROS 1 bag's types read the same).

    Yields
    ------
    (float, object)
        Log time in seconds and the message.

    Raises
    ------
    InputError
        As :func:`open_bag`; an unknown topic (the bag's topics listed); a
        topic of another type; a message that does not deserialize.
    """
    path = Path(path)
    with open_bag(path) as reader:
        types = _topics(reader)
        if topic not in types:
            have = ", ".join(f"{t} ({types[t].rsplit('/', 1)[-1]})" for t in sorted(types))
            raise InputError(f"{path}: no topic '{shorten(topic)}' in the bag (topics: "
                             f"{have or 'none'})")
        if types[topic] not in msgtypes:
            raise InputError(f"{path}: topic '{topic}' is {types[topic]}, expected "
                             f"{' or '.join(msgtypes)}")
        connections = [c for c in reader.connections if c.topic == topic]
        try:
            for connection, t_ns, raw in reader.messages(connections=connections):
                yield t_ns / 1e9, reader.deserialize(raw, connection.msgtype)
        except InputError:
            raise
        except Exception as exc:
            raise InputError(f"{path}: topic '{topic}': not a readable message "
                             f"({_why(exc)})") from None


def _stamped(path, topic, msgtype, decode) -> Iterator[Stamped]:
    source = f"{path} {topic}"
    for received, msg in iter_messages(path, topic, (msgtype,)):
        yield Stamped(rosmsg.stamp_s(msg.header), received, msg.header.frame_id,
                      decode(msg, source))


def read_clouds(path: str | Path, topic: str) -> Iterator[Stamped]:
    """The PointCloud2 frames of a topic; ``value``: (n, 3) float64 finite
    points in the cloud's frame, metres (:func:`bumperlab.io.rosmsg.pointcloud2_points`).

    Raises
    ------
    InputError
        As :func:`iter_messages` and the decoder.
    """
    return _stamped(path, topic, POINTCLOUD2, rosmsg.pointcloud2_points)


def read_scans(path: str | Path, topic: str) -> Iterator[Stamped]:
    """The LaserScan frames of a topic; ``value``: (n, 3) float64 returns in
    the scan's frame, metres (:func:`bumperlab.io.rosmsg.laserscan_points`).

    Raises
    ------
    InputError
        As :func:`iter_messages`.
    """
    return _stamped(path, topic, LASERSCAN, rosmsg.laserscan_points)


def read_images(path: str | Path, topic: str) -> Iterator[Stamped]:
    """The Image frames of a topic; ``value``: the pixels
    (:func:`bumperlab.io.rosmsg.image_array`).

    Raises
    ------
    InputError
        As :func:`iter_messages` and the decoder.
    """
    return _stamped(path, topic, IMAGE, rosmsg.image_array)


def read_camera_info(path: str | Path, topic: str):
    """The camera of the first CameraInfo on a topic (a PinholeCamera).

    Raises
    ------
    InputError
        As :func:`iter_messages`; a topic with no message; an unusable K.
    """
    for _received, msg in iter_messages(path, topic, (CAMERA_INFO,)):
        return rosmsg.camera_from_info(msg, f"{path} {topic}")
    raise InputError(f"{path}: topic '{topic}' has no CameraInfo message")


def read_depth_images(path: str | Path, topic: str) -> Iterator[Stamped]:
    """The depth frames of a topic; ``value``: (h, w) float64 metres, NaN = no
    return (:func:`bumperlab.io.rosmsg.depth_image_m`; 16UC1 in mm, 32FC1 in m).

    Raises
    ------
    InputError
        As :func:`iter_messages` and the decoder.
    """
    return _stamped(path, topic, IMAGE, rosmsg.depth_image_m)


def read_transforms(path: str | Path) -> dict[tuple[str, str], np.ndarray]:
    """The bag's static transforms: ``/tf_static``, and the first of each pair on ``/tf``.

    Parameters
    ----------
    path : str or Path
        The bag (one without these topics gives an empty dict).

    Returns
    -------
    dict
        ``(parent, child)`` → (4, 4) float64 ``T_parent_child``, metres.

    Raises
    ------
    InputError
        As :func:`iter_messages`, or a transform whose quaternion is zero.
    """
    found: dict[tuple[str, str], np.ndarray] = {}
    with open_bag(path) as reader:
        topics = [t for t in ("/tf_static", "/tf") if _topics(reader).get(t) in TF_TYPES]
    for topic in topics:
        for _received, msg in iter_messages(path, topic, TF_TYPES):
            for tr in msg.transforms:
                key = (tr.header.frame_id.lstrip("/"), tr.child_frame_id.lstrip("/"))
                if key not in found:
                    try:
                        found[key] = rosmsg.transform_matrix(tr.transform.translation,
                                                             tr.transform.rotation)
                    except ValueError as exc:
                        raise InputError(f"{path} {topic}: {key[0]} → {key[1]}: {exc}") \
                            from None
    return found


def lookup_transform(transforms: dict, parent: str, child: str) -> np.ndarray | None:
    """``T_parent_child`` through a chain of transforms (either direction).

    Parameters
    ----------
    transforms : dict
        As :func:`read_transforms` returns.
    parent, child : str
        Frame names (a leading ``/`` ignored).

    Returns
    -------
    numpy.ndarray or None
        (4, 4) float64, or None when no chain joins the frames.
    """
    from bumperlab.geometry import invert_pose

    parent, child = parent.lstrip("/"), child.lstrip("/")
    edges: dict[str, list[tuple[str, np.ndarray]]] = {}
    for (a, b), T in transforms.items():
        edges.setdefault(a, []).append((b, T))
        edges.setdefault(b, []).append((a, invert_pose(T)))
    seen, queue = {parent: np.eye(4)}, deque([parent])
    while queue:   # breadth first over frames (a handful), not over points
        frame = queue.popleft()
        for nxt, T in edges.get(frame, []):
            if nxt not in seen:
                seen[nxt] = seen[frame] @ T
                queue.append(nxt)
    return seen.get(child)
