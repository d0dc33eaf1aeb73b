"""``bumperlab drive``: run a drive and write ``drive.json`` and ``drive.html``.

``drive.json`` holds no timing, so the same scenario gives the same bytes;
the CPU times go to the caller (the CLI prints frames per second).
"""

from __future__ import annotations

from pathlib import Path

from bumperlab.drive.loop import DriveRun, drive
from bumperlab.drive.player import player_html
from bumperlab.errors import InputError
from bumperlab.io.atomic import json_dumps, staged_output, write_text_atomic
from bumperlab.io.outputs import write_resolved_scenario
from bumperlab.scenario import load_scenario


def _progress():
    """A rich progress bar over the frames on stderr (off when it is no terminal)."""
    import sys

    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)

    return Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), TimeRemainingColumn(), console=Console(stderr=True),
                    transient=True, disable=not sys.stderr.isatty())


def run_drive(scenario_path: str | Path, out_dir: str | Path) -> DriveRun:
    """``bumperlab drive SCENARIO.yaml --out DIR``.

    Parameters
    ----------
    scenario_path : str or Path
        A scenario with a ``motion`` block.
    out_dir : str or Path
        Written atomically (:func:`~bumperlab.io.atomic.staged_output`):
        ``drive.json``, ``drive.html``, ``scenario.resolved.yaml``.

    Returns
    -------
    DriveRun

    Raises
    ------
    InputError
        The scenario is invalid or has no ``motion`` block (nothing written).
    """
    scenario = load_scenario(scenario_path)
    if scenario.motion is None:
        raise InputError(f"{scenario_path}: motion: required key is missing: a drive needs a "
                         "'motion' block (speed_mps and duration_s or until: stop)")
    with staged_output(out_dir) as stage, _progress() as progress:
        try:
            run = drive(scenario, progress)
        except InputError as exc:
            raise type(exc)(f"{scenario_path}: {exc}") from None
        write_text_atomic(stage / "drive.json", json_dumps(run.document))
        write_text_atomic(stage / "drive.html", player_html(run))
        write_resolved_scenario(stage, scenario)
    return run
