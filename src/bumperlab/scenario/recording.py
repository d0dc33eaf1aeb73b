"""``RECORDING.yaml`` (CONTRACT 1.1, version 1): how to read a user's recording.

Which topics carry which sensor, the frame its points are in (``body``:
REP 103, x forward, y left, z up; ``optical``: z forward, x right, y down),
its mount on the vehicle (used where the bag has no tf), and the vehicle the
bumper decides for. Strict like a scenario file: unknown keys, wrong types,
NaN refused, every problem in one line naming the file and the key.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BeforeValidator, Field, ValidationError, model_validator

from bumperlab import yaml12
from bumperlab.errors import InputError
from bumperlab.scenario.fields import MountOffset, _list_as_tuple, _Strict, _upto, registered
from bumperlab.scenario.loader import _describe, _loc
from bumperlab.scenario.models import Vehicle
from bumperlab.registry import RIG_MODELS

#: The sensor kinds a recording names (``replay`` reads the first three).
RECORDING_KINDS = ("pointcloud", "depth", "laserscan", "stereo", "trinocular")
#: Frame rate (Hz) and exposure-to-decision latency (s) of a recorded sensor
#: whose entry gives none, by kind: a typical spinning lidar's 10 Hz, a depth
#: camera's 30 Hz, a safety scanner's 25 Hz; the latency one frame's work.
DEFAULT_TIMING = {"pointcloud": (10.0, 0.1), "depth": (30.0, 0.05),
                  "laserscan": (25.0, 0.05), "stereo": (30.0, 0.05),
                  "trinocular": (30.0, 0.05)}
#: Largest RECORDING.yaml read, bytes.
MAX_RECORDING_BYTES = 1 << 20

Topic = Annotated[str, Field(pattern=r"^/?[A-Za-z0-9_~{}][A-Za-z0-9_/~{}]{0,255}$")]


class RecordedMount(_Strict):
    """``sensors[].mount``: the sensor's pose on the vehicle (metres, degrees).

    ``height_m`` of the sensor origin above the floor; ``tilt_deg`` down
    (positive looks at the floor); ``yaw_deg`` left; ``mount_x_m`` /
    ``mount_y_m`` from the vehicle origin (see
    :func:`bumperlab.geometry.sensor_mount_pose`).
    """

    height_m: Annotated[float, Field(gt=0, le=5)]
    tilt_deg: Annotated[float, Field(ge=-60, le=60)] = 0.0
    yaw_deg: Annotated[float, Field(ge=-180, le=180)] = 0.0
    mount_x_m: MountOffset = 0.0
    mount_y_m: MountOffset = 0.0


class RecordedSensor(_Strict):
    """One ``sensors`` entry: a recorded sensor and the topics that carry it.

    ``topic`` (pointcloud, depth, laserscan), ``info_topic`` (depth: its
    CameraInfo), ``topics`` (stereo: 2, trinocular: 3 image topics);
    ``frame`` defaults to ``optical`` for depth, ``body`` otherwise;
    ``frame_rate_hz`` and ``latency_s`` default to :data:`DEFAULT_TIMING`;
    ``max_range_m`` (optional) is the farthest the sensor measures.
    """

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}$")]
    kind: Literal[RECORDING_KINDS]
    topic: Topic | None = None
    info_topic: Topic | None = None
    topics: Annotated[tuple[Topic, ...], BeforeValidator(_list_as_tuple)] | None = None
    frame: Literal["body", "optical"] | None = None
    mount: RecordedMount | None = None
    frame_rate_hz: Annotated[float, Field(ge=0.1, le=1000)] | None = None
    latency_s: _upto(5, zero=True) | None = None
    max_range_m: _upto(200) | None = None

    @model_validator(mode="after")
    def _topics_of_the_kind(self):
        if self.kind in ("stereo", "trinocular"):
            n = 2 if self.kind == "stereo" else 3
            if self.topics is None or len(self.topics) != n:
                raise ValueError(f"a {self.kind} sensor needs 'topics': {n} image topics")
        elif self.topic is None:
            raise ValueError(f"a {self.kind} sensor needs 'topic'")
        if self.kind == "depth" and self.info_topic is None:
            raise ValueError("a depth sensor needs 'info_topic' (its CameraInfo)")
        return self

    @property
    def sensor_frame(self) -> str:
        """``body`` or ``optical``: ``frame``, else the kind's default."""
        return self.frame or ("optical" if self.kind == "depth" else "body")

    @property
    def timing(self) -> tuple[float, float]:
        """(frame rate Hz, latency s): the entry's, else :data:`DEFAULT_TIMING`'s."""
        rate, latency = DEFAULT_TIMING[self.kind]
        return (self.frame_rate_hz or rate, latency if self.latency_s is None else self.latency_s)


class RecordedRig(_Strict):
    """``rig``: the test rig in the recording (evaluate-recording only)."""

    model: registered(RIG_MODELS)


class RecordedGroundTruth(_Strict):
    """``ground_truth``: the lidar topic that measures the rig (evaluate-recording only)."""

    kind: Literal["lidar"]
    topic: Topic


class Recording(_Strict):
    """A whole RECORDING.yaml (version 1)."""

    version: Annotated[int, Field(ge=1, le=1)]
    name: Annotated[str, Field(min_length=1, max_length=200)]
    sensors: Annotated[list[RecordedSensor], Field(min_length=1)]
    vehicle: Vehicle = Vehicle()
    rig: RecordedRig | None = None
    ground_truth: RecordedGroundTruth | None = None

    @model_validator(mode="after")
    def _unique_names(self):
        names = [s.name for s in self.sensors]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"sensor names must be unique; repeated: {', '.join(dup)}")
        return self


def parse_recording(data, source: str = "<recording>") -> Recording:
    """Validate a parsed RECORDING.yaml document.

    Parameters
    ----------
    data : object
        What the YAML reader returned.
    source : str
        File name used in messages.

    Returns
    -------
    Recording
        Frozen, defaults filled in.

    Raises
    ------
    InputError
        Every problem in one line: ``"<source>: sensors[0].topic: ...; ..."``.
    """
    if not isinstance(data, dict):
        raise InputError(f"{source}: the recording is not a mapping of keys; expected "
                         "'version: 1', 'name', 'sensors'")
    yaml12.check_version(data, source)
    try:
        return Recording.model_validate(data)
    except ValidationError as exc:
        parts = [f"{_loc(e['loc'])}: {_describe(e)}" for e in exc.errors()]
        raise InputError(f"{source}: " + "; ".join(dict.fromkeys(parts))) from None


def load_recording(path: str | Path) -> Recording:
    """Read and validate a RECORDING.yaml (YAML 1.2, at most :data:`MAX_RECORDING_BYTES`).

    Raises
    ------
    InputError
        Missing, unreadable, not YAML, or as :func:`parse_recording`; one
        line naming ``path``.
    """
    data = yaml12.read_document(Path(path), max_bytes=MAX_RECORDING_BYTES,
                                what="a YAML recording")
    return parse_recording(data, str(path))
