"""kill -9 of a demo: its workers die with it and write nothing after (issue 12, item 9)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SCRIPT = """
import sys
from bumperlab.campaign.demo import run_demo
from bumperlab.scenario import parse_scenario

scenarios = [parse_scenario({
    "version": 1, "name": f"s{i}", "seed": i, "rig": {"model": "paper4", "distance_m": 3.0},
    "sensors": [{"kind": "tof", "resolution": [88, 72], "subrays": 4}],
    "ground_truth": "exact"}) for i in range(12)]
run_demo(sys.argv[1], scenarios=scenarios, workers=2)
"""


def _children(pid: int) -> list[int]:
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def _running(pid: int) -> bool:
    """Alive and not a zombie (a killed orphan may wait for init to reap it)."""
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_workers_die_with_a_killed_demo_and_write_nothing_after(tmp_path):
    out = tmp_path / "demo"
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT, str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = []
    try:
        deadline = time.monotonic() + 120
        # both workers running, and the first scenes written: work is under way
        while len(workers) < 2 or not list(tmp_path.glob(".demo.*.partial/scenes/*")):
            assert proc.poll() is None and time.monotonic() < deadline, "no workers seen"
            workers = [p for p in _children(proc.pid) if _running(p)]
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        killed = time.monotonic()
        while any(_running(p) for p in workers) and time.monotonic() < killed + 5:
            time.sleep(0.05)
        survivors = [p for p in workers if _running(p)]
        assert survivors == [], f"workers still running 5 s after the kill: {survivors}"
        stage = list(tmp_path.glob(".demo.*.partial"))
        before = [_files(s) for s in stage]
        time.sleep(3)
        assert [_files(s) for s in stage] == before, "files written after the kill"
        assert not out.exists()
    finally:
        proc.kill()
        for p in workers:
            try:
                os.kill(p, signal.SIGKILL)
            except ProcessLookupError:
                pass


def test_a_worker_writes_nothing_once_its_owner_is_gone(tmp_path, monkeypatch):
    from bumperlab.campaign import demo, lifeline

    scenario = demo.parse_scenario({
        "version": 1, "name": "s", "rig": {"model": "paper4", "distance_m": 3.0},
        "sensors": [{"kind": "tof", "resolution": [44, 36], "subrays": 1}],
        "ground_truth": "exact"})
    stage = tmp_path / "stage"
    stage.mkdir()
    monkeypatch.setattr(lifeline, "_owner", {"pid": 123, "ppid": 123})   # not our parent
    with pytest.raises(RuntimeError, match="has ended"):
        demo._run_scene(scenario.model_dump_json(), str(stage / "scenes" / "s"))
    assert list(stage.iterdir()) == []
