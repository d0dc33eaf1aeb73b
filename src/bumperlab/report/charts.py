"""The reports' charts: TPR and FPR against distance, one figure per sensor,
one small panel per item, each rate with its 95 % interval band where known."""

from __future__ import annotations

import math

#: Panels per row of a sensor's figure.
PANELS_PER_ROW = 5
_TPR = ("TPR", "rgb(31,119,180)", "rgba(31,119,180,0.2)")
_FPR = ("FPR", "rgb(214,39,40)", "rgba(214,39,40,0.15)")


def plot_html(fig, div_id: str) -> str:
    """A figure's ``<div>`` and script, plotly.js left out (the page embeds it
    once).

    Plotly names the div with a random UUID unless told; a fixed ``div_id``
    keeps the same campaign's report the same bytes.
    """
    return fig.to_html(full_html=False, include_plotlyjs=False, div_id=div_id)


def _r2(v):
    return None if v is None else round(float(v), 2)


def _bin_text(row: dict) -> str:
    b = row.get("bin")
    return f"{b[0]:.2f}–{b[1]:.2f} m" if b else f"{row['distance_m']:.2f} m"


def _series(rows: list[dict], rate: str) -> tuple:
    """x (mean distance, m), y, lower and upper bounds and hover text of one rate."""
    pts = sorted((r for r in rows if r[f"{rate}_mean"] is not None and r["distance_m"] is not None),
                 key=lambda r: r["distance_m"])
    x = [round(r["distance_m"], 2) for r in pts]
    y = [_r2(r[f"{rate}_mean"]) for r in pts]
    ci = [r.get(f"{rate}_ci") or [None, None] for r in pts]
    text = []
    for r, c in zip(pts, ci):
        bounds = f" [{c[0]:.2f}, {c[1]:.2f}]" if c[0] is not None else ""
        std = (f" ±{r[f'{rate}_std']:.2f}" if not bounds and r.get(f"{rate}_std") is not None
               else "")
        share = (f"; {r['share_tpr_below_0_5']:.0%} of jobs below 0.5"
                 if rate == "tpr" and r.get("share_tpr_below_0_5") is not None else "")
        n = f"{r['n_jobs']} jobs" if "n_jobs" in r else f"{r.get('n_scenes', '?')} scenes"
        text.append(f"{r['object']} {_bin_text(r)}: {rate.upper()} {r[f'{rate}_mean']:.2f}"
                    f"{bounds}{std}, {n}{share}")
    return x, y, [_r2(c[0]) for c in ci], [_r2(c[1]) for c in ci], text


def rates_figure(rows: list[dict], sensor: str, div_id: str) -> str:
    """One sensor's TPR and FPR against distance, a panel per item.

    Parameters
    ----------
    rows : list of dict
        ``summary.json`` rows of this sensor: ``object``, ``distance_m``,
        ``tpr_mean``, ``fpr_mean``, and where a campaign gives them
        ``tpr_ci``, ``fpr_ci`` (drawn as bands), ``n_jobs``, ``bin``.
    sensor : str
        Named in the title.
    div_id : str
        The chart's fixed ``<div>`` id.

    Returns
    -------
    str
        The figure's HTML (plotly.js not included): a line with markers per
        rate at the rows' (mean) distances, m, its 95 % interval as a band.
    """
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    items = sorted({r["object"] for r in rows})
    cols = min(PANELS_PER_ROW, max(1, len(items)))
    nrows = max(1, math.ceil(len(items) / cols))
    fig = make_subplots(rows=nrows, cols=cols, subplot_titles=items, shared_xaxes=True,
                        shared_yaxes=True, horizontal_spacing=0.03,
                        vertical_spacing=0.12 if nrows > 1 else 0.1)
    for n, item in enumerate(items):
        at = {"row": n // cols + 1, "col": n % cols + 1}
        mine = [r for r in rows if r["object"] == item]
        for rate, (name, line, band) in (("tpr", _TPR), ("fpr", _FPR)):
            x, y, lo, hi, text = _series(mine, rate)
            keep = [k for k in range(len(x)) if lo[k] is not None]
            if keep:
                fig.add_trace(go.Scatter(
                    x=[x[k] for k in keep] + [x[k] for k in reversed(keep)],
                    y=[hi[k] for k in keep] + [lo[k] for k in reversed(keep)],
                    fill="toself", fillcolor=band, line={"width": 0}, hoverinfo="skip",
                    showlegend=False, mode="lines"), **at)
            fig.add_trace(go.Scatter(x=x, y=y, text=text, hoverinfo="text", mode="lines+markers",
                                     line={"color": line, "width": 1.5}, marker={"size": 5},
                                     name=name + (" (band: 95 % interval)" if keep else ""),
                                     legendgroup=name,
                                     showlegend=n == 0), **at)
    fig.update_yaxes(range=[0, 1.02], dtick=0.25)
    fig.update_xaxes(title_text="distance (m)", row=nrows)
    # the legend below the panels, clear of the title and of plotly's tool bar
    fig.update_layout(title={"text": f"{sensor}: TPR and FPR against distance", "x": 0.01},
                      height=170 * nrows + 140, margin={"l": 40, "r": 10, "t": 70, "b": 75},
                      legend={"orientation": "h", "yref": "container", "y": 0.0,
                              "yanchor": "bottom", "x": 0.5, "xanchor": "center"},
                      font={"size": 11})
    return plot_html(fig, div_id)
