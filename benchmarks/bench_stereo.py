"""Benchmark: one trinocular frame against cv2.StereoBM on one pair (CONTRACT ``bench``).

The benchmark is :func:`bumperlab.campaign.bench.bench_trinocular` (in the
package, so that an installed ``bumperlab bench`` has it); this script prints
its JSON: ``python benchmarks/bench_stereo.py``.
"""

from __future__ import annotations

import json

from bumperlab.campaign.bench import bench_trinocular

__all__ = ["bench_trinocular"]

if __name__ == "__main__":  # pragma: no cover
    print(json.dumps(bench_trinocular(), indent=2))
