"""``drive.html``: a frame-by-frame player and the drive's curves, offline.

Per frame a small JPEG of the first camera (Left, or a depth image), the
obstacle points in the detection volume seen from above, and the fused
decision; below, speed and distances against time (plotly, embedded once by
:func:`bumperlab.report.html.page_head`). Fixed div ids and deterministic
JPEGs: the same drive gives the same page.
"""

from __future__ import annotations

import html
import json

import numpy as np

from bumperlab.report.charts import plot_html
from bumperlab.report.html import data_uri, page_head

#: Width of a frame's thumbnail, px, and its JPEG quality: ~4 kB a frame.
THUMB_WIDTH = 200
THUMB_QUALITY = 70


def thumbnail(image) -> str:
    """A data URI of an image (uint8 grey, or 0–1 float) as a small JPEG; '' for none."""
    import cv2

    if image is None:
        return ""
    img = np.asarray(image)
    if img.dtype != np.uint8:
        img = (np.clip(img, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    h, w = img.shape[:2]
    small = cv2.resize(img, (THUMB_WIDTH, max(1, round(h * THUMB_WIDTH / w))),
                       interpolation=cv2.INTER_AREA)
    _ok, jpg = cv2.imencode(".jpg", small, [cv2.IMWRITE_JPEG_QUALITY, THUMB_QUALITY])
    return data_uri(jpg.tobytes())


def curves_html(document: dict) -> str:
    """Speed (m/s) and the nearest obstacle, raw, filtered and true (m),
    against time (s): one plotly figure, two rows."""
    import plotly.graph_objects as go
    from plotly.subplots import make_subplots

    frames = document["frames"]
    t = [f["t_s"] for f in frames]
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                        subplot_titles=("speed (m/s)", "nearest obstacle ahead (m)"))
    fig.add_trace(go.Scatter(x=t, y=[f["speed_mps"] for f in frames], name="speed"),
                  row=1, col=1)
    for key, name in (("truth_nearest_m", "truth (rig)"),
                      ("nearest_obstacle_raw_m", "bumper, single frame"),
                      ("nearest_obstacle_m", "bumper, filtered")):
        fig.add_trace(go.Scatter(x=t, y=[f[key] for f in frames], name=name,
                                 mode="lines+markers", marker={"size": 3}), row=2, col=1)
    fig.update_xaxes(title_text="time (s)", row=2, col=1)
    fig.update_layout(height=520, margin={"l": 50, "r": 10, "t": 40, "b": 40})
    return plot_html(fig, "drive-curves")


_PLAYER_JS = """
(function(){
var D=JSON.parse(document.getElementById('frames-data').textContent),F=D.frames;
var s=document.getElementById('slider'),img=document.getElementById('thumb'),
    c=document.getElementById('top'),info=document.getElementById('info'),timer=null;
var colour={stop:'#c00',slow:'#d80',clear:'#080'};
function show(k){var f=F[k];s.value=k;img.src=f.image||'';
 info.innerHTML='frame '+k+' &middot; t = '+f.t+' s &middot; x = '+f.x+' m &middot; '+
  '<b style="color:'+colour[f.d]+'">'+f.d.toUpperCase()+'</b>';
 var g=c.getContext('2d'),W=c.width,H=c.height,m=H/D.range;g.clearRect(0,0,W,H);
 g.strokeStyle='#999';g.strokeRect(W/2-D.half*m,0,2*D.half*m,H);
 g.fillStyle=colour[f.d];
 for(var i=0;i<f.p.length;i++){g.fillRect(W/2-f.p[i][1]*m-1,H-f.p[i][0]*m-1,2,2);}}
s.max=F.length-1;s.oninput=function(){show(+s.value);};
document.getElementById('play').onclick=function(){
 if(timer){clearInterval(timer);timer=null;return;}
 timer=setInterval(function(){var k=+s.value+1;if(k>=F.length){clearInterval(timer);timer=null;return;}show(k);},1000/D.rate);};
show(0);})();
"""


def player_html(run) -> str:
    """The whole ``drive.html`` page of a :class:`~bumperlab.drive.loop.DriveRun`."""
    doc = run.document
    sensors = doc["drive"]["sensors"]
    reach = 2.0 * max([s["stopping_distance_m"] for s in sensors.values()] + [1.0])
    frames = [{"t": f["t_s"], "x": f["x_m"], "d": p["decision"], "p": p["points"],
               "image": thumbnail(p["image"])} for f, p in zip(doc["frames"], run.player)]
    data = {"frames": frames, "range": round(reach, 2), "rate": doc["drive"]["frame_rate_hz"],
            "half": 0.5 * doc["drive"]["path_width_m"]}
    res = doc["result"]
    summary = ", ".join(f"{k}: {html.escape(json.dumps(v))}" for k, v in res.items())
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    title = f"drive: {doc['scenario']['name']}"
    return (page_head(title) + f"<h1>{html.escape(title)}</h1><p>{summary}</p>"
            '<div><button id="play">play / pause</button> '
            '<input id="slider" type="range" min="0" value="0" style="width:60%">'
            '<p id="info"></p></div>'
            '<div><img id="thumb" alt="first camera" style="width:400px;max-width:400px">'
            '<canvas id="top" width="200" height="400" style="border:1px solid #ccc" '
            'title="obstacle points in the detection volume, from above: x up, y left">'
            "</canvas></div>"
            f'<script type="application/json" id="frames-data">{payload}</script>'
            f"<script>{_PLAYER_JS}</script>" + curves_html(doc) + "</body></html>\n")
