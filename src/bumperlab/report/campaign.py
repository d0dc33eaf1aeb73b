"""A campaign's ``report.html``: offline, plotly.js embedded once, built from
``summary.json`` and the store's rows and thumbnails (never from a re-run).

Rates are shown to 2 decimals and distances to 0.01 m: a campaign's
intervals are rarely narrower than a few hundredths.
"""

from __future__ import annotations

import html
from pathlib import Path

from bumperlab.evaluation.splits import (MIN_JOBS, job_rates, parameter_columns,
                                         rates_by_parameter)
from bumperlab.io.atomic import write_text_atomic
from bumperlab.report.charts import rates_figure
from bumperlab.report.html import data_uri, page_head

#: Jobs in the table of worst jobs.
N_WORST_SHOWN = 10
#: Characters of a failed job's traceback shown (its end).
TRACEBACK_CHARS = 1500
_E = html.escape


def _rate(v) -> str:
    return "–" if v is None else f"{v:.2f}"


def _ci(ci) -> str:
    return "" if not ci else f"[{ci[0]:.2f}, {ci[1]:.2f}]"


def _value(v) -> str:
    """A parameter's value as the report shows it."""
    if isinstance(v, tuple):
        return f"{v[0]:.2f} to {v[1]:.2f}"
    if isinstance(v, float):
        return f"{v:.2f}"
    return "–" if v is None else str(v)


def _sensors(summary: dict) -> list[str]:
    return list(dict.fromkeys(r["sensor"] for r in summary["rows"]))


def _rates_table(rows: list[dict], sensor: str) -> str:
    """Item × bin: mean TPR over jobs, its interval and the share of jobs below 0.5."""
    bins = list(dict.fromkeys(tuple(r["bin"]) if r["bin"] else None for r in rows))
    head = "".join(f"<th>{_E(f'{b[0]:.2f}–{b[1]:.2f} m' if b else 'all')}</th>" for b in bins)
    body = ""
    for item in sorted({r["object"] for r in rows}):
        cells = ""
        for b in bins:
            r = next((x for x in rows if x["object"] == item
                      and (tuple(x["bin"]) if x["bin"] else None) == b), None)
            if r is None or r["tpr_mean"] is None:
                cells += '<td class="num">–</td>'
                continue
            share = r["share_tpr_below_0_5"]
            cells += (f'<td class="num" title="{r["n_jobs"]} jobs">{r["tpr_mean"]:.2f} '
                      f'{_ci(r["tpr_ci"])} · {share:.0%}</td>')
        body += f"<tr><th>{_E(item)}</th>{cells}</tr>"
    return (f'<table class="campaign-rates"><caption>{_E(sensor)}: mean TPR over jobs '
            f"[95 % interval] · share of jobs with TPR &lt; 0.5</caption>"
            f"<tr><th>item</th>{head}</tr>{body}</table>")


def _decisions_table(summary: dict) -> str:
    """STOP/SLOW/CLEAR counts, scenes with the rig and empty scenes apart."""
    entries = [(name, d) for name, d in summary.get("decisions", {}).items()]
    if summary.get("fused_decisions"):
        entries.append(("fused (STOP if any sensor says STOP)", summary["fused_decisions"]))
    body = ""
    for name, d in entries:
        for key, what in (("rig_scenes", "rig in view"),
                          ("empty_scenes", "empty: every STOP is false")):
            g = d.get(key) or {}
            if not g.get("n_jobs"):
                continue
            body += (f"<tr><th>{_E(name)}</th><td>{what}</td><td class='num'>{g['n_jobs']}</td>"
                     + "".join(f"<td class='num'>{g[k]}</td>" for k in ("stop", "slow", "clear"))
                     + f"<td class='num'>{_rate(g['stop_rate'])} {_ci(g['stop_rate_ci'])}</td>"
                     f"<td class='num'>{_ci(g['not_clear_rate_ci'])}</td></tr>")
    return ("<table class='decisions'><caption>Bumper decisions per job (95 % Wilson "
            "intervals over jobs)</caption><tr><th>sensor</th><th>scenes</th><th>jobs</th>"
            "<th>STOP</th><th>SLOW</th><th>CLEAR</th><th>STOP rate</th>"
            f"<th>not-CLEAR rate</th></tr>{body}</table>")


def _ranking_html(splits: list[dict], sensor: str) -> str:
    """Parameters ranked by the spread of mean TPR over their values, then
    each parameter's values."""
    mine = [s for s in splits if s["sensor"] == sensor]
    if not mine:
        return "<p>No parameter takes two values among this sensor's jobs.</p>"
    rank = ""
    detail = ""
    for e in mine:
        spread = "–" if e["spread"] is None else f"{e['spread']:.2f}"
        low = next((s for s in e["splits"] if s["value"] == e["lowest"]), None)
        high = next((s for s in e["splits"] if s["value"] == e["highest"]), None)
        ends = "".join(f"<td>{_E(_value(s['value']))}: {_rate(s['tpr'])} {_ci(s['tpr_ci'])}</td>"
                       if s else "<td>–</td>" for s in (low, high))
        rank += (f"<tr><th>{_E(e['parameter'])}</th><td class='num'>{spread}</td>{ends}"
                 f"<td>{'yes' if e['separated'] else 'no'}</td></tr>")
        rows = "".join(
            f"<tr><td>{_E(_value(s['value']))}</td><td class='num'>{s['n_jobs']}</td>"
            f"<td class='num'>{_rate(s['tpr'])} {_ci(s['tpr_ci'])}</td>"
            f"<td class='num'>{_rate(s['fpr'])} {_ci(s['fpr_ci'])}</td></tr>"
            for s in e["splits"])
        detail += (f"<table class='split'><caption>{_E(sensor)}: by {_E(e['parameter'])}"
                   "</caption><tr><th>value</th><th>jobs</th><th>mean TPR [95 %]</th>"
                   f"<th>mean FPR [95 %]</th></tr>{rows}</table>")
    return (f"<table class='ranking'><caption>{_E(sensor)}: parameters by how much the "
            f"mean TPR varies across their values (values with fewer than {MIN_JOBS} jobs "
            "do not rank)</caption><tr><th>parameter</th><th>spread</th><th>lowest TPR</th>"
            f"<th>highest TPR</th><th>intervals apart</th></tr>{rank}</table>"
            f"<div class='splits'>{detail}</div>")


def worst_jobs(summary: dict, rows: list[dict], n: int = N_WORST_SHOWN) -> list[dict]:
    """The jobs the summary names as worst, lowest pooled TPR first.

    Parameters
    ----------
    summary : dict
        ``summary.json`` (each row's ``worst_jobs``).
    rows : list of dict
        The store's rows.
    n : int
        Most entries returned.

    Returns
    -------
    list of dict
        Per (job, sensor) named in any row's ``worst_jobs``: ``job_id``,
        ``sensor`` and :func:`~bumperlab.evaluation.splits.job_rates`' entry
        (TPR pooled over the job's items, its worst item); sorted by that TPR,
        then job id.
    """
    rates = job_rates(rows)
    named = dict.fromkeys((j, r["sensor"]) for r in summary["rows"] for j in r["worst_jobs"])
    found = [{"job_id": j, "sensor": s, **rates[(j, s)]} for j, s in named if (j, s) in rates]
    found.sort(key=lambda e: (e["tpr"] is None, e["tpr"] or 0.0, e["job_id"], e["sensor"]))
    return found[:n]


def _thumb(out_dir: Path, job_id: str, name) -> str:
    if not name:
        return "–"
    path = out_dir / "thumbs" / Path(job_id).name / Path(name).name
    if not path.is_file():
        return "–"
    return f'<img class="thumb" alt="{_E(job_id)}" src="{data_uri(path.read_bytes())}">'


def _worst_html(out_dir: Path, summary: dict, rows: list[dict]) -> str:
    params = parameter_columns(rows)
    first = {}
    for r in rows:
        first.setdefault((r["job_id"], r.get("sensor")), r)
    body = ""
    for e in worst_jobs(summary, rows):
        r = first[(e["job_id"], e["sensor"])]
        near = r["nearest_obstacle_m"]
        body += (f"<tr><td>{_E(e['job_id'])}</td><td>{_E(e['sensor'])}</td>"
                 f"<td class='num'>{_rate(e['tpr'])}</td>"
                 f"<td>{_E(str(e['worst_item']))} {_rate(e['worst_item_tpr'])}</td>"
                 f"<td>{_E(str(r['decision']).upper())}"
                 f"{'' if near is None else f', nearest {near:.2f} m'}</td>"
                 + f"<td>{_params_cell(r, params)}</td>"
                 + f"<td>{_thumb(out_dir, e['job_id'], r['thumbnail'])}</td></tr>")
    return ("<table class='worst'><caption>The worst jobs (TPR pooled over the job's items); "
            "re-run one with <code>bumperlab campaign --expand</code> and "
            "<code>bumperlab run</code></caption><tr><th>job</th><th>sensor</th><th>TPR</th>"
            "<th>worst item</th><th>decision</th><th>parameters</th><th>view</th></tr>"
            f"{body}</table>")


def _params_cell(row: dict, params: list[str]) -> str:
    return "<br>".join(f"{_E(p)} = {_E(_value(row.get(p)))}" for p in params)


def _failed_html(summary: dict, rows: list[dict]) -> str:
    failed = summary.get("failed_jobs") or []
    if not failed:
        return "<p>No job failed.</p>"
    params = parameter_columns(rows)
    by_job = {r["job_id"]: r for r in rows if r.get("error")}
    body = ""
    for f in failed:
        r = by_job.get(f["job_id"], {})
        tb = (r.get("traceback") or "")[-TRACEBACK_CHARS:]
        body += (f"<tr><td>{_E(f['job_id'])}</td><td class='wrap'><code>{_E(f['error'])}</code>"
                 + (f"<details><summary>traceback (end)</summary><pre>{_E(tb)}</pre></details>"
                    if tb else "")
                 + f"</td><td>{_params_cell(r, params)}</td></tr>")
    return ("<table class='failed'><tr><th>job</th><th>error</th><th>parameters</th></tr>"
            f"{body}</table>")


def build_campaign_report(out_dir: str | Path, summary: dict, rows: list[dict]) -> str:
    """The campaign report's HTML text (see :func:`write_campaign_report`)."""
    out = Path(out_dir)
    name = str(summary.get("campaign", ""))
    splits = rates_by_parameter(rows)
    parts = [page_head(f"bumperlab campaign {name}"),
             f"<h1>Campaign {_E(name)}</h1>",
             f"<p>{summary.get('jobs_done', 0)} of {summary.get('jobs_total', 0)} jobs stored, "
             f"{summary.get('jobs_failed', 0)} failed. Rows grouped by "
             f"<code>{_E(str(summary.get('bin_key')))}</code>. Intervals: "
             f"{_E(str(summary.get('interval', '')))}.</p>",
             "<h2>TPR and FPR against distance</h2>"]
    for k, sensor in enumerate(_sensors(summary)):
        mine = [r for r in summary["rows"] if r["sensor"] == sensor]
        parts.append(rates_figure(mine, sensor, f"rates-{k}"))
        parts.append(_rates_table(mine, sensor))
    parts += ["<h2>Bumper decisions</h2>", _decisions_table(summary),
              "<h2>What explains the misses</h2>",
              "<p>Per sampled parameter, the mean TPR over the jobs of each value "
              "(categorical parameters) or of each bin of equal numbers of jobs (numeric "
              "ones), items of a job pooled.</p>"]
    parts += [_ranking_html(splits, s) for s in dict.fromkeys(e["sensor"] for e in splits)]
    parts += ["<h2>Worst jobs</h2>", _worst_html(out, summary, rows),
              "<h2>Failed jobs</h2>", _failed_html(summary, rows), "</body></html>"]
    return "\n".join(parts)


def write_campaign_report(out_dir: str | Path, summary: dict, rows: list[dict]) -> Path:
    """Write a campaign's ``report.html`` atomically.

    Parameters
    ----------
    out_dir : str or Path
        The campaign's store (thumbnails under ``thumbs/<job_id>/``).
    summary : dict
        Its ``summary.json`` (:func:`bumperlab.campaign.summary.summarise_campaign`).
    rows : list of dict
        Its rows (:func:`bumperlab.campaign.store.read_rows`).

    Returns
    -------
    Path
        ``out_dir/report.html``: charts of TPR and FPR against distance per
        sensor, the decisions, rates split by parameter, the worst jobs with
        their thumbnails, the failed jobs. Equal inputs give equal bytes.
    """
    return write_text_atomic(Path(out_dir) / "report.html",
                             build_campaign_report(out_dir, summary, rows))
