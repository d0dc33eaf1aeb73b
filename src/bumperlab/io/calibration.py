"""calibration.yaml: every sensor's intrinsics and ``T_vehicle_sensor``."""

from __future__ import annotations

import numpy as np


def _plain(obj):
    """numpy values → plain Python for YAML/JSON."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def calibration_dict(sensors: dict) -> dict:
    """``{"version": 1, "sensors": {name: {...}}}`` from the sensors' own
    :meth:`calibration` plus their kind and ``T_vehicle_sensor``.

    Parameters
    ----------
    sensors : dict of str to Sensor
        Name → sensor; each has ``kind``, ``T_vehicle_sensor`` (4, 4) and
        ``calibration()``.

    Returns
    -------
    dict
        ``version`` (1), ``frame`` (the vehicle frame's convention, text) and
        ``sensors``: name → ``kind``, ``T_vehicle_sensor`` (nested lists,
        metres) and the keys of ``calibration()`` (which override those two),
        all as plain Python values (numpy arrays and scalars converted), in
        the order of ``sensors``.
    """
    out = {}
    for name, s in sensors.items():
        entry = {"kind": s.kind, "T_vehicle_sensor": np.asarray(s.T_vehicle_sensor).tolist()}
        entry.update(_plain(s.calibration()))
        out[name] = entry
    return {"version": 1, "frame": "vehicle (REP 103: x forward, y left, z up)",
            "sensors": out}
