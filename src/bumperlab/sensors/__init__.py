"""Simulated sensors: trinocular/stereo cameras, Kinect, TOF, 2D lidar.

:func:`make_sensor` turns a scenario entry into a sensor by its ``kind``.
"""

from __future__ import annotations

from bumperlab.errors import InputError

#: kind -> "module:Class"; imported lazily so one sensor's import cost does not
#: land on every command.
_REGISTRY = {
    "trinocular": "bumperlab.sensors.trinocular:TrinocularCamera",
    "stereo": "bumperlab.sensors.trinocular:StereoCamera",
    "kinect": "bumperlab.sensors.kinect:Kinect",
    "tof": "bumperlab.sensors.tof:TofCamera",
    "lidar2d": "bumperlab.sensors.lidar2d:Lidar2D",
}


def make_sensor(name: str, config):
    """Build the sensor a scenario entry describes.

    Parameters
    ----------
    name : str
        The sensor's name in the scenario.
    config : pydantic model
        One entry of ``Scenario.sensors``.

    Returns
    -------
    Sensor
        The class registered for ``config.kind`` (:class:`TrinocularCamera`,
        :class:`StereoCamera`, :class:`Kinect`, :class:`TofCamera`,
        :class:`Lidar2D`), built as ``cls(name=name, config=config)``.

    Raises
    ------
    InputError
        The kind is not registered.
    """
    import importlib

    target = _REGISTRY.get(getattr(config, "kind", None))
    if target is None:
        raise InputError(f"sensor '{name}': unknown kind {getattr(config, 'kind', None)!r} "
                         f"(known: {', '.join(sorted(_REGISTRY))})")
    module_name, cls_name = target.split(":")
    # a registered module that does not import is bumperlab's bug, not the
    # user's input: it propagates (the CLI reports an internal error, exit 1)
    cls = getattr(importlib.import_module(module_name), cls_name)
    return cls(name=name, config=config)
