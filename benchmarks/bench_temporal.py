"""Benchmark: the temporal bumper stage, CPU ms per frame (5 000 and 30 000 points).

The benchmark is :func:`bumperlab.campaign.bench.bench_temporal`; this script
prints its JSON line: ``python benchmarks/bench_temporal.py``.
"""

from __future__ import annotations

import json

from bumperlab.campaign.bench import bench_temporal

__all__ = ["bench_temporal"]

if __name__ == "__main__":
    print(json.dumps(bench_temporal()))
