"""The ``bumperlab`` command: a thin layer over one API function per command.

Exit status: 0 success, 2 bad input or a usage error (one line on stderr, no
traceback; ``--help`` prints the full help), 1 internal fault, 130 interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM);
interrupted or terminated, a command leaves nothing written (its staged
output folder is removed).
"""

from __future__ import annotations

import json
import signal
import sys
from pathlib import Path
from typing import Optional

import typer

from bumperlab.errors import InputError
from bumperlab.io.atomic import discard_stages
from bumperlab.text import printable

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Virtual bumpers that see thin structures, and a uniform test of any "
                       "3D sensor for driverless trucks.")

ScenarioArg = typer.Argument(..., help="Scenario file (YAML, CONTRACT version 1).",
                             show_default=False, metavar="SCENARIO.yaml")
OutOpt = typer.Option(..., "--out", help="Output folder (written atomically).", metavar="DIR")
# A command's ``scenario`` (Path) is the scenario file, its ``out`` (Path) the
# --out folder, staged and replaced whole on success.


def _write(step, scenario: Path, out: Path):
    """Check that ``out`` can be written, then run ``step(scenario, out)``."""
    from bumperlab.io.outdir import check_out_dir

    _guard(check_out_dir, out)
    return _guard(step, scenario, out)


class _Terminated(BaseException):
    """SIGTERM, raised where the main thread runs so that every cleanup
    (:func:`bumperlab.io.atomic.staged_output`) runs, as for Ctrl-C.

    A BaseException, like KeyboardInterrupt: no ``except Exception`` may
    swallow it.
    """


def _on_sigterm(signum, frame):
    raise _Terminated()


def _guard(fn, *args, **kwargs):
    """Run an API call; map bumperlab's exceptions to one line and an exit code."""
    try:
        return fn(*args, **kwargs)
    except InputError as exc:
        typer.echo(f"bumperlab: error: {printable(str(exc))}", err=True)
        raise typer.Exit(2) from None
    except KeyboardInterrupt:
        discard_stages()
        typer.echo("bumperlab: interrupted; nothing written", err=True)
        raise typer.Exit(130) from None
    except Exception as exc:  # an internal fault: say so, one line, exit 1
        typer.echo(f"bumperlab: internal error: {type(exc).__name__}: {printable(str(exc))} "
                   "(please report; set BUMPERLAB_DEBUG=1 for a traceback)", err=True)
        import os

        if os.environ.get("BUMPERLAB_DEBUG"):
            import traceback

            traceback.print_exc()
        raise typer.Exit(1) from None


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


@app.command("stereo-eval")
def stereo_eval(dataset: str = typer.Option("motorcycle", "--dataset",
                                            help="Stereo dataset shipped with a package."),
                as_json: bool = typer.Option(False, "--json", help="Print JSON."),
                methods: Optional[str] = typer.Option(None, "--methods",
                                                      help="Comma-separated subset.")):
    """Every stereo method on the Middlebury 2014 Motorcycle pair (scikit-image).\f

    Parameters
    ----------
    dataset : str
        ``--dataset``; only ``motorcycle`` exists (another is exit 2).
    as_json : bool
        ``--json``: print JSON instead of a table.
    methods : str, optional
        ``--methods``: comma-separated method names (default: all).
    """
    if dataset != "motorcycle":
        _guard(_raise, f"--dataset: unknown dataset '{dataset}'; available: motorcycle")
    from bumperlab.stereo.middlebury import evaluate_motorcycle

    chosen = methods.split(",") if methods else None
    res = _guard(evaluate_motorcycle, methods=chosen)
    if as_json:
        typer.echo(json.dumps(res, indent=2))
    else:
        from rich.console import Console
        from rich.table import Table

        t = Table(title=f"stereo-eval: {dataset}")
        for col in ("method", "bad2", "density", "ms"):
            t.add_column(col)
        for name, m in res["methods"].items():
            t.add_row(name, f"{m['bad2']:.3f}", f"{m['density']:.3f}", f"{m['ms']:.1f}")
        Console().print(t)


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


def _raise(message: str):
    raise InputError(message)


def _usage_exceptions():
    """Typer's click exception classes (vendored as ``typer._click`` since
    typer 0.22; ``click`` before)."""
    try:
        from typer._click import exceptions
    except ImportError:  # pragma: no cover - older typer
        from click import exceptions
    return exceptions


def _command_path(exc, args: list[str]) -> str:
    """``bumperlab`` or ``bumperlab <command>``: the command a usage error is about.

    Click attaches its context to most usage errors; the parser's own errors
    (an option's missing value) come without one, and the command is then
    the first argument that names one.
    """
    ctx = getattr(exc, "ctx", None)
    if ctx is not None:
        return ctx.command_path
    names = set(typer.main.get_command(app).commands)
    command = next((a for a in args if not a.startswith("-")), None)
    return f"bumperlab {command}" if command in names else "bumperlab"


def usage_error_line(exc, args: list[str]) -> str:
    """One line for a usage error (a missing argument, an unknown option, ...).

    Parameters
    ----------
    exc : click.UsageError
        What the command-line parser raised.
    args : list of str
        The command line after the program name.

    Returns
    -------
    str
        E.g. ``bumperlab run: missing argument SCENARIO.yaml (see bumperlab
        run --help)``.
    """
    E = _usage_exceptions()
    where = _command_path(exc, args)
    param = getattr(exc, "param", None)
    if isinstance(exc, E.MissingParameter) and param is not None:
        if param.param_type_name == "argument":
            what = f"argument {param.metavar or param.name.upper()}"
        else:
            what = f"option {'/'.join(param.opts)}" + (f" {param.metavar}" if param.metavar else "")
        message = f"missing {what}"
    elif isinstance(exc, E.NoSuchOption):
        message = f"no such option {exc.option_name}"
        if exc.possibilities:
            message += f" (did you mean {' or '.join(sorted(exc.possibilities))}?)"
    else:
        message = " ".join(exc.format_message().split()).rstrip(".")
        message = message[:1].lower() + message[1:]
    return f"{where}: {message} (see {where} --help)"


def main(argv: list[str] | None = None):  # console-script entry point
    """Run the command line ``argv`` (default: ``sys.argv[1:]``) and exit.

    Exit status as the module notes say; a usage error (a missing argument,
    an unknown option or command) is one line on stderr and status 2
    (:func:`usage_error_line`); ``--help`` prints the full help.

    Parameters
    ----------
    argv : list of str, optional
        The command line after the program name.

    Raises
    ------
    SystemExit
        Always: the command's exit status (0, 1, 2, 130 or 143).
    """
    E = _usage_exceptions()
    args = sys.argv[1:] if argv is None else list(argv)
    # By default SIGTERM ends the process at once, leaving the staged output
    # folder behind; raised as an exception it unwinds like Ctrl-C instead.
    signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        # not standalone: click's usage errors reach here instead of being
        # printed as a multi-line box; typer.Exit codes are returned
        rc = app(args=args, prog_name="bumperlab", standalone_mode=False)
    except E.NoArgsIsHelpError as exc:
        # bare `bumperlab`: the help (rich prints it while the error is made)
        if exc.format_message():  # pragma: no cover - typer without rich
            typer.echo(exc.format_message())
        raise SystemExit(2) from None
    except E.UsageError as exc:
        typer.echo(printable(usage_error_line(exc, args)), err=True)
        raise SystemExit(2) from None
    except E.ClickException as exc:  # pragma: no cover - no command raises another kind
        typer.echo(f"bumperlab: error: {' '.join(exc.format_message().split())}", err=True)
        raise SystemExit(exc.exit_code) from None
    except typer.Abort:  # pragma: no cover - Ctrl-C inside a prompt (none prompts)
        discard_stages()
        typer.echo("bumperlab: interrupted; nothing written", err=True)
        raise SystemExit(130) from None
    except _Terminated:
        discard_stages()
        typer.echo("bumperlab: terminated; nothing written", err=True)
        raise SystemExit(128 + signal.SIGTERM) from None
    raise SystemExit(rc if isinstance(rc, int) else 0)


if __name__ == "__main__":  # pragma: no cover
    main()
