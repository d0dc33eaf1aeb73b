"""One self-contained HTML report that works offline (plotly's JavaScript is
embedded once). It reads the files a campaign wrote — ``summary.json``,
``scenes/<name>/results.json``, images and ``view3d.json`` — and never
recomputes a result."""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import numpy as np

from bumperlab.io.atomic import write_text_atomic
from bumperlab.report.charts import plot_html, rates_figure
from bumperlab.report.tables import (OBJECTS, SENSOR_ORDER, distances, format_cell,
                                     table_rows)

_CSS = """
body{font-family:system-ui,sans-serif;margin:2em;max-width:1400px;color:#222}
table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px}
th{background:#eee}td.num{text-align:right;font-variant-numeric:tabular-nums}
img{max-width:320px;margin:2px;border:1px solid #ccc}figure{display:inline-block;margin:4px}
figcaption{font-size:small;color:#555}.scene{border-top:2px solid #888;margin-top:2em}
img.thumb{width:180px}.splits table{display:inline-table;margin-right:1.5em;vertical-align:top}
td{white-space:nowrap}td.wrap{white-space:normal;max-width:50em}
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


def page_head(title: str) -> str:
    """A page's start: styles, the JavaScript error trap, plotly.js (once),
    ``<body>`` and the error box the browser test reads."""
    from plotly.offline import get_plotlyjs

    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
            f"</title><style>{_CSS}</style><script>{_ERROR_TRAP}</script>"
            f"<script>{get_plotlyjs()}</script></head><body>\n"
            '<pre id="js-errors" hidden></pre>')


def data_uri(data: bytes, mime: str = "image/jpeg") -> str:
    """``data:<mime>;base64,...`` of some bytes (an image embedded in the page)."""
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


#: Embedded images are scaled to at most this width (px; shown at 320 px).
EMBED_WIDTH = 480
EMBED_JPEG_QUALITY = 80


def embedded_image(path: Path) -> tuple[bytes, str]:
    """An 8-bit image file as the report embeds it: at most :data:`EMBED_WIDTH`
    px wide, as JPEG or PNG, whichever is smaller (a sparse disparity map
    packs better as PNG).

    Parameters
    ----------
    path : Path
        An 8-bit PNG (grey or BGR).

    Returns
    -------
    (bytes, str)
        The encoded image and its MIME type.
    """
    import cv2

    img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    h, w = img.shape[:2]
    if w > EMBED_WIDTH:
        img = cv2.resize(img, (EMBED_WIDTH, max(1, round(h * EMBED_WIDTH / w))),
                         interpolation=cv2.INTER_AREA)
    _ok, jpg = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, EMBED_JPEG_QUALITY])
    _ok, png = cv2.imencode(".png", img, [cv2.IMWRITE_PNG_COMPRESSION, 9])
    return (jpg.tobytes(), "image/jpeg") if len(jpg) <= len(png) else (png.tobytes(), "image/png")


def _img_tag(path: Path, caption: str) -> str:
    data, mime = embedded_image(path)
    return (f'<figure><img alt="{html.escape(caption)}" src="{data_uri(data, mime)}">'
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


#: Colour and legend text of each point class (view3d.json ``point_classes``).
_CLASS_STYLE = {"item": ("green", "on a test item"),
                "frame": ("royalblue", "on the rig's frame"),
                "scene": ("darkgoldenrod", "on the scene (walls, floor, fixtures)"),
                "free": ("red", "in free space (phantom)")}


#: Marker of each sensor's points (colour says the class).
_SYMBOLS = ("circle", "diamond", "square", "cross", "x")


def _point_groups(s: dict, classes: list) -> list[tuple]:
    """(colour, legend text, points) per class present; matched/unmatched for
    a view3d.json written before points had classes."""
    pts = s["points"]
    if "point_class" in s and classes:
        code = s["point_class"]
        return [(*_CLASS_STYLE.get(c, ("black", c)), [p for p, k in zip(pts, code) if k == n])
                for n, c in enumerate(classes)]
    return [(colour, what, [p for p, m in zip(pts, s["matched"]) if m == want])
            for want, colour, what in ((True, "green", "matched"), (False, "red", "unmatched"))]


def _view3d(view: dict, title: str, div_id: str) -> str:
    import plotly.graph_objects as go

    fig = go.Figure()
    rig = view.get("rig")
    if rig and rig["faces"]:
        # text lists: shorter in the page than plotly's binary float64 arrays
        v = np.round(np.asarray(rig["vertices"], float), 3).T.tolist()
        f = np.asarray(rig["faces"], np.int64).T.tolist()
        fig.add_trace(go.Mesh3d(x=v[0], y=v[1], z=v[2], i=f[0], j=f[1],
                                k=f[2], color="lightgrey", opacity=0.5,
                                name="rig (ground truth)", hoverinfo="skip"))
    classes = view.get("point_classes") or []
    for n, (name, s) in enumerate(view.get("sensors", {}).items()):
        for colour, what, sel in _point_groups(s, classes):
            if not sel:
                continue
            # 1 cm is finer than any sensor here resolves at the rig's distances
            p = np.round(np.asarray(sel, float), 2).T.tolist()
            marker = {"size": 1.5, "color": colour, "symbol": _SYMBOLS[n % len(_SYMBOLS)]}
            fig.add_trace(go.Scatter3d(x=p[0], y=p[1], z=p[2], mode="markers", marker=marker,
                                       name=f"{name}: {what} ({len(sel)})"))
    fig.update_layout(title=title, height=550, scene={"aspectmode": "data"},
                      legend={"itemsizing": "constant"})
    return plot_html(fig, div_id)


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
        FPR table per distance, TPR and FPR against distance per sensor, and per scene
        its bumper decision, 8-bit images (base64) and 3D view. The same
        folder gives the same text.
    """
    d = Path(campaign_dir)
    summary = json.loads((d / "summary.json").read_text())
    parts = [page_head("bumperlab report"),
             "<h1>bumperlab: uniform evaluation of 3D sensors against the test rig</h1>",
             "<p>TPR = Tp/(Tp+Fn), FPR = Fp/(Fp+Tn) from a 0.15 m occupancy grid "
             "(SPEC §7). Thesis values (Tables 3.1–3.4) in brackets.</p>"]
    for metric in ("tpr", "fpr"):
        for dist in distances(summary):
            parts.append(_table_html(summary, metric, dist))
    kind_of = {r["sensor"]: r.get("kind", r["sensor"]) for r in summary["rows"]}
    sensors = sorted(kind_of, key=lambda n: (SENSOR_ORDER.index(kind_of[n])
                                             if kind_of[n] in SENSOR_ORDER else 99, n))
    for k, sensor in enumerate(sensors):     # one figure per sensor, a panel per item
        parts.append(rates_figure([r for r in summary["rows"] if r["sensor"] == sensor],
                                  sensor, f"tpr-vs-distance-{k}"))
    for number, scene_dir in enumerate(sorted((d / "scenes").glob("*"))):
        res_path = scene_dir / "results.json"
        if not res_path.exists():
            continue
        res = json.loads(res_path.read_text())
        parts.append(f'<div class="scene"><h2>{html.escape(res["scenario"]["name"])}</h2>')
        b = res["bumper"]
        near = b["nearest_obstacle_m"]
        parts.append(f"<p>bumper: <b>{b['decision'].upper()}</b>, nearest obstacle "
                     f"{'–' if near is None else f'{near:.2f}'} m</p>")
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
