"""Run a campaign's jobs on Dask distributed, into a store that loses nothing.

By default a ``LocalCluster`` of worker processes on this machine; with a
scheduler address, the jobs go to an existing cluster (``dask scheduler`` /
``dask worker``; see the README). Workers compute, this process writes the
store (:mod:`bumperlab.campaign.store`) as each job ends, so a run killed at
any moment resumes where it stopped, and the summary is rebuilt from the
store alone.
"""

from __future__ import annotations

import logging
import os
import shutil
from contextlib import contextmanager
from pathlib import Path

from distributed.diagnostics.plugin import WorkerPlugin

from bumperlab.campaign.job import run_job
from bumperlab.campaign.spec import Job, load_campaign
from bumperlab.campaign.store import JOBS, open_store, read_rows, scan_store, write_job
from bumperlab.campaign.summary import summarise_campaign
from bumperlab.errors import InputError
from bumperlab.io.atomic import json_dumps, write_text_atomic
from bumperlab.text import printable

#: The campaign file as the store keeps it (``--summarize`` reads it back).
CAMPAIGN_COPY = "campaign.yaml"


class ThreadBudget(WorkerPlugin):
    """Give each worker its share of its machine's cores for rays, OpenCV and numba."""

    name = "bumperlab-thread-budget"

    def __init__(self, per_host: dict[str, int], owner_pid: int | None = None):
        self.per_host = per_host
        self.owner_pid = owner_pid

    def setup(self, worker):
        import cv2
        import numba

        from bumperlab.world.scene import set_ray_threads

        if self.owner_pid is not None:      # a local worker dies with the campaign
            from bumperlab.campaign.lifeline import bind_to_owner

            bind_to_owner(self.owner_pid)
        host = worker.address.rsplit(":", 1)[0]
        n = max(1, (os.cpu_count() or 1) // max(1, self.per_host.get(host, 1)))
        set_ray_threads(n)
        cv2.setNumThreads(n)
        numba.set_num_threads(min(n, numba.config.NUMBA_NUM_THREADS))


def default_workers() -> int:
    """Worker processes of a local cluster: one per core."""
    return max(1, os.cpu_count() or 1)


@contextmanager
def dask_client(workers: int | None = None, scheduler: str | None = None):
    """A Dask client: a new ``LocalCluster`` of ``workers`` processes, or ``scheduler``'s.

    Parameters
    ----------
    workers : int, optional
        Local worker processes (one thread each; default :func:`default_workers`).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running scheduler; ``workers`` is then unused.

    Yields
    ------
    distributed.Client
        With :class:`ThreadBudget` registered on every worker.
    """
    from distributed import Client, LocalCluster

    local = scheduler is None
    if local:
        n = workers or default_workers()
        # a worker's numba and BLAS see their share before they load
        share = str(max(1, (os.cpu_count() or 1) // n))
        env = {k: share for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR,
                               env=env)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
        cluster = None
    try:
        hosts: dict[str, int] = {}
        for addr in client.scheduler_info()["workers"]:
            host = addr.rsplit(":", 1)[0]
            hosts[host] = hosts.get(host, 0) + 1
        client.register_plugin(ThreadBudget(hosts, os.getpid() if local else None))
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _progress(console):
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TextColumn("failed {task.fields[failed]}"), TimeElapsedColumn(),
                    TextColumn("ETA"), TimeRemainingColumn(), console=console)


def _store_result(out: Path, job: Job, result: dict) -> bool:
    """Write one job's result; True if the job failed."""
    rows = [{"seed": job.scenario.seed, **r} for r in result["rows"]]
    write_job(out, job.job_id, job.digest, job.params, rows, result.get("thumbnails"))
    return any(r.get("error") for r in rows)


def run_jobs(jobs: list[Job], out: Path, *, workers: int | None = None,
             scheduler: str | None = None, console=None) -> int:
    """Run the jobs the store does not hold yet; returns how many failed.

    Parameters
    ----------
    jobs : list of Job
        The campaign's jobs (all of them; the stored ones are skipped).
    out : Path
        The store (:func:`bumperlab.campaign.store.open_store`).
    workers, scheduler
        As :func:`dask_client`.
    console : rich.console.Console, optional
        Progress and messages (default: stderr).
    """
    from distributed import as_completed
    from rich.console import Console

    console = console or Console(stderr=True)
    done, bad = scan_store(out, jobs)
    for path, why in bad:
        console.print(f"campaign: {printable(path)}: {printable(why)}; its job runs again",
                      markup=False, highlight=False)
    todo = [j for j in jobs if j.job_id not in done]
    if done:
        console.print(f"campaign: {len(done)} of {len(jobs)} jobs already stored",
                      markup=False, highlight=False)
    failed = 0
    if not todo:
        return failed
    by_key = {}
    with dask_client(workers, scheduler) as client, _progress(console) as progress:
        task = progress.add_task("jobs", total=len(todo), failed=0)
        futures = []
        for job in todo:
            fut = client.submit(run_job, job.job_id, job.scenario.model_dump_json(),
                                key=f"bumperlab-job-{job.job_id}-{job.digest[:12]}", pure=False)
            by_key[fut.key] = job
            futures.append(fut)
        for fut in as_completed(futures):
            job = by_key[fut.key]
            try:
                result = fut.result()
            except Exception as exc:   # the worker died (KilledWorker) or lost the task
                result = {"rows": [{"error": f"{type(exc).__name__}: {exc}"[:2000],
                                    "traceback": ""}]}
            failed += _store_result(out, job, result)
            progress.update(task, advance=1, failed=failed)
            fut.release()
    return failed


def summarize(out_dir: str | Path, *, console=None) -> dict:
    """Rebuild ``summary.json`` and ``report.html`` from the store alone.

    Parameters
    ----------
    out_dir : str or Path
        A campaign's store (it keeps the campaign file as ``campaign.yaml``).

    Returns
    -------
    dict
        The summary (:func:`bumperlab.campaign.summary.summarise_campaign`).
    """
    out = Path(out_dir)
    if not (out / CAMPAIGN_COPY).is_file():
        raise InputError(f"{out}: not a campaign's store (no {CAMPAIGN_COPY})")
    campaign, jobs = load_campaign(out / CAMPAIGN_COPY)
    rows = read_rows(out, jobs)
    swept = tuple(k for k in sorted(campaign.sweep) if len(campaign.sweep[k]) > 1)
    summary = summarise_campaign(rows, campaign=campaign.name, jobs_total=len(jobs),
                                 bins=campaign.bins, sweep_keys=swept)
    write_text_atomic(out / "summary.json", json_dumps(summary))
    try:
        from bumperlab.report.campaign import write_campaign_report
    except ImportError:     # the report lands separately
        write_campaign_report = None
    if write_campaign_report is not None:
        write_campaign_report(out, summary, rows)
    return summary


def run_campaign(campaign_path: str | Path, out_dir: str | Path, *, workers: int | None = None,
                 scheduler: str | None = None, console=None) -> dict:
    """``bumperlab campaign``: expand, run what is not stored, summarise.

    Parameters
    ----------
    campaign_path : str or Path
        The campaign file (CONTRACT 1.1), checked whole before any work.
    out_dir : str or Path
        The store: new, empty, or this campaign's from an earlier run (resumed).
    workers, scheduler
        As :func:`dask_client`.
    console : rich.console.Console, optional
        Progress and messages (default: stderr).

    Returns
    -------
    dict
        The summary, also written to ``out_dir/summary.json``.
    """
    from rich.console import Console

    console = console or Console(stderr=True)
    campaign, jobs = load_campaign(campaign_path)
    if workers is not None and workers < 1:
        raise InputError(f"--workers: must be at least 1, got {workers}")
    created = not Path(out_dir).exists()
    out = open_store(out_dir, campaign.name)
    write_text_atomic(out / CAMPAIGN_COPY, Path(campaign_path).read_text(encoding="utf-8"))
    try:
        failed = run_jobs(jobs, out, workers=workers, scheduler=scheduler, console=console)
    except BaseException:
        # a store this run made and filled with nothing is not left behind
        if created and not any((out / JOBS).glob("*.parquet")):
            shutil.rmtree(out, ignore_errors=True)
        raise
    summary = summarize(out, console=console)
    console.print(f"campaign {printable(campaign.name)}: {summary['jobs_done']} of "
                  f"{len(jobs)} jobs, {summary['jobs_failed']} failed ({failed} this run) → "
                  f"{printable(str(out))}/summary.json", markup=False, highlight=False)
    return summary
