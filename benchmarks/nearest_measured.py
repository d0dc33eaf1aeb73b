"""Nearest stop-zone end each default sensor measures (the path 1.5 m x 0.05..2.0 m)."""
import numpy as np
from bumperlab.bumper.volume import DetectionVolume
from bumperlab.scenario import parse_scenario
from bumperlab.sensors import make_sensor

sc = parse_scenario({"version": 1, "name": "n", "sensors": [
    {"kind": "trinocular"}, {"kind": "stereo"}, {"kind": "kinect"}, {"kind": "kinect", "near_mode": True, "name": "kinect-near"},
    {"kind": "tof"}, {"kind": "lidar2d"}]}, source="n")
vol = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=1.0)
xs = np.arange(0.05, 10.0, 0.01)
for i, cfg in enumerate(sc.sensors):
    s = make_sensor(sc.sensor_name(i), cfg)
    ok = []
    for x in xs:
        sec = vol.far_section(x_m=x)
        ok.append(bool(np.all(s.in_view(sec) & (s.distance_m(sec) >= s.min_range_m))))
    ok = np.array(ok)
    first = xs[np.argmax(ok)] if ok.any() else None
    view = np.array([bool(np.all(s.in_view(vol.far_section(x_m=x)))) for x in xs])
    print(f"{cfg.kind:10s} near_mode={getattr(cfg,'near_mode',None)!s:5s} min_range {s.min_range_m:.2f} m, "
          f"max {s.max_range_m:.2f} m; whole section in view from x = {xs[np.argmax(view)]:.2f} m, measured from x = {first:.2f} m")
