"""Benchmark: one frame of each depth sensor (Kinect v1, SR3000 TOF).

The benchmark is :func:`bumperlab.campaign.bench.bench_depth`; this script
prints its JSON line: ``python benchmarks/bench_depth.py``.
"""

from __future__ import annotations

import json

from bumperlab.campaign.bench import bench_depth

__all__ = ["bench_depth"]

if __name__ == "__main__":
    print(json.dumps(bench_depth()))
