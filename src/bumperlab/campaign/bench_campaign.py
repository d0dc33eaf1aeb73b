"""How campaigns scale: the same jobs on one and on two local Dask workers."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

#: The campaign whose first jobs are timed (the trinocular on many sceneries).
BENCH_CAMPAIGN = Path(__file__).parents[3] / "examples" / "campaigns" / "generalization.yaml"


def _jobs(n_jobs: int):
    from bumperlab.campaign.spec import expand, parse_campaign
    from bumperlab import yaml12

    if BENCH_CAMPAIGN.is_file():
        doc = yaml12.load(BENCH_CAMPAIGN.read_text())
    else:   # an installed package without the examples: the same distributions
        doc = {"version": 1, "name": "generalization", "seed": 7,
               "base": {"sensors": [{"kind": "trinocular"}], "ground_truth": "exact"},
               "sample": {"environment.preset": ["corridor", "workshop", "basement", "open-hall"],
                          "environment.illumination": {"uniform": [0.3, 1.5]},
                          "rig.distance_m": {"uniform": [3.0, 7.0]}}}
    doc = {**doc, "jobs": n_jobs, "sweep": {}}
    return expand(parse_campaign(doc, "bench"), "bench")


def bench_campaign(n_jobs: int = 20, workers: tuple[int, ...] = (1, 2)) -> dict:
    """Wall time of ``n_jobs`` campaign jobs on each number of workers.

    Parameters
    ----------
    n_jobs : int
        The first jobs of ``examples/campaigns/generalization.yaml`` (default
        trinocular, 640x480, exact ground truth).
    workers : tuple of int
        Local worker counts to time, each on a fresh store and cluster.

    Returns
    -------
    dict
        ``campaign_jobs``, ``campaign_s`` (workers → wall seconds, cluster
        start-up included), ``campaign_ratio`` (time on the most workers over
        time on the fewest), ``scenes_per_min_per_worker`` (workers → rate),
        ``cores``.
    """
    from rich.console import Console

    from bumperlab.campaign.runner import run_jobs
    from bumperlab.campaign.store import open_store

    jobs = _jobs(n_jobs)
    quiet = Console(stderr=True, quiet=True)
    wall = {}
    for n in workers:
        with tempfile.TemporaryDirectory(prefix="bumperlab-bench-") as tmp:
            out = open_store(Path(tmp) / "store", "bench")
            t0 = time.perf_counter()
            failed = run_jobs(jobs, out, workers=n, console=quiet)
            wall[n] = time.perf_counter() - t0
            if failed:
                raise RuntimeError(f"{failed} of {n_jobs} benchmark jobs failed")
    lo, hi = min(workers), max(workers)
    return {"campaign_jobs": n_jobs,
            "campaign_s": {str(n): round(s, 2) for n, s in wall.items()},
            "campaign_ratio": round(wall[hi] / wall[lo], 3),
            "scenes_per_min_per_worker": {str(n): round(60 * n_jobs / s / n, 2)
                                          for n, s in wall.items()},
            "cores": os.cpu_count()}
