"""The CLI in-process: ``main``'s exit statuses, the usage-error line, and how
bumperlab's exception classes map to exit codes."""

import signal

import pytest
import typer
import yaml

from bumperlab import cli
from bumperlab.errors import BumperlabError, InputError, ScenarioError


@pytest.fixture
def restore_sigterm():
    # main() installs its own SIGTERM handler; give the test worker its own back
    old = signal.getsignal(signal.SIGTERM)
    yield
    signal.signal(signal.SIGTERM, old)


def test_main_exits_0_with_the_resolved_scenario_and_2_on_a_usage_error(
        tmp_path, capsys, restore_sigterm):
    p = tmp_path / "ok.yaml"
    p.write_text("version: 1\nname: ok\nseed: 4\nsensors: [{kind: tof, subrays: 4}]\n")
    with pytest.raises(SystemExit) as exc:
        cli.main(["validate", str(p)])
    assert exc.value.code == 0
    resolved = yaml.safe_load(capsys.readouterr().out)
    assert resolved["seed"] == 4 and resolved["sensors"][0]["subrays"] == 4
    assert resolved["sensors"][0]["name"] == "tof" and resolved["sensors"][0]["height_m"] is None
    with pytest.raises(SystemExit) as exc:
        cli.main(["validate", str(tmp_path / "missing.yaml")])
    assert exc.value.code == 2
    assert capsys.readouterr().err.splitlines() == [
        f"bumperlab: error: {tmp_path / 'missing.yaml'}: cannot read the file "
        f"(No such file or directory)"]
    with pytest.raises(SystemExit) as exc:
        cli.main(["bench", "--jsn"])
    assert exc.value.code == 2
    assert capsys.readouterr().err == ("bumperlab bench: no such option --jsn (did you mean "
                                       "--json?) (see bumperlab bench --help)\n")


def test_usage_error_line_without_a_context_names_the_command_from_the_args():
    """A parser error that carries no click context: the command is the first
    argument that names one, else the program; the message is lower-cased at
    its start and loses its full stop."""
    E = cli._usage_exceptions()
    exc = E.UsageError("Something odd happened.")
    assert cli.usage_error_line(exc, ["--quiet", "render", "x.yaml"]) == (
        "bumperlab render: something odd happened (see bumperlab render --help)")
    assert cli.usage_error_line(exc, ["fly"]) == (
        "bumperlab: something odd happened (see bumperlab --help)")


def test_exception_classes_map_to_exit_codes(capsys, monkeypatch):
    """InputError and its ScenarioError are bad input (exit 2, the message);
    any other BumperlabError is an internal fault
    (exit 1); a call that raises nothing returns its value."""
    assert issubclass(ScenarioError, InputError) and issubclass(InputError, BumperlabError)

    monkeypatch.delenv("BUMPERLAB_DEBUG", raising=False)   # no traceback after the line

    def raises(exc):
        raise exc

    for exc, code, line in [
            (ScenarioError("s.yaml: version: unsupported version 2"), 2,
             "bumperlab: error: s.yaml: version: unsupported version 2"),
            (BumperlabError("embreex is not installed"), 1,
             "bumperlab: internal error: BumperlabError: embreex is not installed (please "
             "report; set BUMPERLAB_DEBUG=1 for a traceback)")]:
        with pytest.raises(typer.Exit) as info:
            cli._guard(raises, exc)
        assert info.value.exit_code == code
        assert capsys.readouterr().err.splitlines() == [line]
    assert cli._guard(lambda a, b=0: a + b, 40, b=2) == 42
