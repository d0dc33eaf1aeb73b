"""One self-contained HTML report that works offline (plotly's JavaScript is
embedded once). It reads the files a campaign wrote — ``summary.json``,
``scenes/<name>/results.json``, images and ``view3d.json`` — and never
recomputes a result."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

from bumperlab.io.atomic import write_text_atomic
from bumperlab.report.tables import OBJECTS, distances, format_cell, table_rows

_CSS = """
body{font-family:system-ui,sans-serif;margin:2em;max-width:1400px;color:#222}
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px}
th{background:#eee}td.num{text-align:right;font-variant-numeric:tabular-nums}
img{max-width:320px;margin:2px;border:1px solid #ccc}figure{display:inline-block;margin:4px}
figcaption{font-size:small;color:#555}.scene{border-top:2px solid #888;margin-top:2em}
"""


# Any JavaScript error is written into the page, so a headless browser's DOM
# dump shows it (the browser test asserts there is none).
_ERROR_TRAP = """window.addEventListener('error', function (e) {
  var el = document.getElementById('js-errors');
  var msg = (e.message || 'error') + '\\n';
  if (el) { el.hidden = false; el.textContent += msg; } else { window.__early = (window.__early || '') + msg; }
});
document.addEventListener('DOMContentLoaded', function () {
  if (window.__early) { var el = document.getElementById('js-errors'); el.hidden = false; el.textContent += window.__early; }
});"""


def _img_tag(path: Path, caption: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def _table_html(summary: dict, metric: str, dist: float) -> str:
    head = "".join(f"<th>{o}</th>" for o in OBJECTS)
    body = ""
    for row in table_rows(summary, metric, dist):
        cells = "".join(f'<td class="num">{html.escape(format_cell(row["cells"][o]))}</td>'
                        for o in OBJECTS)
        body += f"<tr><th>{html.escape(row['sensor'])}</th>{cells}</tr>"
    title = f"{metric.upper()} at {dist:g} m (mean±σ over scenes; thesis in brackets)"
    return (f'<table class="rates" data-metric="{metric}" data-distance="{dist:g}">'
            f"<caption>{title}</caption><tr><th>sensor</th>{head}</tr>{body}</table>")


def _plot_html(fig, div_id: str) -> str:
    """A figure's ``<div>`` and script, plotly.js left out (the page embeds it
    once).

    Plotly names the div with a random UUID unless told; a fixed ``div_id``
    keeps the same campaign's report the same bytes.
    """
    return fig.to_html(full_html=False, include_plotlyjs=False, div_id=div_id)


def _tpr_vs_distance(summary: dict) -> str:
    import plotly.graph_objects as go

    fig = go.Figure()
    series: dict = {}
    for r in summary["rows"]:
        if r["tpr_mean"] is not None:
            series.setdefault((r["sensor"], r["object"]), []).append((r["distance_m"],
                                                                      r["tpr_mean"]))
    for (sensor, obj), pts in sorted(series.items()):
        pts.sort()
        fig.add_trace(go.Scatter(x=[p[0] for p in pts], y=[p[1] for p in pts],
                                 mode="lines+markers", name=f"{sensor} {obj}"))
    fig.update_layout(title="TPR against distance, per sensor and item",
                      xaxis_title="distance (m)", yaxis_title="TPR", yaxis_range=[0, 1.05],
                      height=450)
    return _plot_html(fig, "tpr-vs-distance")


def _view3d(view: dict, title: str, div_id: str) -> str:
    import plotly.graph_objects as go

    fig = go.Figure()
    rig = view.get("rig")
    if rig and rig["faces"]:
        v = rig["vertices"]
        f = rig["faces"]
        fig.add_trace(go.Mesh3d(x=[p[0] for p in v], y=[p[1] for p in v], z=[p[2] for p in v],
                                i=[t[0] for t in f], j=[t[1] for t in f], k=[t[2] for t in f],
                                color="lightgrey", opacity=0.5, name="rig (ground truth)"))
    for name, s in view.get("sensors", {}).items():
        pts, flag = s["points"], s["matched"]
        for want, colour, what in ((True, "green", "true positive"), (False, "red", "false")):
            sel = [p for p, m in zip(pts, flag) if m == want]
            fig.add_trace(go.Scatter3d(x=[p[0] for p in sel], y=[p[1] for p in sel],
                                       z=[p[2] for p in sel], mode="markers",
                                       marker={"size": 1.5, "color": colour},
                                       name=f"{name}: {what} ({len(sel)})"))
    fig.update_layout(title=title, height=550, scene={"aspectmode": "data"})
    return _plot_html(fig, div_id)


def build_report(campaign_dir: str | Path) -> str:
    """The report's HTML text for a campaign folder.

    Parameters
    ----------
    campaign_dir : str or Path
        Holds ``summary.json`` and ``scenes/<name>/results.json`` (plus each
        sensor's PNG images and an optional ``view3d.json``); scene folders
        without ``results.json`` are skipped.

    Returns
    -------
    str
        One self-contained HTML page: plotly.js embedded once, the TPR and
        FPR table per distance, the TPR-against-distance plot, and per scene
        its bumper decision, 8-bit images (base64) and 3D view. The same
        folder gives the same text.
    """
    from plotly.offline import get_plotlyjs

    d = Path(campaign_dir)
    summary = json.loads((d / "summary.json").read_text())
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>bumperlab report"
             f"</title><style>{_CSS}</style><script>{_ERROR_TRAP}</script>"
             f"<script>{get_plotlyjs()}</script></head><body>",
             '<pre id="js-errors" hidden></pre>',
             "<h1>bumperlab: uniform evaluation of 3D sensors against the test rig</h1>",
             "<p>TPR = Tp/(Tp+Fn), FPR = Fp/(Fp+Tn) from a 0.15 m occupancy grid "
             "(SPEC §7). Thesis values (Tables 3.1–3.4) in brackets.</p>"]
    for metric in ("tpr", "fpr"):
        for dist in distances(summary):
            parts.append(_table_html(summary, metric, dist))
    parts.append(_tpr_vs_distance(summary))
    for number, scene_dir in enumerate(sorted((d / "scenes").glob("*"))):
        res_path = scene_dir / "results.json"
        if not res_path.exists():
            continue
        res = json.loads(res_path.read_text())
        parts.append(f'<div class="scene"><h2>{html.escape(res["scenario"]["name"])}</h2>')
        b = res["bumper"]
        parts.append(f"<p>bumper: <b>{b['decision'].upper()}</b>, nearest obstacle "
                     f"{b['nearest_obstacle_m']} m</p>")
        for name, s in res["sensors"].items():
            # 8-bit camera/IR/amplitude images and the false-colour previews;
            # the 16-bit depth and disparity PNGs are for programs, not eyes.
            imgs = [p for p in sorted((scene_dir / name).glob("*.png"))
                    if p.stem not in ("depth", "disparity", "disparity_lr", "disparity_ul")]
            imgs += sorted((scene_dir / name / "preview").glob("*.png"))
            parts.append(f"<h3>{html.escape(name)} ({s['kind']}): {s['points']} points, "
                         f"bumper {s['bumper']['decision'].upper()}</h3>")
            parts.append("".join(_img_tag(p, f"{name}/{p.relative_to(scene_dir / name)}")
                                 for p in imgs))
        view_path = scene_dir / "view3d.json"
        if view_path.exists():
            # The scene's place in the sorted folder list keeps ids unique
            # whatever characters its name holds.
            parts.append(_view3d(json.loads(view_path.read_text()),
                                 f"{res['scenario']['name']}: points and rig",
                                 f"view3d-{number}"))
        parts.append("</div>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write_report(campaign_dir: str | Path, path: str | Path) -> Path:
    """Write :func:`build_report` to ``path`` atomically.

    Parameters
    ----------
    campaign_dir : str or Path
        As in :func:`build_report`.
    path : str or Path
        The HTML file to write (replaced whole or not at all).

    Returns
    -------
    Path
        The file written.
    """
    return write_text_atomic(path, build_report(campaign_dir))
