"""A campaign's store: one Parquet file per finished job, nothing ever half-written.

``DIR/campaign.json`` marks the folder as a campaign's store;
``DIR/jobs/<job_id>.parquet`` holds one job's rows, written under a temporary
name and renamed, after its thumbnails (``DIR/thumbs/<job_id>/``): a job
counts as done exactly when its Parquet file reads whole and belongs to the
job's scenario (its SHA-256). Anything else — a file cut short by a kill, a
foreign or corrupt one, one of another version of the campaign — is named and
its job run again.

Rows (one per job × sensor × rig item; an empty scene one per sensor with
``item`` null; a failed job one row with ``error`` and ``traceback``):
``job_id``, ``seed``, ``distance_m``, ``fused_decision``, ``sensor``,
``kind``, ``item``, ``tp``, ``fn``, ``fp``, ``tn``, ``tpr``, ``fpr``,
``matched_points``, ``points``, ``decision``, ``nearest_obstacle_m``,
``reason``, ``thumbnail``, ``capture_ms``, ``detect_ms``, ``evaluate_ms``,
``job_s``, ``error``, ``traceback``, ``occupancy`` (the rule ``tp`` … ``fpr``
follow), ``thesis_tp`` … ``thesis_fpr`` (the thesis' occupancy rule), then
one column per sampled or swept key, named by its dotted key (``rig.distance_m``).
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from bumperlab.errors import InputError
from bumperlab.io.atomic import json_dumps, write_bytes_atomic, write_text_atomic

STORE_SCHEMA = "bumperlab.campaign-store/1"
MARKER = "campaign.json"
JOBS = "jobs"
THUMBS = "thumbs"
_META_KEY = b"bumperlab"

#: The fixed columns, in order, and their Arrow types.
COLUMNS = pa.schema([
    ("job_id", pa.string()), ("seed", pa.int64()), ("distance_m", pa.float64()),
    ("fused_decision", pa.string()), ("sensor", pa.string()), ("kind", pa.string()),
    ("item", pa.string()), ("tp", pa.int64()), ("fn", pa.int64()), ("fp", pa.int64()),
    ("tn", pa.int64()), ("tpr", pa.float64()), ("fpr", pa.float64()),
    ("matched_points", pa.int64()), ("points", pa.int64()), ("decision", pa.string()),
    ("nearest_obstacle_m", pa.float64()), ("reason", pa.string()), ("thumbnail", pa.string()),
    ("capture_ms", pa.float64()), ("detect_ms", pa.float64()), ("evaluate_ms", pa.float64()),
    ("job_s", pa.float64()), ("error", pa.string()), ("traceback", pa.string()),
    ("occupancy", pa.string()), ("thesis_tp", pa.int64()), ("thesis_fn", pa.int64()),
    ("thesis_fp", pa.int64()), ("thesis_tn", pa.int64()), ("thesis_tpr", pa.float64()),
    ("thesis_fpr", pa.float64()),
])


class StoreError(Exception):
    """A job file that cannot count as done (the message says why)."""


def open_store(out_dir: str | Path, campaign_name: str) -> Path:
    """Make ``out_dir`` a campaign store, or check that it is one.

    Parameters
    ----------
    out_dir : str or Path
        A new or empty folder, or the store of an earlier run.
    campaign_name : str
        Written into the marker (a store of another campaign is refused).

    Returns
    -------
    Path
        ``out_dir`` with ``jobs/`` and ``thumbs/`` made.

    Raises
    ------
    InputError
        ``out_dir`` is a file, holds files but no marker, or is another
        campaign's store.
    """
    out = Path(out_dir)
    shown = str(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"{shown}: --out exists and is not a folder")
    marker = out / MARKER
    if out.is_dir() and any(out.iterdir()):
        try:
            doc = json.loads(marker.read_text())
            assert doc["schema"] == STORE_SCHEMA
        except (OSError, ValueError, KeyError, TypeError, AssertionError):
            raise InputError(f"{shown}: --out holds files but is not a campaign's store (no "
                             f"readable {MARKER}); give a new or empty folder") from None
        if doc.get("campaign") != campaign_name:
            raise InputError(f"{shown}: --out is the store of campaign "
                             f"'{doc.get('campaign')}', not '{campaign_name}'; give another folder")
    try:
        (out / JOBS).mkdir(parents=True, exist_ok=True)
        (out / THUMBS).mkdir(exist_ok=True)
        for tmp in [*(out / JOBS).glob(".*.tmp"), *(out / THUMBS).glob("*/.*.tmp")]:
            tmp.unlink(missing_ok=True)      # a write a kill cut short
        if not marker.exists():
            write_text_atomic(marker, json_dumps({"schema": STORE_SCHEMA,
                                                  "campaign": campaign_name}))
    except OSError as exc:
        raise InputError(f"{shown}: --out cannot be written ({exc.strerror})") from None
    return out


def job_path(out_dir: Path, job_id: str) -> Path:
    """Where a job's Parquet file lives."""
    return Path(out_dir) / JOBS / f"{job_id}.parquet"


def _table(rows: list[dict], params: dict) -> pa.Table:
    fields = list(COLUMNS)
    for key, value in params.items():
        fields.append(pa.field(key, pa.scalar(value).type))
    schema = pa.schema(fields)
    full = [{f.name: r.get(f.name, params.get(f.name)) for f in schema} for r in rows]
    return pa.Table.from_pylist(full, schema=schema)


def write_job(out_dir: Path, job_id: str, digest: str, params: dict, rows: list[dict],
              thumbnails: dict[str, bytes] | None = None) -> Path:
    """Store one finished (or failed) job: thumbnails first, then its rows.

    Parameters
    ----------
    out_dir : Path
        The store (:func:`open_store`).
    job_id, digest : str
        The job and its scenario's SHA-256 (:func:`bumperlab.campaign.spec.scenario_digest`).
    params : dict
        Dotted key → value: one column each, the same value on every row.
    rows : list of dict
        Keys of :data:`COLUMNS` (missing ones are null; ``job_id`` is set here).
    thumbnails : dict of str to bytes, optional
        File name → JPEG bytes, written to ``thumbs/<job_id>/``.

    Returns
    -------
    Path
        The job's Parquet file.
    """
    for name, data in (thumbnails or {}).items():
        write_bytes_atomic(Path(out_dir) / THUMBS / job_id / name, data)
    rows = [{**r, "job_id": job_id} for r in rows]
    table = _table(rows, params)
    meta = {"schema": STORE_SCHEMA, "job_id": job_id, "digest": digest,
            "params": list(params), "rows": len(rows)}
    table = table.replace_schema_metadata({_META_KEY: json.dumps(meta).encode()})
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd")
    return write_bytes_atomic(job_path(out_dir, job_id), buf.getvalue())


def read_job(path: Path, job_id: str, digest: str | None = None) -> list[dict]:
    """The rows of one stored job, checked whole.

    Parameters
    ----------
    path : Path
        A job file.
    job_id : str
        The job it must hold.
    digest : str, optional
        The scenario it must belong to (None: any).

    Returns
    -------
    list of dict
        Its rows, in stored order.

    Raises
    ------
    StoreError
        Unreadable, cut short, not a bumperlab job file, another job's, or
        another scenario's.
    """
    try:
        table = pq.read_table(path)
        meta = json.loads((table.schema.metadata or {})[_META_KEY])
    except KeyError:
        raise StoreError("not a bumperlab job file (no job metadata)") from None
    except (OSError, ValueError, pa.ArrowException) as exc:
        raise StoreError(f"unreadable Parquet ({str(exc).splitlines()[0][:120]})") from None
    if meta.get("schema") != STORE_SCHEMA or meta.get("job_id") != job_id:
        raise StoreError(f"holds job {meta.get('job_id')!r} of {meta.get('schema')!r}")
    if meta.get("rows") != table.num_rows:
        raise StoreError(f"{table.num_rows} rows where {meta.get('rows')} were written")
    missing = [f.name for f in COLUMNS if f.name not in table.column_names]
    if missing:
        raise StoreError(f"lacks the column(s) {', '.join(missing)}")
    if digest is not None and meta.get("digest") != digest:
        raise StoreError("belongs to another version of this job's scenario")
    return table.to_pylist()


def scan_store(out_dir: Path, jobs) -> tuple[dict[str, list[dict]], list[tuple[str, str]]]:
    """Which of ``jobs`` the store already holds.

    Parameters
    ----------
    out_dir : Path
        The store.
    jobs : sequence of Job
        The campaign's jobs (``job_id``, ``digest``).

    Returns
    -------
    done : dict of str to list of dict
        Job id → its rows, for every job stored whole.
    bad : list of (str, str)
        (file path, why) for each job file that does not count; its job runs again.
    """
    done, bad = {}, []
    for job in jobs:
        path = job_path(out_dir, job.job_id)
        if not path.exists():
            continue
        try:
            done[job.job_id] = read_job(path, job.job_id, job.digest)
        except StoreError as exc:
            bad.append((str(path), str(exc)))
    return done, bad


def read_rows(out_dir: str | Path, jobs=None) -> list[dict]:
    """Every stored row, ordered by job id (for summaries and reports).

    Parameters
    ----------
    out_dir : str or Path
        The store.
    jobs : sequence of Job, optional
        Only these jobs, each checked against its scenario; default every
        job file that reads whole (others are skipped).

    Returns
    -------
    list of dict
        Rows with the keys of :data:`COLUMNS` and the parameter columns.
    """
    out = Path(out_dir)
    if jobs is not None:
        done, _bad = scan_store(out, jobs)
        return [r for job_id in sorted(done) for r in done[job_id]]
    rows = []
    for path in sorted((out / JOBS).glob("*.parquet")):
        try:
            rows.extend(read_job(path, path.stem))
        except StoreError:
            continue
    return rows
