"""Benchmark: CPU time per frame of ``bumperlab drive`` (render + bumper).

Runs a scenario's drive (default ``examples/drive-workshop.yaml``) into a
temporary folder and prints one JSON line: frames, CPU seconds per frame
(``time.process_time``, all threads: the figure does not depend on the load
of other processes as wall time does), the first frame apart (numba's
compilation), and frames per second of CPU.

    python benchmarks/bench_drive.py [SCENARIO.yaml]
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
from pathlib import Path

from bumperlab.drive import run_drive


def bench_drive(scenario: str | Path) -> dict:
    """The drive's result and CPU figures (seconds per frame) as plain data."""
    with tempfile.TemporaryDirectory() as tmp:
        run = run_drive(scenario, Path(tmp) / "out")
    cpu = run.frame_cpu_s
    rest = cpu[1:] or cpu
    n = max(1, len(cpu))
    return {"scenario": str(scenario), "frames": len(cpu), "result": run.document["result"],
            "cpu_first_frame_s": round(cpu[0], 3),
            "cpu_per_frame_s": round(statistics.mean(rest), 3),
            "cpu_render_per_frame_s": round(run.cpu_s["render"] / n, 3),
            "cpu_bumper_per_frame_s": round(run.cpu_s["bumper"] / n, 3),
            "frames_per_cpu_s": round(1.0 / statistics.mean(rest), 3)}


if __name__ == "__main__":
    path = sys.argv[1] if len(sys.argv) > 1 else Path(__file__).parents[1] / "examples" / "drive-workshop.yaml"
    print(json.dumps(bench_drive(path)))
