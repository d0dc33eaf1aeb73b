"""Data flows one way: a stage imports only the stages below it.

rig → world → sensors → stereo → bumper → groundtruth → evaluation → report;
beside them ``geometry``, ``errors``, ``text``, ``yaml12``, ``registry`` and ``scenario``
(what every stage may read), ``io`` (files; the report reads through it), and
on top ``pipeline`` and ``drive`` (a drive uses the sensors, the bumper and the
rig's geometry as ``pipeline`` does), then ``campaign`` and ``cli``, which no
stage imports.
"""

import ast
from pathlib import Path

import pytest

import bumperlab

STAGES = ["rig", "world", "sensors", "stereo", "bumper", "groundtruth", "evaluation", "report"]
FOUNDATIONS = {"geometry", "errors", "text", "yaml12", "scenario", "registry"}
#: Beyond the lower stages and the foundations, what a stage may import.
EXTRA = {"report": {"io"}}
SRC = Path(bumperlab.__file__).parent


def _imports(path: Path):
    """(line, top-level bumperlab module) of every bumperlab import in a file."""
    for node in ast.walk(ast.parse(path.read_text())):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                 else [node.module or ""] if isinstance(node, ast.ImportFrom) and not node.level
                 else [])
        for name in names:
            parts = name.split(".")
            if parts[0] == "bumperlab" and len(parts) > 1:
                yield node.lineno, parts[1]


@pytest.mark.parametrize("stage", STAGES)
def test_a_stage_imports_only_what_lies_below_it(stage):
    allowed = FOUNDATIONS | set(STAGES[:STAGES.index(stage) + 1]) | EXTRA.get(stage, set())
    if stage == "rig":
        allowed = {"rig", "geometry", "errors", "registry"}   # the lowest stage: not even the scenario
    wrong = [f"{p.relative_to(SRC)}:{line} imports bumperlab.{mod}"
             for p in sorted((SRC / stage).rglob("*.py")) for line, mod in _imports(p)
             if mod not in allowed]
    assert not wrong, wrong


@pytest.mark.parametrize("module", sorted(FOUNDATIONS))
def test_the_foundations_import_no_stage(module):
    path = SRC / f"{module}.py" if (SRC / f"{module}.py").exists() else SRC / module
    files = [path] if path.is_file() else sorted(path.rglob("*.py"))
    wrong = [f"{p.name}:{line} imports bumperlab.{mod}" for p in files
             for line, mod in _imports(p) if mod not in FOUNDATIONS]
    assert not wrong, wrong


def test_the_layering_rule_catches_an_upward_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from bumperlab.evaluation.grid import OccupancyGrid\nimport bumperlab.rig\n")
    assert [mod for _, mod in _imports(bad)] == ["evaluation", "rig"]


@pytest.mark.parametrize("stage", ["sensors", "stereo", "bumper"])
def test_no_sensor_or_detector_asks_which_item_a_ray_hit(stage):
    # Scene.cast_owner (and the owner table behind it) is for the evaluator's
    # ground truth alone: a sensor's failures come from its physics
    hits = [f"{p.relative_to(SRC)}:{i}" for p in sorted((SRC / stage).rglob("*.py"))
            for i, line in enumerate(p.read_text().splitlines(), 1)
            if "cast_owner" in line or "_tri_owner" in line or ".owners" in line]
    assert not hits, hits


def test_drive_sits_beside_the_pipeline_below_campaign_and_cli():
    # a drive is one scenario over time: campaigns run drives, never the reverse
    wrong = [f"{p.relative_to(SRC)}:{line} imports bumperlab.{mod}"
             for p in sorted((SRC / "drive").rglob("*.py")) for line, mod in _imports(p)
             if mod in {"campaign", "cli"}]
    assert not wrong, wrong
    users = [p.relative_to(SRC) for stage in STAGES for p in sorted((SRC / stage).rglob("*.py"))
             if "drive" in {mod for _, mod in _imports(p)}]
    assert not users, users
