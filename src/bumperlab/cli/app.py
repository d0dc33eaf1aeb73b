"""The ``bumperlab`` command's core: the Typer app, the error policy, ``main``.

Exit status: 0 success, 2 bad input or a usage error (one line on stderr, no
traceback; ``--help`` prints the full help), 1 internal fault, 130 interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM);
interrupted or terminated, a command leaves nothing written (its staged
output folder is removed).
"""

from __future__ import annotations

import signal
import sys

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
