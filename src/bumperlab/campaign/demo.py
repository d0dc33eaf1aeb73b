"""The built-in reproduction of the thesis' comparison (``bumperlab demo``).

Three scenes, as in the thesis: a corridor with a glossy floor (reflections)
and lamp shadows on the walls, a workshop corner, and an open hall with a
varied background; the paper4 rig at 3, 5 and 7 m; the trinocular sparse-edge
bumper, a Kinect and a TOF camera; ground truth from the 2D lidar and the
reflector. The scenes run on a Dask ``LocalCluster`` (two workers by default,
:func:`bumperlab.campaign.runner.dask_client`), each writing its own folder.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

from bumperlab.campaign.summary import summarise_results
from bumperlab.io.atomic import json_dumps, staged_output, write_text_atomic
from bumperlab.text import printable
from bumperlab.scenario import Scenario, parse_scenario

DEMO_PRESETS = ("corridor", "workshop", "open-hall")
DEMO_DISTANCES = (3.0, 5.0, 7.0)
#: Said under every demo table: these scenes chose defaults, their rates measure nothing.
DEVELOPMENT_SCENES = ("development scenes: the trinocular's defaults were chosen on them; "
                      "rates of record come from the report campaigns (README, Campaigns)")
DEMO_SENSORS = ({"kind": "trinocular", "method": "sparse-edge", "pairs": "both"},
                {"kind": "kinect"}, {"kind": "tof"})


def demo_scenarios(*, quick: bool = False) -> list[Scenario]:
    """The demo's scenarios (validated like any scenario file).

    Parameters
    ----------
    quick : bool
        One scene (the workshop) per distance instead of three.

    Returns
    -------
    list of Scenario
        Presets (outer) by :data:`DEMO_DISTANCES` (inner): 9 scenes, 3 with
        ``quick``; named ``<preset>-<distance>m``, seed ``100·i + distance``
        (i the preset's position), every one with :data:`DEMO_SENSORS` and
        lidar ground truth.
    """
    presets = ("workshop",) if quick else DEMO_PRESETS
    out = []
    for i, preset in enumerate(presets):
        for dist in DEMO_DISTANCES:
            out.append(parse_scenario({
                "version": 1, "name": f"{preset}-{dist:g}m", "seed": 100 * i + int(dist),
                "environment": {"preset": preset}, "rig": {"model": "paper4", "distance_m": dist},
                "sensors": [dict(s) for s in DEMO_SENSORS], "ground_truth": "lidar"},
                source=f"demo:{preset}-{dist:g}m"))
    return out


def scene_folders(names: list[str]) -> list[str]:
    """A folder name under ``scenes/`` for each scenario name, unique and safe.

    A scenario's ``name`` is free text: ``../../x`` or ``/etc`` must not
    write outside the output folder, and two scenarios of one name must not
    share a folder.

    Parameters
    ----------
    names : list of str
        The scenarios' names, in run order.

    Returns
    -------
    list of str
        Each name with every character but letters, digits, ``-``, ``_`` and
        ``.`` replaced by ``_``, no leading dot, at most 64 characters
        (``scene`` if nothing is left); a repeated one gets ``-2``, ``-3``...

    Examples
    --------
    >>> scene_folders(["corridor-3m", "../../x", "corridor-3m", ""])
    ['corridor-3m', '_.._x', 'corridor-3m-2', 'scene']
    """
    out: list[str] = []
    taken: set[str] = set()
    for name in names:
        base = re.sub(r"[^A-Za-z0-9_.-]", "_", name).lstrip(".")[:64] or "scene"
        folder, n = base, 1
        while folder in taken:
            n += 1
            folder = f"{base}-{n}"
        taken.add(folder)
        out.append(folder)
    return out


def _run_scene(scenario_json: str, scene_dir: str) -> dict:
    """Worker: evaluate one scenario and write its artifacts; returns results."""
    from bumperlab.campaign.artifacts import write_scene_artifacts
    from bumperlab.campaign.lifeline import owner_alive
    from bumperlab.pipeline import evaluate

    scenario = Scenario.model_validate_json(scenario_json)
    results, sim, outputs = evaluate(scenario)
    # never into a stage whose owner is gone (it is nobody's output)
    if not owner_alive() or not Path(scene_dir).parent.parent.is_dir():
        raise RuntimeError("the demo this worker ran for has ended")
    write_scene_artifacts(Path(scene_dir), results, sim, outputs)
    return results


def run_demo(out_dir: str | Path, *, quick: bool = False, workers: int | None = None,
             scenarios: list[Scenario] | None = None, console=None) -> dict:
    """Run the demo campaign; writes ``summary.json``, ``report.html`` and
    ``scenes/<name>/`` under ``out_dir`` and prints the tables.

    Parameters
    ----------
    out_dir : str or Path
        Replaced whole on success (:func:`~bumperlab.io.atomic.staged_output`).
    quick : bool
        One scene per distance.
    workers : int, optional
        Dask worker processes (default: up to 2).
    scenarios : list of Scenario, optional
        Run these instead of the built-in ones (tests, custom campaigns).
    console : rich.console.Console, optional
        Where the progress bar and the closing line go (default: stderr); the
        tables are printed to stdout.

    Returns
    -------
    summary : dict
        CONTRACT's ``summary.json`` document.
    """
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    from bumperlab.campaign.runner import dask_client
    from bumperlab.report.html import write_report
    from bumperlab.report.tables import print_tables

    console = console or Console(stderr=True)
    scenarios = scenarios if scenarios is not None else demo_scenarios(quick=quick)
    workers = workers or min(2, os.cpu_count() or 1)
    results = []
    with staged_output(out_dir) as stage:
        folders = scene_folders([sc.name for sc in scenarios])
        jobs = [(sc.model_dump_json(), str(stage / "scenes" / f)) for sc, f in zip(scenarios, folders)]
        with Progress("{task.description}", BarColumn(), MofNCompleteColumn(),
                      TimeElapsedColumn(), console=console) as progress:
            task = progress.add_task("demo scenes", total=len(jobs))
            # workers die with this process (bumperlab.campaign.lifeline)
            with dask_client(workers) as client:
                futures = [client.submit(_run_scene, *job, pure=False) for job in jobs]
                for fut in futures:     # in scene order: the summary does not depend on timing
                    results.append(fut.result())
                    progress.advance(task)
        summary = summarise_results(results)
        write_text_atomic(stage / "summary.json", json_dumps(summary))
        write_report(stage, stage / "report.html")
        # wide enough for six 'mean±σ (thesis)' cells, also when piped
        wide = Console(width=max(Console().width, 150))
        for rule in ("item", "thesis"):
            print_tables(summary, console=wide, rule=rule, caption=DEVELOPMENT_SCENES)
    # the folder is the user's text: no markup, control characters escaped
    shown = printable(str(Path(out_dir)))
    console.print(f"demo: {len(results)} scenes → {shown}/summary.json, {shown}/report.html",
                  markup=False, highlight=False)
    return summary


def load_summary(out_dir: str | Path) -> dict:
    """Read a demo's ``summary.json``.

    Parameters
    ----------
    out_dir : str or Path
        The folder :func:`run_demo` wrote.

    Returns
    -------
    dict
        The summary document, as :func:`run_demo` returned it.
    """
    return json.loads((Path(out_dir) / "summary.json").read_text())
