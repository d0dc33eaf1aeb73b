"""Benchmark: render one trinocular frame set (3 x 640x480, 4 rays per pixel).

The benchmark is :func:`bumperlab.campaign.bench.bench_render`; this script
prints its JSON line: ``python benchmarks/bench_render.py``.
"""

from __future__ import annotations

import json

from bumperlab.campaign.bench import bench_render

__all__ = ["bench_render"]

if __name__ == "__main__":
    print(json.dumps(bench_render()))
