"""Trinocular jobs on a real Dask LocalCluster (2 worker processes, the
campaign's thread budget) render with the fast renderer the same bytes as in
this process (docs/decisions/009-render-speed.md: the segfault in workers)."""

import sys

import cloudpickle
import dask
import numpy as np

from bumperlab.campaign.runner import dask_client
from bumperlab.scenario import parse_scenario

#: glibc returns every block above this many bytes to the system when it is
#: freed, so a pointer that outlives its array faults at once in a worker
#: (without it, whether it faults depends on the state of the worker's heap).
MMAP_THRESHOLD = "65536"


def _scenario(seed: int, distance_m: float):
    return parse_scenario({
        "version": 1, "name": f"dask-render-{seed}", "seed": seed,
        "environment": {"preset": "workshop", "wall_texture": "brick"},
        "rig": {"model": "paper4", "distance_m": distance_m},
        "sensors": [{"kind": "trinocular", "resolution": [160, 120], "focal_px": 125,
                     "rays_per_pixel": 4}],
        "ground_truth": "exact"})


def _without_timings(doc):
    if isinstance(doc, dict):
        return {k: _without_timings(v) for k, v in doc.items() if k != "timing_ms"}
    return doc


def _job(scenario_json: str) -> dict:
    """One job as a worker runs it: the results and the rendered images' bytes."""
    from bumperlab.pipeline import evaluate
    from bumperlab.scenario import Scenario

    results, _sim, outputs = evaluate(Scenario.model_validate_json(scenario_json))
    images = {(name, cam): (im.image.dtype.str, im.image.shape, im.image.tobytes())
              for name, o in outputs.items() for cam, im in o.capture.images.items()}
    return {"results": _without_timings(results), "images": images}


def test_trinocular_jobs_on_two_worker_processes_give_the_same_bytes(monkeypatch):
    monkeypatch.setenv("MALLOC_MMAP_THRESHOLD_", MMAP_THRESHOLD)   # the workers inherit it
    cloudpickle.register_pickle_by_value(sys.modules[__name__])    # workers cannot import tests
    jobs = [_scenario(3, 4.0).model_dump_json(), _scenario(4, 5.5).model_dump_json()]
    try:
        with dask.config.set({"distributed.scheduler.allowed-failures": 0}), \
                dask_client(workers=2) as client:
            assert len(client.scheduler_info()["workers"]) == 2
            futures = [client.submit(_job, j, pure=False) for j in jobs]
            # a worker that dies fails its job (KilledWorker) instead of a retry
            remote = [f.result(timeout=600) for f in futures]
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    local = [_job(j) for j in jobs]
    for here, there in zip(local, remote):
        assert set(here["images"]) == {("trinocular", c) for c in ("left", "right", "up")}
        for key, (dtype, shape, data) in here["images"].items():
            assert there["images"][key] == (dtype, shape, data), key
            assert np.frombuffer(data, np.dtype(dtype)).std() > 1.0     # a real image
        assert there["results"] == here["results"]
        assert here["results"]["sensors"]["trinocular"]["points"] > 100
