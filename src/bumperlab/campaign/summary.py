"""Aggregate many ``results.json`` documents into CONTRACT's ``summary.json``."""

from __future__ import annotations

import numpy as np

from bumperlab.evaluation.rates import summarise

SUMMARY_SCHEMA = "bumperlab.summary/1"


def summarise_results(results: list[dict]) -> dict:
    """Mean and σ over scenes, per sensor kind, distance and object.

    Parameters
    ----------
    results : list of dict
        ``results.json`` documents (CONTRACT).

    Returns
    -------
    summary : dict
        ``{"schema": ..., "rows": [{sensor, kind, distance_m, object, tpr_mean,
        tpr_std, fpr_mean, fpr_std, n_scenes}, and thesis_tpr_mean ... under the
        thesis' occupancy rule]}`` (population σ over the scenes
        that define the rate; see :func:`bumperlab.evaluation.rates.summarise`).
        ``sensor`` is the sensor's name in the scenarios (its kind unless
        named otherwise).
    """
    groups: dict = {}
    thesis: dict = {}
    kinds: dict = {}
    for res in results:
        if res["scenario"]["distance_m"] is None:  # an empty scene has no rig to rate
            continue
        dist = float(res["scenario"]["distance_m"])
        # one row group per sensor as the scenarios name it (by default its
        # kind), so two sensors of one kind in a scene stay apart
        for name, s in res["sensors"].items():
            groups.setdefault((name, dist), []).append(s["objects"])
            thesis.setdefault((name, dist), []).append(
                s.get("objects_by_occupancy", {}).get("thesis", {}))
            kinds[name] = s["kind"]
    rows = []
    for (name, dist) in sorted(groups):
        other = summarise(thesis[(name, dist)])
        for obj, stats in sorted(summarise(groups[(name, dist)]).items()):
            t = {f"thesis_{k}": v for k, v in other.get(obj, {}).items() if k != "n_scenes"}
            rows.append({"sensor": name, "kind": kinds[name], "distance_m": dist, "object": obj,
                         **stats, **t})
    return {"schema": SUMMARY_SCHEMA, "rows": rows}


#: Rates and interval bounds are rounded to this many decimals (what they mean).
RATE_DECIMALS = 4
#: Jobs named per row as the worst (lowest TPR first).
N_WORST = 5


def _r(v):
    return None if v is None else round(float(v), RATE_DECIMALS)


def _ci(v):
    return None if v is None else [_r(v[0]), _r(v[1])]


def _bin_of(value, edges):
    """Index of the bin [e_i, e_i+1) holding ``value`` (the last bin closed); None outside."""
    if value is None or not edges:
        return None
    for i, (lo, hi) in enumerate(zip(edges, edges[1:])):
        if lo <= value < hi or (i == len(edges) - 2 and value == hi):
            return i
    return None


def _counts(decisions: list[str]) -> dict:
    from bumperlab.evaluation.intervals import wilson_interval

    n = len(decisions)
    counts = {d: decisions.count(d) for d in ("stop", "slow", "clear")}
    return {**counts, "n_jobs": n,
            "stop_rate": _r(counts["stop"] / n) if n else None,
            "stop_rate_ci": _ci(wilson_interval(counts["stop"], n)),
            "not_clear_rate_ci": _ci(wilson_interval(n - counts["clear"], n))}


def _decision_counts(by_job: dict, empty: set) -> dict:
    """Counts over all jobs, and apart over empty scenes (their STOPs are false)
    and scenes with a rig."""
    ids = sorted(by_job)
    return {**_counts([by_job[j] for j in ids]),
            "empty_scenes": _counts([by_job[j] for j in ids if j in empty]),
            "rig_scenes": _counts([by_job[j] for j in ids if j not in empty])}


def _by_sweep(by_combo: dict, empty: set, sweep_keys: tuple, **extra) -> dict:
    """Decision counts over every job, and per sweep combination when there are several."""
    every = {j: d for c in by_combo.values() for j, d in c.items()}
    out = {**extra, **_decision_counts(every, empty)}
    if sweep_keys:
        out["by_sweep"] = [{"sweep": dict(zip(sweep_keys, combo)),
                            **_decision_counts(jobs, empty)} for combo, jobs in by_combo.items()]
    return out


def _thesis_rule(g: list[dict]) -> dict:
    """The same row's rates under the thesis' occupancy rule."""
    g = [x for x in g if x.get("thesis_tp") is not None]
    if not g:
        return {}
    tprs = [x["thesis_tpr"] for x in g if x["thesis_tpr"] is not None]
    fprs = [x["thesis_fpr"] for x in g if x["thesis_fpr"] is not None]
    return {"thesis_tpr_mean": _r(np.mean(tprs)) if tprs else None,
            "thesis_tpr_ci": _ci(_interval(g, "thesis_tpr", "thesis_tp", "thesis_fn")),
            "thesis_fpr_mean": _r(np.mean(fprs)) if fprs else None,
            "thesis_fpr_ci": _ci(_interval(g, "thesis_fpr", "thesis_fp", "thesis_tn"))}


def _interval(g: list[dict], rate: str, hit: str, miss: str):
    """The interval of the mean of the jobs' ``rate`` (jobs where it is defined)."""
    from bumperlab.evaluation.intervals import mean_rate_interval

    jobs = [x for x in g if x[rate] is not None]
    return mean_rate_interval([x[rate] for x in jobs], [x[hit] + x[miss] for x in jobs])


def summarise_campaign(rows: list[dict], *, campaign: str, jobs_total: int,
                       bins: dict | None = None, sweep_keys: tuple = ()) -> dict:
    """CONTRACT 1.1's campaign ``summary.json`` from the store's rows alone.

    Parameters
    ----------
    rows : list of dict
        :func:`bumperlab.campaign.store.read_rows`, ordered by job id.
    campaign : str
        The campaign's name.
    jobs_total : int
        Jobs the campaign expands into (``jobs_done`` may be fewer).
    bins : dict, optional
        ``{dotted key: edges}`` (one key): rows are grouped per bin of that
        parameter (``bin`` null for a job outside the edges, or without bins).
    sweep_keys : tuple of str
        Swept keys (of more than one value): rows and decisions are apart per
        combination of their values (a row's ``sweep``, ``{}`` without).

    Returns
    -------
    dict
        ``rows`` per sensor × bin × item: pooled ``tp``, ``fn``, ``fp``, ``tn``,
        mean and σ over jobs (population), ``tpr_ci`` / ``fpr_ci`` (95 %
        Wilson interval of that mean at the jobs' effective number of trials,
        :func:`bumperlab.evaluation.intervals.mean_rate_interval`), ``n_jobs``,
        ``share_tpr_below_0_5``, ``worst_jobs``, and ``thesis_tpr_mean``,
        ``thesis_tpr_ci``, ``thesis_fpr_mean``, ``thesis_fpr_ci`` under the
        thesis' occupancy rule; ``decisions`` per sensor and
        ``fused_decisions`` (counts, ``stop_rate_ci``, ``not_clear_rate_ci``,
        Wilson over jobs; also apart for ``empty_scenes``, where a STOP is
        false, and ``rig_scenes``, and ``by_sweep`` per sweep combination); ``jobs_done``, ``jobs_failed``, ``failed_jobs``.
        Only stored numbers enter: no timing, so equal stores give equal bytes.
    """
    (bin_key, edges), = (bins or {None: []}).items()
    failed = {r["job_id"]: r["error"] for r in rows if r.get("error")}
    ok = [r for r in rows if not r.get("error")]
    groups: dict = {}
    decisions: dict = {}
    fused: dict = {}
    empty: set = set()
    combos: dict = {}                   # sweep values -> their order of first appearance
    for r in ok:
        combo = tuple(r.get(k) for k in sweep_keys)
        combos.setdefault(combo, len(combos))
        decisions.setdefault((r["sensor"], r["kind"]), {}).setdefault(combo, {})[
            r["job_id"]] = r["decision"]
        fused.setdefault(combo, {})[r["job_id"]] = r["fused_decision"]
        if r["distance_m"] is None:
            empty.add(r["job_id"])
        if r["item"] is None:
            continue
        b = _bin_of(r.get(bin_key), edges) if bin_key else None
        groups.setdefault((r["sensor"], r["kind"], combo, b, r["item"]), []).append(r)
    out_rows = []
    order = {name: i for i, (name, _k) in enumerate(decisions)}
    for (sensor, kind, combo, b, item) in sorted(groups, key=lambda g: (
            order[g[0]], combos[g[2]], -1 if g[3] is None else g[3], g[4])):
        g = groups[(sensor, kind, combo, b, item)]
        tprs = [x["tpr"] for x in g if x["tpr"] is not None]
        fprs = [x["fpr"] for x in g if x["fpr"] is not None]
        sums = {k: int(sum(x[k] for x in g)) for k in ("tp", "fn", "fp", "tn")}
        dists = [x["distance_m"] for x in g if x["distance_m"] is not None]
        worst = sorted((x for x in g if x["tpr"] is not None), key=lambda x: (x["tpr"], x["job_id"]))
        out_rows.append({
            "sensor": sensor, "kind": kind, "sweep": dict(zip(sweep_keys, combo)),
            "distance_m": round(float(np.mean(dists)), 3) if dists else None,
            "bin": None if b is None else [edges[b], edges[b + 1]],
            "object": item,
            "tpr_mean": _r(np.mean(tprs)) if tprs else None,
            "tpr_std": _r(np.std(tprs)) if tprs else None,
            "fpr_mean": _r(np.mean(fprs)) if fprs else None,
            "fpr_std": _r(np.std(fprs)) if fprs else None,
            "n_scenes": len(g), "n_jobs": len(g), **sums,
            "tpr_ci": _ci(_interval(g, "tpr", "tp", "fn")),
            "fpr_ci": _ci(_interval(g, "fpr", "fp", "tn")),
            "share_tpr_below_0_5": _r(np.mean([t < 0.5 for t in tprs])) if tprs else None,
            "worst_jobs": [x["job_id"] for x in worst[:N_WORST]],
            **_thesis_rule(g),
        })
    done = sorted({r["job_id"] for r in rows})
    return {
        "schema": SUMMARY_SCHEMA, "campaign": campaign, "bin_key": bin_key,
        "sweep_keys": list(sweep_keys),
        "interval": "95 % Wilson interval of the mean over jobs, at their effective number of trials",
        "jobs_total": jobs_total, "jobs_done": len(done), "jobs_failed": len(failed),
        "failed_jobs": [{"job_id": j, "error": failed[j]} for j in sorted(failed)],
        "decisions": {name: _by_sweep(by_combo, empty, sweep_keys, kind=kind)
                      for (name, kind), by_combo in decisions.items()},
        "fused_decisions": _by_sweep(fused, empty, sweep_keys),
        "rows": out_rows,
    }
