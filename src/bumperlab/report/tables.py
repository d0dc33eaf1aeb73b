"""The demo's tables: TPR and FPR per sensor, object and distance, mean ± σ
over scenes, beside the thesis' numbers. Reads a summary; never recomputes."""

from __future__ import annotations

from bumperlab.report.thesis import OBJECTS, thesis_value

SENSOR_ORDER = ("trinocular", "stereo", "kinect", "tof", "lidar2d")


def table_rows(summary: dict, metric: str, distance_m: float, objects=OBJECTS,
               rule: str = "item") -> list[dict]:
    """One table: a row per sensor, a cell per object.

    Parameters
    ----------
    summary : dict
        A campaign's ``summary.json``: ``rows`` of ``sensor``, ``kind``,
        ``object``, ``distance_m`` and ``<metric>_mean`` / ``<metric>_std``.
    metric : {"tpr", "fpr"}
    distance_m : float
        Rows at exactly this distance (metres) are used.
    objects : sequence of str
        Columns (default A–F).
    rule : {"item", "thesis"}
        The occupancy rule: ``item`` reads ``<metric>_mean``, ``thesis``
        ``thesis_<metric>_mean`` (None where the summary has none).

    Returns
    -------
    rows : list of dict
        ``{"sensor": name, "cells": {obj: {"mean", "std", "thesis"}}}``,
        sensors ordered by kind (:data:`SENSOR_ORDER`, others last) then
        name; ``mean``/``std`` None where the summary has no row, ``thesis``
        :func:`~bumperlab.report.thesis.thesis_value` for the sensor's kind.
    """
    by, kind_of = {}, {}
    for r in summary["rows"]:
        if r["distance_m"] == distance_m:
            by.setdefault(r["sensor"], {})[r["object"]] = r
            kind_of[r["sensor"]] = r.get("kind", r["sensor"])
    def order(name):
        kind = kind_of[name]
        return (SENSOR_ORDER.index(kind) if kind in SENSOR_ORDER else 99, name)

    rows = []
    for name in sorted(by, key=order):
        cells = {}
        for obj in objects:
            r = by[name].get(obj)
            p = "" if rule == "item" else "thesis_"
            cells[obj] = {"mean": None if r is None else r.get(f"{p}{metric}_mean"),
                          "std": None if r is None else r.get(f"{p}{metric}_std"),
                          "thesis": thesis_value(metric, distance_m, kind_of[name], obj)}
        rows.append({"sensor": name, "cells": cells})
    return rows


def distances(summary: dict) -> list[float]:
    """The distances a summary holds rows for.

    Parameters
    ----------
    summary : dict
        A campaign's ``summary.json`` (its ``rows``' ``distance_m``).

    Returns
    -------
    list of float
        Each distance once, metres, ascending.
    """
    return sorted({r["distance_m"] for r in summary["rows"]})


def format_cell(cell: dict) -> str:
    """One table cell as text.

    Parameters
    ----------
    cell : dict
        ``mean``, ``std`` and ``thesis``, floats or None (:func:`table_rows`).

    Returns
    -------
    str
        ``"0.83±0.05 (0.83)"``: mean±σ to two decimals (``–`` when ``mean``
        is None), then the thesis value in brackets when there is one.
    """
    m = "–" if cell["mean"] is None else f"{cell['mean']:.2f}±{cell['std']:.2f}"
    t = "" if cell["thesis"] is None else f" ({cell['thesis']:.2f})"
    return m + t


def print_tables(summary: dict, *, console=None, rule: str = "item",
                 caption: str | None = None) -> None:
    """Print every table with rich (thesis values in brackets).

    Parameters
    ----------
    summary : dict
        A campaign's ``summary.json``.
    console : rich.console.Console, optional
        Where to print (default a new Console on standard output); one
        table per metric (TPR, FPR) and distance.
    rule : {"item", "thesis"}
        The occupancy rule the cells follow (:func:`table_rows`).
    caption : str, optional
        Printed under every table.
    """
    from rich.console import Console
    from rich.table import Table

    console = console or Console()
    for metric in ("tpr", "fpr"):
        for dist in distances(summary):
            t = Table(title=f"{metric.upper()} at {dist:g} m — mean±σ over scenes (thesis), "
                            f"occupancy rule: {rule}", caption=caption)
            t.add_column("sensor")
            for obj in OBJECTS:
                t.add_column(obj, justify="right")
            for row in table_rows(summary, metric, dist, rule=rule):
                t.add_row(row["sensor"], *[format_cell(row["cells"][o]) for o in OBJECTS])
            console.print(t)
