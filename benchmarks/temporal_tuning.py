"""Tuning set of the temporal bumper's defaults (docs/decisions/012-temporal-bumper.md).

Synthetic drives at 15 Hz toward static obstacles, with phantoms that stay
at a fixed distance ahead of the truck, a stereo-like depth noise
(sigma = 0.002 m x range^2: 0.2 px at f = 500 px, B = 0.2 m), point and
whole-frame dropouts (10 % of frames see nothing of an obstacle), and a
random-walk odometry (1 % of distance, 0.1 degree per metre). For every
setting of a grid (cell, N, M, miss log-odds) it reports, over the tuning
seeds (TUNING_SEEDS; the tests use other seeds):

- ``phantom_frames``: frames in which any phantom point was confirmed
  (``far_phantom_frames`` for the 5 m phantom, reported only);
- ``latency_frames``: median / max frames from an obstacle's first sight
  to its confirmation (>= 10 confirmed points, what :func:`decide` counts);
- ``kept``: share of frames after confirmation with >= 10 confirmed points;
- ``clear_frames_max``: frames the filter still holds an obstacle taken
  away (at 4 m ahead), beyond the frame it went (0 = none).

``python benchmarks/temporal_tuning.py`` prints one JSON line per setting
and the chosen one (no phantom frame, then the fewest detection frames,
then the most kept, then the smallest window).
"""

from __future__ import annotations

import itertools
import json

import numpy as np

from bumperlab.bumper.temporal import TemporalFilter, TemporalSettings
from bumperlab.bumper.volume import DetectionVolume

FRAME_RATE_HZ = 15.0
SPEEDS_MPS = (1.0, 1.39, 2.78)
TUNING_SEEDS = (101, 102, 103)
#: Phantoms the defaults must reject (the issue's were 1.0-1.5 m ahead; 3 m
#: is the stop zone at 1 m/s) ...
PHANTOM_AHEAD_M = (1.0, 1.5, 3.0)
#: ... and phantoms of repeated structure: a mismatch by one period P of
#: bars seen with baseline B lies at Z * B / (B + P) when the bars are at Z,
#: so it comes closer at that fraction of the truck's speed and drifts
#: forward through the world at the rest (the issue's: 1.0-1.5 m with the
#: rig at 3.3 m, fractions 0.3-0.45); the rig from 6 m to 1.5 m ahead ...
PHANTOM_RATIOS = (0.3, 0.45)
RATIO_RIG_START_M, RATIO_RIG_END_M = 6.0, 1.5
#: ... and one reported only: at 5 m the depth noise (sigma 5 cm) spreads a
#: phantom over more cells than the truck crosses in a window at 1 m/s.
FAR_PHANTOM_AHEAD_M = 5.0
#: Obstacles: name -> (x extent, y extent, z range) of the surface seen, metres.
OBSTACLES = {"standing": (0.07, 0.07, (0.05, 0.4)), "lying": (0.2, 0.6, (0.05, 0.2)),
             "bar": (0.04, 0.04, (0.05, 1.8))}
OBSTACLE_X_M = 8.0
SENSOR = np.array([0.0, 0.0, 0.9])
SENSOR_RANGE_M = 10.0
VOLUME = DetectionVolume(vehicle_width_m=1.0, vehicle_height_m=2.0, stop_length_m=4.0)


def _surface(rng, centre_x, centre_y, size, n):
    """n points on the face of a box turned toward the sensor, vehicle frame."""
    sx, sy, (z0, z1) = size
    return np.column_stack([centre_x - 0.5 * sx + rng.uniform(0, 0.3 * sx, n),
                            centre_y + rng.uniform(-0.5 * sy, 0.5 * sy, n),
                            rng.uniform(z0, z1, n)])


def _noisy(rng, pts):
    """Depth noise along the ray from the sensor (sigma = 0.002 r^2)."""
    d = pts - SENSOR
    r = np.linalg.norm(d, axis=1, keepdims=True)
    return pts + d / r * rng.normal(0.0, 0.002 * r ** 2, (len(pts), 1))


def _points_for(rng, x, y, size):
    r = max(float(np.hypot(x, y)), 0.5)
    if r > SENSOR_RANGE_M or rng.random() < 0.1:      # out of range, or a dropped frame
        return np.zeros((0, 3))
    n = int(np.clip(2000.0 / r ** 2, 15, 400))
    return _noisy(rng, _surface(rng, x, y, size, n))


def drive(seed, speed, *, obstacle=None, phantom_ahead=None, frames=None, gone_at=None,
          phantom_ratio=None):
    """Frames (points, odometry pose, t, is_phantom mask, obstacle points, obstacle in
    range) of one drive; the obstacle is taken away at frame ``gone_at``."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / FRAME_RATE_HZ
    n = frames or int((OBSTACLE_X_M - 1.0) / (speed * dt))
    x_true, odo = 0.0, np.zeros(3)
    for k in range(n):
        step = speed * dt
        parts, phantom = [], []
        if obstacle is not None:
            p = _points_for(rng, OBSTACLE_X_M - x_true, 0.0, OBSTACLES[obstacle])
            p = p if gone_at is None or k < gone_at else p[:0]
            parts.append(p)
            phantom.append(np.zeros(len(p), bool))
        if phantom_ahead is not None or phantom_ratio is not None:
            ahead = (phantom_ahead if phantom_ratio is None
                     else phantom_ratio * (RATIO_RIG_START_M - x_true))
            p = _points_for(rng, ahead, 0.1, OBSTACLES["bar"])
            parts.append(p)
            phantom.append(np.ones(len(p), bool))
        noise = rng.uniform([0.5, -1, 0.1], [10, 1, 1.9], (20, 3))   # scattered mismatches
        parts.append(noise)
        phantom.append(np.zeros(len(noise), bool))
        in_range = obstacle is not None and OBSTACLE_X_M - x_true <= SENSOR_RANGE_M
        yield (np.vstack(parts), odo.copy(), k * dt, np.concatenate(phantom),
               len(parts[0]) if obstacle is not None else 0, in_range)
        x_true += step
        d_odo = step * (1.0 + rng.normal(0.0, 0.01))
        odo[2] += np.deg2rad(rng.normal(0.0, 0.1 * step))
        odo[0] += d_odo * np.cos(odo[2])
        odo[1] += d_odo * np.sin(odo[2])


def score(settings: TemporalSettings, seeds=TUNING_SEEDS) -> dict:
    """The tuning figures of one setting (see the module notes)."""
    phantom_frames, far_frames, latencies, kept, clears = 0, 0, [], [], []
    n_ratio_frames = 0
    for seed, speed in itertools.product(seeds, SPEEDS_MPS):
        for ahead in PHANTOM_AHEAD_M + (FAR_PHANTOM_AHEAD_M,):
            f = TemporalFilter(settings)
            for pts, pose, t, is_ph, _, _ in drive(seed, speed, phantom_ahead=ahead, frames=60):
                c = f.update(pts, pose, t, volume=VOLUME, origin=SENSOR, range_m=SENSOR_RANGE_M)
                hit = bool((c.frame_mask & is_ph).any())
                if ahead == FAR_PHANTOM_AHEAD_M:
                    far_frames += hit
                else:
                    phantom_frames += hit
        for ratio in PHANTOM_RATIOS:
            f = TemporalFilter(settings)
            n = int((RATIO_RIG_START_M - RATIO_RIG_END_M) * FRAME_RATE_HZ / speed)
            for pts, pose, t, is_ph, _, _ in drive(seed, speed, phantom_ratio=ratio, frames=n):
                c = f.update(pts, pose, t, volume=VOLUME, origin=SENSOR, range_m=SENSOR_RANGE_M)
                phantom_frames += bool((c.frame_mask & is_ph).any())
                n_ratio_frames += 1
        for name in OBSTACLES:
            f = TemporalFilter(settings)
            seen, confirmed_at, after = None, None, []
            for k, (pts, pose, t, _, n_obs, in_range) in enumerate(
                    drive(seed + 1000, speed, obstacle=name)):
                c = f.update(pts, pose, t, volume=VOLUME, origin=SENSOR, range_m=SENSOR_RANGE_M)
                n_conf = int(c.frame_mask[:n_obs].sum()) + c.n_held
                if in_range and seen is None:
                    seen = k
                if seen is not None and confirmed_at is None and n_conf >= 10:
                    confirmed_at = k
                elif confirmed_at is not None:
                    after.append(n_conf >= 10)
            latencies.append(np.inf if confirmed_at is None else confirmed_at - seen + 1)
            kept.append(float(np.mean(after)) if after else 0.0)
            f = TemporalFilter(settings)         # taken away at 4 m: frames to clear
            gone = int((OBSTACLE_X_M - 4.0) / (speed / FRAME_RATE_HZ))
            for k, (pts, pose, t, _, n_obs, _) in enumerate(
                    drive(seed + 2000, speed, obstacle=name, gone_at=gone)):
                c = f.update(pts, pose, t, volume=VOLUME, origin=SENSOR, range_m=SENSOR_RANGE_M)
                if k >= gone and int(c.frame_mask[:n_obs].sum()) + c.n_held < 10:
                    clears.append(k - gone)
                    break
    lat = np.array(latencies)
    return {"phantom_frames": int(phantom_frames), "far_phantom_frames": int(far_frames),
            "phantom_frames_of": len(seeds) * len(SPEEDS_MPS) * len(PHANTOM_AHEAD_M) * 60
            + n_ratio_frames,
            "latency_frames_median": float(np.median(lat)),
            "latency_frames_max": float(lat.max()), "kept": round(float(np.mean(kept)), 4),
            "clear_frames_max": int(max(clears))}


def moving(settings: TemporalSettings, seeds=TUNING_SEEDS) -> dict:
    """Reported only: share of frames in which a person-sized front (0.4 m
    wide, 0.05 m deep, 0.1-1.8 m high) moving in the world is confirmed
    (>= 10 points, from frame N on), the truck at 1 m/s: toward the truck
    from 6 m, and across its path 4 m ahead, at several walking speeds."""
    out = {}
    size = (0.05, 0.4, (0.1, 1.8))
    dt = 1.0 / FRAME_RATE_HZ
    for how, speed in (("toward", 0.5), ("toward", 1.0), ("toward", 1.5), ("across", 0.7),
                       ("across", 1.4)):
        shares = []
        for seed in seeds:
            rng = np.random.default_rng(seed + 3000)
            f = TemporalFilter(settings)
            hits = []
            for k in range(30):
                truck = k * dt * 1.0
                if how == "toward":            # vehicle frame: truck and person close in
                    px, py = 6.0 - k * dt * (1.0 + speed), 0.0
                else:
                    px, py = 4.0 - truck, -1.0 + k * dt * speed
                pts = _noisy(rng, _surface(rng, px, py, size, 300))
                c = f.update(pts, np.array([truck, 0.0, 0.0]), k * dt, volume=VOLUME,
                             origin=SENSOR, range_m=SENSOR_RANGE_M)
                if k >= settings.confirm_frames:
                    hits.append(int(c.frame_mask.sum()) >= 10)
            shares.append(float(np.mean(hits)))
        out[f"{how}_{speed:g}_mps"] = round(float(np.mean(shares)), 3)
    return out


def _row(cell, n, m, miss):
    s = TemporalSettings(cell_m=cell, confirm_frames=n, window_frames=m, miss_log_odds=miss)
    row = {"cell_m": cell, "N": n, "M": m, "miss": miss, **score(s)}
    print(json.dumps(row), flush=True)
    return row


def main():
    """Stage 1: cell, N, M (misses at 0.6; they do not move a phantom's or a
    new obstacle's figures); stage 2: the miss log-odds for the chosen three.
    N = 2 and N = 3 confirm phantoms of the set (earlier runs of this grid,
    without the structure phantoms: 30 % and 4 % of their frames), and
    M < N + 2 keeps a real obstacle in fewer than 93 % of the frames."""
    rows = [_row(cell, n, n + extra, 0.6)
            for cell, n, extra in itertools.product((0.1, 0.125, 0.15), (4, 5, 6), (2, 3))]
    ok = [r for r in rows if r["phantom_frames"] == 0 and np.isfinite(r["latency_frames_max"])]
    best = min(ok, key=lambda r: (r["N"], r["latency_frames_max"], -r["kept"], r["M"],
                                  r["far_phantom_frames"], -r["cell_m"]))
    misses = [_row(best["cell_m"], best["N"], best["M"], miss) for miss in (0.0, 1.2, 2.0)]
    misses.append(best)
    # misses must clear (the issue: "misses clear it"): > 0; then the most
    # kept (a dropped frame must not clear a real obstacle), the fastest
    # clearing of one taken away, the largest weight
    ok = [r for r in misses if r["phantom_frames"] == 0 and r["miss"] > 0]
    chosen = min(ok, key=lambda r: (-r["kept"], r["clear_frames_max"], -r["miss"]))
    print(json.dumps({"chosen": chosen}))
    s = TemporalSettings(cell_m=chosen["cell_m"], confirm_frames=chosen["N"],
                         window_frames=chosen["M"], miss_log_odds=chosen["miss"])
    print(json.dumps({"moving_obstacles_confirmed_share": moving(s)}))


if __name__ == "__main__":
    main()
