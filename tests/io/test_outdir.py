"""The --out folder: never delete what bumperlab did not write; a crash-safe swap;
stages of dead commands cleaned (issue 12, items 4 and 8, and the low items)."""

import os
import subprocess
import sys

import pytest

from bumperlab import pipeline
from bumperlab.errors import InputError
from bumperlab.io.atomic import staged_output

SCENARIO = "version: 1\nname: ok\nsensors: [{kind: lidar2d, subrays: 1}]\nground_truth: exact\n"


def _listing(folder):
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*"))


@pytest.mark.parametrize("api", ["render", "run", "detect"])
def test_the_python_api_refuses_a_users_folder(tmp_path, api):
    project = tmp_path / "project"
    (project / "src").mkdir(parents=True)
    (project / "src" / "main.c").write_text("int main;")
    (project / "thesis.tex").write_text("precious")
    sc = tmp_path / "s.yaml"
    sc.write_text(SCENARIO)
    with pytest.raises(InputError, match=r"project: --out holds files bumperlab did not write "
                                         r"\(src, src/main.c, thesis.tex\)"):
        getattr(pipeline, api)(sc, project)
    assert _listing(project) == ["src", "src/main.c", "thesis.tex"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["project", "s.yaml"]


def test_run_demo_refuses_a_users_folder(tmp_path):
    from bumperlab.campaign.demo import run_demo

    (tmp_path / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match=r"did not write \(notes.txt\)"):
        run_demo(tmp_path, scenarios=[])
    assert _listing(tmp_path) == ["notes.txt"]


def test_staged_output_refuses_a_foreign_folder_before_the_work(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "x").write_text("1")
    entered = []
    with pytest.raises(InputError, match="did not write"):
        with staged_output(tmp_path / "out"):
            entered.append(1)
    assert entered == [] and _listing(tmp_path) == ["out", "out/x"]


def test_user_files_put_into_an_earlier_output_are_kept_and_named(tmp_path):
    out = tmp_path / "out"
    with staged_output(out) as stage:
        (stage / "results.json").write_text("{}")
        (stage / "trino").mkdir()
        (stage / "trino" / "left.png").write_bytes(b"png")
    # the same files, unchanged: replaced whole
    with staged_output(out) as stage:
        (stage / "results.json").write_text('{"n": 1}')
        (stage / "trino").mkdir()
        (stage / "trino" / "left.png").write_bytes(b"png")
    assert (out / "results.json").read_text() == '{"n": 1}'
    # a note, the scenario being run, a folder and an edited result: refused
    (out / "notes.txt").write_text("mine")
    (out / "scenario.yaml").write_text(SCENARIO)
    (out / "mine").mkdir()
    (out / "trino" / "left.png").write_bytes(b"edited")
    with pytest.raises(InputError) as exc:
        with staged_output(out) as stage:
            raise AssertionError("not reached")
    assert str(exc.value) == (f"{out}: --out holds files bumperlab did not write (mine, "
                              "notes.txt, scenario.yaml, trino/left.png (changed)); move them "
                              "away or give a new or empty folder (an earlier bumperlab output "
                              "is replaced whole)")
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "trino" / "left.png").read_bytes() == b"edited"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_files_put_in_while_the_command_runs_are_kept(tmp_path):
    out = tmp_path / "out"
    with staged_output(out) as stage:
        (stage / "a").write_text("1")
    with pytest.raises(InputError, match=r"did not write \(late.txt\)"):
        with staged_output(out) as stage:
            (stage / "a").write_text("2")
            (out / "late.txt").write_text("mine")
    assert (out / "a").read_text() == "1" and (out / "late.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_run_into_a_folder_holding_the_scenario_through_the_cli(tmp_path):
    out = tmp_path / "out"
    sc = tmp_path / "s.yaml"
    sc.write_text(SCENARIO)
    cmd = [sys.executable, "-m", "bumperlab.cli", "render"]
    r = subprocess.run([*cmd, str(sc), "--out", str(out)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    (out / "s.yaml").write_text(SCENARIO)
    r = subprocess.run([*cmd, str(out / "s.yaml"), "--out", str(out)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 2, r.stderr
    assert r.stderr.splitlines() == [f"bumperlab: error: {out}: --out holds files bumperlab "
                                     "did not write (s.yaml); move them away or give a new or "
                                     "empty folder (an earlier bumperlab output is replaced "
                                     "whole)"]
    assert (out / "s.yaml").read_text() == SCENARIO


def test_a_crash_between_the_two_renames_is_undone_by_the_next_command(tmp_path, monkeypatch):
    from bumperlab.io import outdir

    out = tmp_path / "out"
    with staged_output(out) as stage:
        (stage / "f").write_text("old")

    class Crash(BaseException):
        pass

    real_replace, calls = os.replace, []

    def replace(a, b):
        calls.append(1)
        if len(calls) == 2:          # the stage's rename into place
            raise Crash()
        return real_replace(a, b)

    # where the system has no atomic exchange of two folders
    monkeypatch.setattr(outdir, "exchange", lambda a, b: False)
    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(Crash):
        with staged_output(out) as stage:
            (stage / "f").write_text("new")
    monkeypatch.setattr(os, "replace", real_replace)
    assert not out.exists()        # the window the exchange closes
    # the crashed process's folders, as a dead process leaves them
    dead = _dead_pid()
    for p in tmp_path.iterdir():
        p.rename(tmp_path / p.name.replace(f".{os.getpid()}-", f".{dead}-"))
    pipeline.check_out_dir(out)             # the next command's first step
    assert (out / "f").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_the_swap_is_one_exchange(tmp_path, monkeypatch):
    out = tmp_path / "out"
    with staged_output(out) as stage:
        (stage / "f").write_text("old")
    real_replace = os.replace

    def replace(a, b):   # any rename of --out itself would open a window
        assert os.path.basename(b) != "out" and os.path.basename(a) != "out", (a, b)
        return real_replace(a, b)

    monkeypatch.setattr(os, "replace", replace)
    with staged_output(out) as stage:
        (stage / "f").write_text("new")
    assert (out / "f").read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def _dead_pid():
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_stages_of_dead_processes_are_removed_by_the_next_command(tmp_path):
    dead = _dead_pid()
    stale = tmp_path / f".out.{dead}-0123abcd.partial"
    (stale / "scenes").mkdir(parents=True)
    (stale / "scenes" / "x.png").write_bytes(b"1")
    alive = tmp_path / f".out.{os.getppid()}-0123abcd.partial"     # its owner still runs
    alive.mkdir()
    other = tmp_path / f".other.{dead}-0123abcd.partial"          # another --out's
    other.mkdir()
    with staged_output(tmp_path / "out") as stage:
        (stage / "f").write_text("1")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out", alive.name, other.name])
