"""Simulated sensors: trinocular/stereo cameras, Kinect, TOF, 2D lidar.

:func:`make_sensor` turns a scenario entry into a sensor by its ``kind``,
through the registry :data:`bumperlab.registry.SENSORS` (kind → sensor
class, imported on first use so that one sensor's import cost does not land
on every command).
"""

from __future__ import annotations

from bumperlab.registry import SENSORS


def make_sensor(name: str, config):
    """Build the sensor a scenario entry describes.

    Parameters
    ----------
    name : str
        The sensor's name in the scenario.
    config : pydantic model
        One entry of ``Scenario.sensors`` (any object with a ``kind``).

    Returns
    -------
    Sensor
        The class registered for ``config.kind`` in
        :data:`~bumperlab.registry.SENSORS`, built as
        ``cls(name=name, config=config)``.

    Raises
    ------
    ValueError
        The kind is not registered (the scenario checked its kinds: a bug).
    """
    kind = getattr(config, "kind", None)
    if kind not in SENSORS:
        raise ValueError(f"sensor '{name}': unknown kind {kind!r} "
                         f"(known: {', '.join(sorted(SENSORS))})")
    # a registered module that does not import is bumperlab's bug, not the
    # user's input: it propagates (the CLI reports an internal error, exit 1)
    cls = SENSORS[kind]
    return cls(name=name, config=config)
