"""What explains the misses: a campaign's rates split by each sampled parameter.

Plain functions on the store's rows (:func:`bumperlab.campaign.store.read_rows`):
one row per job × sensor × item with ``tp``, ``fn``, ``fp``, ``tn``, plus one
column per sampled or swept key. A job's counts are pooled over its items; a
split value's rate is the mean over its jobs, with the 95 % interval of
:func:`~bumperlab.evaluation.intervals.mean_rate_interval`.
"""

from __future__ import annotations

import numpy as np

from bumperlab.evaluation.intervals import mean_rate_interval

#: The store's own columns (``bumperlab.campaign.store.COLUMNS``); every other
#: column of a row is a sampled or swept parameter.
STORE_COLUMNS = frozenset((
    "job_id", "seed", "distance_m", "fused_decision", "sensor", "kind", "item", "tp", "fn",
    "fp", "tn", "tpr", "fpr", "matched_points", "points", "decision", "nearest_obstacle_m",
    "reason", "thumbnail", "capture_ms", "detect_ms", "evaluate_ms", "job_s", "error",
    "traceback", "occupancy", "thesis_tp", "thesis_fn", "thesis_fp", "thesis_tn", "thesis_tpr",
    "thesis_fpr"))
#: A numeric parameter with more distinct values than this is split in bins.
MAX_CATEGORIES = 6
#: Bins of a numeric parameter (equal numbers of jobs).
N_BINS = 4
#: A split value ranks a parameter only with at least this many jobs.
MIN_JOBS = 3
_COUNTS = ("tp", "fn", "fp", "tn")


def parameter_columns(rows: list[dict]) -> list[str]:
    """The parameter columns of the store's rows, in order of first appearance."""
    seen: dict = {}
    for r in rows:
        for k in r:
            if k not in STORE_COLUMNS:
                seen.setdefault(k, None)
    return list(seen)


def job_rates(rows: list[dict]) -> dict:
    """Counts pooled over the items of each job and sensor.

    Parameters
    ----------
    rows : list of dict
        The store's rows; failed jobs and rows without an item are left out.

    Returns
    -------
    dict
        ``(job_id, sensor)`` → ``{"tp", "fn", "fp", "tn", "tpr", "fpr",
        "worst_item", "worst_item_tpr"}`` (rates None where their denominator
        is 0), in row order.
    """
    out: dict = {}
    for r in rows:
        if r.get("error") or r.get("item") is None:
            continue
        j = out.setdefault((r["job_id"], r["sensor"]), {**dict.fromkeys(_COUNTS, 0),
                                                        "worst_item": None,
                                                        "worst_item_tpr": None})
        for k in _COUNTS:
            j[k] += int(r[k] or 0)
        if r["tpr"] is not None and (j["worst_item_tpr"] is None or r["tpr"] < j["worst_item_tpr"]):
            j["worst_item"], j["worst_item_tpr"] = r["item"], float(r["tpr"])
    for j in out.values():
        j["tpr"] = j["tp"] / (j["tp"] + j["fn"]) if j["tp"] + j["fn"] else None
        j["fpr"] = j["fp"] / (j["fp"] + j["tn"]) if j["fp"] + j["tn"] else None
    return out


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def split_labels(values: list, *, n_bins: int = N_BINS,
                 max_categories: int = MAX_CATEGORIES) -> tuple[list, list]:
    """The split value of each job's parameter value.

    Parameters
    ----------
    values : list
        One value per job (None: not set).
    n_bins : int
        Bins of a numeric parameter, equal numbers of jobs (quantile edges
        rounded to 0.01; the first down, the last up, so every value is in one).
    max_categories : int
        Numbers are split in bins when they take more distinct values than
        this, or than ``n_bins`` if some are fractional (sampled uniformly);
        otherwise by value, as is any parameter that is not all numbers.

    Returns
    -------
    labels : list
        Per value: its text (not all numbers), the number itself (numbers by
        value), ``(lo, hi)`` (a bin, lo <= v < hi, the last closed) or None
        for a None value.
    order : list
        The distinct labels, sorted (text, number or lo).
    """
    given = [v for v in values if v is not None]
    numeric = bool(given) and all(_is_number(v) for v in given)
    distinct = len(set(given))
    fractional = numeric and any(float(v) != round(float(v)) for v in given)
    if not numeric:
        labels = [None if v is None else str(v) for v in values]
        return labels, sorted({lab for lab in labels if lab is not None})
    if distinct <= max_categories and not (fractional and distinct > n_bins):
        return list(values), sorted(set(given))
    x = np.asarray(given, float)
    q = np.quantile(x, np.linspace(0.0, 1.0, n_bins + 1))
    edges = np.round(q, 2)
    edges[0], edges[-1] = np.floor(x.min() * 100) / 100, np.ceil(x.max() * 100) / 100
    edges = np.unique(edges)
    bins = [(float(lo), float(hi)) for lo, hi in zip(edges, edges[1:])]
    labels = []
    for v in values:
        if v is None:
            labels.append(None)
            continue
        k = int(np.clip(np.searchsorted(edges, float(v), side="right") - 1, 0, len(bins) - 1))
        labels.append(bins[k])
    return labels, bins


def _pooled(jobs: list[dict], hit: str, miss: str) -> tuple:
    """Mean rate over the jobs that define it, and its interval."""
    jobs = [j for j in jobs if j[hit] + j[miss] > 0]
    rates = [j[hit] / (j[hit] + j[miss]) for j in jobs]
    trials = [j[hit] + j[miss] for j in jobs]
    return (float(np.mean(rates)) if rates else None), mean_rate_interval(rates, trials)


def rates_by_parameter(rows: list[dict], *, min_jobs: int = MIN_JOBS, n_bins: int = N_BINS,
                       max_categories: int = MAX_CATEGORIES) -> list[dict]:
    """Mean TPR and FPR over jobs per value of each parameter, parameters ranked.

    Parameters
    ----------
    rows : list of dict
        The store's rows (:func:`job_rates` pools them per job and sensor).
    min_jobs : int
        Split values with fewer jobs are shown but do not rank.
    n_bins, max_categories : int
        As :func:`split_labels`.

    Returns
    -------
    list of dict
        Per sensor (in row order) and parameter that takes two values or more:
        ``sensor``, ``parameter``, ``numeric``, ``splits`` (per value:
        ``value``, ``n_jobs``, pooled ``tp``, ``fn``, ``fp``, ``tn``, ``tpr``,
        ``tpr_ci``, ``fpr``, ``fpr_ci``), ``spread`` (highest minus lowest
        TPR over the values with ``min_jobs`` jobs or more, None with fewer
        than two such values), ``lowest`` and ``highest`` (those values) and
        ``separated`` (their intervals do not overlap). Within a sensor,
        largest spread first (None last, then by name).
    """
    rates = job_rates(rows)
    columns = parameter_columns(rows)
    params = {}
    for r in rows:
        params.setdefault(r["job_id"], {k: r.get(k) for k in columns})
    out = []
    sensors = list(dict.fromkeys(s for _j, s in rates))
    for sensor in sensors:
        keys = [j for j, s in rates if s == sensor]
        ranked = []
        for p in columns:
            labels, order = split_labels([params[j].get(p) for j in keys], n_bins=n_bins,
                                         max_categories=max_categories)
            if len(order) < 2:
                continue
            splits = []
            for lab in order:
                jobs = [rates[(j, sensor)] for j, x in zip(keys, labels) if x == lab]
                tpr, tpr_ci = _pooled(jobs, "tp", "fn")
                fpr, fpr_ci = _pooled(jobs, "fp", "tn")
                splits.append({"value": lab, "n_jobs": len(jobs),
                               **{c: sum(j[c] for j in jobs) for c in _COUNTS},
                               "tpr": tpr, "tpr_ci": tpr_ci, "fpr": fpr, "fpr_ci": fpr_ci})
            ranked.append({"sensor": sensor, "parameter": p, "numeric": isinstance(order[0], tuple),
                           "splits": splits, **_spread(splits, min_jobs)})
        ranked.sort(key=lambda e: (e["spread"] is None, -(e["spread"] or 0.0), e["parameter"]))
        out.extend(ranked)
    return out


def _spread(splits: list[dict], min_jobs: int) -> dict:
    """The lowest and highest TPR among well-filled split values."""
    ok = [s for s in splits if s["n_jobs"] >= min_jobs and s["tpr"] is not None]
    if len(ok) < 2:
        return {"spread": None, "lowest": None, "highest": None, "separated": False}
    lo = min(ok, key=lambda s: s["tpr"])
    hi = max(ok, key=lambda s: s["tpr"])
    separated = bool(lo["tpr_ci"] and hi["tpr_ci"] and lo["tpr_ci"][1] < hi["tpr_ci"][0])
    return {"spread": hi["tpr"] - lo["tpr"], "lowest": lo["value"], "highest": hi["value"],
            "separated": separated}
