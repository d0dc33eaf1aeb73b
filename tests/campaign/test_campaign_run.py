"""Campaigns on Dask: the same summary on 1 or 2 workers and on a rerun; a
campaign killed with SIGKILL resumes without rerunning a stored job; a damaged
job file is named and its job run again (issue 13, Done when)."""

import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
import yaml

from bumperlab.campaign.runner import run_campaign
from bumperlab.campaign.store import job_path

CAMPAIGN = {
    "version": 1, "name": "tiny", "seed": 5, "jobs": 6,
    "base": {"sensors": [{"kind": "trinocular", "resolution": [160, 120], "focal_px": 125,
                          "rays_per_pixel": 1}], "ground_truth": "exact"},
    "sample": {"environment.preset": ["corridor", "workshop", "basement", "open-hall"],
               "environment.illumination": {"uniform": [0.5, 1.5]},
               "rig.distance_m": {"uniform": [3.0, 6.0]}},
    "sweep": {"rig.model": ["paper4", "none"]},
    "bins": {"rig.distance_m": [3, 4.5, 6]},
}
N_JOBS = 12


def _stored(out):
    return {p.name: (p.stat().st_ino, p.stat().st_mtime_ns)
            for p in sorted((out / "jobs").glob("*.parquet"))}


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign")
    path = root / "tiny.yaml"
    path.write_text(yaml.safe_dump(CAMPAIGN))
    out = root / "two-workers"
    summary = run_campaign(path, out, workers=2)
    return path, out, summary


def test_two_workers_store_every_job_with_a_summary(campaign):
    _path, out, summary = campaign
    assert len(_stored(out)) == N_JOBS
    assert (summary["jobs_done"], summary["jobs_failed"]) == (N_JOBS, 0)
    rows = [r for r in summary["rows"] if r["bin"] is not None]
    assert rows and all(r["n_jobs"] >= 1 for r in rows)
    for r in rows:
        lo, hi = r["tpr_ci"]
        assert 0 <= lo <= r["tp"] / (r["tp"] + r["fn"]) <= hi <= 1
    d = summary["decisions"]["trinocular"]
    assert d["empty_scenes"]["n_jobs"] == 6 and d["rig_scenes"]["n_jobs"] == 6


def test_one_worker_and_a_rerun_give_the_same_bytes(campaign, tmp_path):
    path, out, _summary = campaign
    reference = (out / "summary.json").read_bytes()
    run_campaign(path, tmp_path / "one", workers=1)
    assert (tmp_path / "one" / "summary.json").read_bytes() == reference
    before = _stored(out)
    run_campaign(path, out, workers=2)                  # every job stored: none reruns
    assert _stored(out) == before
    assert (out / "summary.json").read_bytes() == reference


def test_a_damaged_job_file_is_named_and_its_job_rerun(campaign, tmp_path, capsys):
    path, out, _summary = campaign
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    bad = job_path(copy, "0002-0")
    bad.write_bytes(bad.read_bytes()[:100])             # a write cut short
    before = _stored(copy)
    from rich.console import Console

    console = Console(stderr=True, width=300)
    run_campaign(path, copy, workers=1, console=console)
    err = capsys.readouterr().err
    assert str(bad) in err and "runs again" in err
    after = _stored(copy)
    assert [k for k in after if after[k] != before[k]] == ["0002-0.parquet"]
    assert (copy / "summary.json").read_bytes() == (out / "summary.json").read_bytes()


def test_killed_with_sigkill_resumes_without_rerunning_stored_jobs(campaign, tmp_path):
    path, out, _summary = campaign
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-m", "bumperlab.cli", "campaign", str(path), "--out", str(killed),
           "--workers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 240
    while not (killed / "jobs").is_dir() or len(_stored(killed)) < 3:
        assert proc.poll() is None and time.monotonic() < deadline, "no job stored in time"
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    time.sleep(1.0)        # the worker dies with its owner (bumperlab.campaign.lifeline)
    stored = _stored(killed)
    assert 3 <= len(stored) < N_JOBS
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert f"{len(stored)} of {N_JOBS} jobs already stored" in r.stderr
    after = _stored(killed)
    assert {k: after[k] for k in stored} == stored      # not one stored job reran
    assert len(after) == N_JOBS
    assert (killed / "summary.json").read_bytes() == (out / "summary.json").read_bytes()


def test_jobs_go_to_a_running_scheduler(tmp_path):
    from distributed import LocalCluster

    doc = {**CAMPAIGN, "name": "remote", "jobs": 2, "sweep": {}}
    path = tmp_path / "remote.yaml"
    path.write_text(yaml.safe_dump(doc))
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None) as cluster:
        summary = run_campaign(path, tmp_path / "out", scheduler=cluster.scheduler_address)
    assert (summary["jobs_done"], summary["jobs_failed"]) == (2, 0)
    assert len(_stored(tmp_path / "out")) == 2


def test_an_unreachable_scheduler_is_bad_input_and_leaves_nothing(tmp_path):
    from bumperlab.errors import InputError

    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump({**CAMPAIGN, "jobs": 1, "sweep": {}}))
    with pytest.raises(InputError, match="cannot connect"):
        run_campaign(path, tmp_path / "out", scheduler="tcp://127.0.0.1:9")
    assert not (tmp_path / "out").exists()


def test_a_job_that_raises_is_stored_with_its_error_and_the_campaign_goes_on(
        tmp_path, monkeypatch):
    """Workers in this process (threads), so that one job's evaluation can be made to fail."""
    from distributed import LocalCluster

    import bumperlab.pipeline as pipeline
    from bumperlab.campaign.store import read_job

    real = pipeline.evaluate

    def flaky(scenario, progress=None):
        if scenario.name.endswith("0001"):
            raise RuntimeError("the renderer ran out of rays")
        return real(scenario, progress)

    monkeypatch.setattr(pipeline, "evaluate", flaky)
    doc = {**CAMPAIGN, "name": "flaky", "jobs": 3, "sweep": {}}
    path = tmp_path / "flaky.yaml"
    path.write_text(yaml.safe_dump(doc))
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as cluster:
        summary = run_campaign(path, tmp_path / "out", scheduler=cluster.scheduler_address)
    assert (summary["jobs_done"], summary["jobs_failed"]) == (3, 1)
    assert summary["failed_jobs"] == [{"job_id": "0001",
                                       "error": "RuntimeError: the renderer ran out of rays"}]
    (row,) = read_job(job_path(tmp_path / "out", "0001"), "0001")
    assert "Traceback" in row["traceback"] and "flaky" in row["traceback"]
    assert all(r["n_jobs"] <= 2 for r in summary["rows"])
