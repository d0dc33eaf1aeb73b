"""Commands on scenarios and campaigns: render, detect, run, drive, demo, campaign, bench, rigs, validate."""

from __future__ import annotations

import json
import signal
from pathlib import Path
from typing import Optional

import typer

from bumperlab.cli.app import OutOpt, ScenarioArg, _guard, _Terminated, app
from bumperlab.errors import InputError
from bumperlab.text import printable


def _write(step, scenario: Path, out: Path):
    """Check that ``out`` can be written, then run ``step(scenario, out)``."""
    from bumperlab.io.outdir import check_out_dir

    _guard(check_out_dir, out)
    return _guard(step, scenario, out)


@app.command()
def render(scenario: Path = ScenarioArg, out: Path = OutOpt):
    """Render what each sensor captures, before any processing.\f

    ``scenario`` and ``out`` as :data:`ScenarioArg` and :data:`OutOpt`.
    """
    from bumperlab import pipeline

    _write(pipeline.render, scenario, out)
    typer.echo(f"rendered {printable(str(scenario))} → {printable(str(out))}/", err=True)


@app.command()
def detect(scenario: Path = ScenarioArg, out: Path = OutOpt):
    """Render, then detect obstacle points (floor removed) and disparity maps.\f

    ``scenario`` and ``out`` as :data:`ScenarioArg` and :data:`OutOpt`.
    """
    from bumperlab import pipeline

    _write(pipeline.detect, scenario, out)
    typer.echo(f"detected {printable(str(scenario))} → {printable(str(out))}/", err=True)


@app.command()
def run(scenario: Path = ScenarioArg, out: Path = OutOpt):
    """Evaluate every sensor against the ground truth; writes results.json.\f

    ``scenario`` and ``out`` as :data:`ScenarioArg` and :data:`OutOpt`.

    Prints a TPR / FPR table per sensor and the bumper's decision (stderr).
    """
    from bumperlab import pipeline

    results = _write(pipeline.run, scenario, out)
    _guard(_print_results, results)
    b = results["bumper"]
    typer.echo(f"{printable(str(scenario))}: bumper {b['decision'].upper()}"
               f"; results in {printable(str(out))}/results.json", err=True)


@app.command()
def drive(scenario: Path = ScenarioArg, out: Path = OutOpt):
    """Drive the truck through the scenario (its motion block); writes drive.json
    and drive.html.\f

    ``scenario`` and ``out`` as :data:`ScenarioArg` and :data:`OutOpt`.
    Prints the result and the CPU time per frame (stderr).
    """
    from bumperlab.drive import run_drive

    run = _write(run_drive, scenario, out)
    r, n = run.document["result"], max(1, run.document["result"]["frames"])
    cpu = run.cpu_s["render"] + run.cpu_s["bumper"]
    stop = "no stop" if r["stop_x_m"] is None else f"stopped at x = {r['stop_x_m']:.2f} m"
    clearance = "" if r["clearance_m"] is None else f", clearance {r['clearance_m']:.2f} m"
    typer.echo(f"{printable(str(scenario))}: {r['frames']} frames, {stop}{clearance}, "
               f"contact {'YES' if r['contact'] else 'no'}; CPU {1e3 * run.cpu_s['render'] / n:.0f}"
               f" ms render + {1e3 * run.cpu_s['bumper'] / n:.0f} ms bumper a frame "
               f"({n / max(cpu, 1e-9):.2f} frames/s); {printable(str(out))}/drive.json", err=True)


def _print_results(results: dict) -> None:
    """Per sensor: points, decision and TPR/FPR per item (from results.json).

    The scenario's name is the user's text: printed as text (no rich markup,
    control characters escaped), as every user string the CLI prints.
    """
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text

    items = sorted({o for s in results["sensors"].values() for o in s["objects"]})
    t = Table(title=Text(f"{printable(results['scenario']['name'])}: TPR / FPR per item"))
    for col in ("sensor", "points", "bumper", *items):
        t.add_column(col, justify="left" if col in ("sensor", "bumper") else "right")

    def cell(row):
        f = lambda v: "–" if v is None else f"{v:.2f}"  # noqa: E731
        return f"{f(row['tpr'])}/{f(row['fpr'])}"

    for name, s in results["sensors"].items():
        t.add_row(Text(f"{printable(name)} ({s['kind']})"), str(s["points"]),
                  s["bumper"]["decision"].upper(),
                  *[cell(s["objects"][o]) if o in s["objects"] else "" for o in items])
    Console(stderr=True, width=200).print(t)


@app.command()
def demo(out: Path = typer.Option(Path("out/demo"), "--out", help="Output folder.",
                                  metavar="DIR"),
         quick: bool = typer.Option(False, "--quick", help="One scene per distance (fast).")):
    """The thesis' comparison: three scenes at 3, 5, 7 m; tables and a report.\f

    Parameters
    ----------
    out : Path
        ``--out``, default ``out/demo``.
    quick : bool
        ``--quick``: one scene per distance.
    """
    from bumperlab.campaign.demo import run_demo
    from bumperlab.io.outdir import check_out_dir

    _guard(check_out_dir, out)
    _guard(run_demo, out, quick=quick)


def _campaign(campaign_file, out, workers, scheduler, expand, summarize):
    """The ``campaign`` command's work (its checks of the options first)."""
    from bumperlab.campaign import runner
    from bumperlab.campaign.spec import expanded_yaml, load_campaign

    if summarize is not None:
        if campaign_file is not None or expand:
            raise InputError("campaign: --summarize DIR takes no campaign file and no --expand")
        s = runner.summarize(summarize)
        typer.echo(f"campaign {printable(s['campaign'])}: summary of {s['jobs_done']} jobs → "
                   f"{printable(str(summarize))}/summary.json", err=True)
        return
    if campaign_file is None:
        raise InputError("campaign: give a campaign file (CAMPAIGN.yaml), or --summarize DIR")
    if expand:
        _campaign_, jobs = load_campaign(campaign_file)
        typer.echo(expanded_yaml(jobs), nl=False)
        return
    if out is None:
        raise InputError("campaign: --out DIR is required to run a campaign")
    try:
        runner.run_campaign(campaign_file, out, workers=workers, scheduler=scheduler)
    except (KeyboardInterrupt, _Terminated) as exc:
        how, code = (("interrupted", 130) if isinstance(exc, KeyboardInterrupt)
                     else ("terminated", 128 + signal.SIGTERM))
        typer.echo(f"bumperlab: {how}; the finished jobs are stored in {printable(str(out))}"
                   "; run the same command again to resume", err=True)
        raise typer.Exit(code) from None


@app.command()
def campaign(campaign_file: Optional[Path] = typer.Argument(
                 None, help="Campaign file (YAML, CONTRACT 1.1).", show_default=False,
                 metavar="CAMPAIGN.yaml"),
             out: Optional[Path] = typer.Option(
                 None, "--out", help="The campaign's store; a rerun resumes it.", metavar="DIR"),
             workers: Optional[int] = typer.Option(
                 None, "--workers", min=1, help="Local Dask worker processes (default: cores)."),
             scheduler: Optional[str] = typer.Option(
                 None, "--scheduler", help="Run on this Dask scheduler instead.",
                 metavar="tcp://HOST:PORT"),
             expand: bool = typer.Option(False, "--expand",
                                         help="Print the jobs as scenario YAML documents."),
             summarize: Optional[Path] = typer.Option(
                 None, "--summarize", help="Rebuild summary and report from a store.",
                 metavar="DIR")):
    """Many scenes on Dask: resumable store, summary with 95 % intervals, report.\f

    Parameters
    ----------
    campaign_file : Path, optional
        The campaign (not with ``--summarize``).
    out, workers, scheduler, expand, summarize
        The options, as their help says.
    """
    _guard(_campaign, campaign_file, out, workers, scheduler, expand, summarize)


@app.command()
def bench(as_json: bool = typer.Option(False, "--json", help="Print JSON."),
          campaign: bool = typer.Option(False, "--campaign",
                                        help="Time 20 campaign jobs on 1 and on 2 workers.")):
    """Benchmarks: one trinocular frame against cv2.StereoBM, rendering, sensors.\f

    Parameters
    ----------
    as_json : bool
        ``--json``: print :func:`~bumperlab.campaign.bench.run_bench`'s JSON
        instead of ``key: value`` lines.
    campaign : bool
        ``--campaign``: :func:`~bumperlab.campaign.bench_campaign.bench_campaign` instead.
    """
    if campaign:
        from bumperlab.campaign.bench_campaign import bench_campaign as run_bench
    else:
        from bumperlab.campaign.bench import run_bench

    res = _guard(run_bench)
    typer.echo(json.dumps(res, indent=2) if as_json else
               "\n".join(f"{k}: {v}" for k, v in res.items()))


@app.command()
def rigs():
    """The test rigs and the standards' test pieces side by side (thesis Table 2.3)."""
    from bumperlab.rig.table import format_rig_table

    typer.echo(_guard(format_rig_table))


@app.command()
def validate(scenario: Path = ScenarioArg):
    """Check a scenario file and print it with every default filled in.\f

    Parameters
    ----------
    scenario : Path
        The scenario file; the resolved YAML goes to stdout.
    """
    import yaml

    from bumperlab.scenario import load_scenario, resolved_dict

    sc = _guard(load_scenario, scenario)
    typer.echo(yaml.safe_dump(resolved_dict(sc), sort_keys=False), nl=False)
