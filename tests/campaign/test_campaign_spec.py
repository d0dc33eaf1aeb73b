"""Campaign files: expansion into jobs, determinism, and bad files (exit 2, one line)."""

import subprocess
import sys

import pytest
import yaml

from bumperlab.campaign.spec import expand, expanded_yaml, load_campaign, parse_campaign
from bumperlab.errors import InputError
from bumperlab.scenario import parse_scenario
from bumperlab.campaign.spec import scenario_digest

DOC = {
    "version": 1, "name": "g", "seed": 7, "jobs": 5,
    "base": {"sensors": [{"kind": "trinocular"}], "ground_truth": "exact"},
    "sample": {"environment.preset": ["corridor", "workshop"],
               "rig.distance_m": {"uniform": [3.0, 7.0]},
               "sensors.0.baseline_m": {"uniform": [0.1, 0.3]}},
    "sweep": {"rig.model": ["paper4", "none"]},
    "bins": {"rig.distance_m": [3, 5, 7]},
}


def test_jobs_are_samples_times_sweep_and_share_their_scenery():
    jobs = expand(parse_campaign(DOC))
    assert [j.job_id for j in jobs[:4]] == ["0000-0", "0000-1", "0001-0", "0001-1"]
    assert len(jobs) == 10
    a, b = jobs[0], jobs[1]
    assert a.scenario.seed == b.scenario.seed          # one scenery, every sweep value
    assert a.scenario.rig.distance_m == b.scenario.rig.distance_m
    assert (a.scenario.rig.model, b.scenario.rig.model) == ("paper4", "none")
    for j in jobs:
        assert 3.0 <= j.scenario.rig.distance_m <= 7.0
        assert 0.1 <= j.scenario.sensors[0].baseline_m <= 0.3
        assert j.params["rig.distance_m"] == j.scenario.rig.distance_m
        assert round(j.params["rig.distance_m"], 3) == j.params["rig.distance_m"]
    # the draws are spread: 5 samples do not all give one value
    assert len({j.params["rig.distance_m"] for j in jobs}) == 5


def test_same_seed_same_jobs_more_jobs_keep_the_first():
    one = expand(parse_campaign(DOC))
    again = expand(parse_campaign(DOC))
    more = expand(parse_campaign({**DOC, "jobs": 8}))
    other = expand(parse_campaign({**DOC, "seed": 8}))
    assert [j.digest for j in one] == [j.digest for j in again]
    assert [j.digest for j in one] == [j.digest for j in more[:10]]
    assert [j.digest for j in one] != [j.digest for j in other]


def test_expanded_documents_run_as_the_jobs():
    jobs = expand(parse_campaign(DOC))
    docs = list(yaml.safe_load_all(expanded_yaml(jobs)))
    assert len(docs) == len(jobs)
    for doc, job in zip(docs, jobs):
        assert scenario_digest(parse_scenario(doc)) == job.digest


BAD = {
    "unknown top key": ({**DOC, "jbos": 3}, "jbos: unknown key"),
    "unknown scenario key": ({**DOC, "sample": {"rig.distnce_m": [3.0]}},
                             "job 0000-0: rig.distnce_m: unknown key"),
    "value out of range": ({**DOC, "sample": {"rig.distance_m": {"uniform": [0.0, 100.0]}}},
                           "rig.distance_m"),
    "uniform reversed": ({**DOC, "sample": {"rig.distance_m": {"uniform": [7.0, 3.0]}}},
                         "lo <= hi"),
    "bins not increasing": ({**DOC, "bins": {"rig.distance_m": [3, 3, 7]}}, "increasing"),
    "two bin keys": ({**DOC, "bins": {"rig.distance_m": [3, 7], "rig.yaw_deg": [0, 1]}},
                     "one key"),
    "both sample and sweep": ({**DOC, "sweep": {"environment.preset": ["corridor"]}},
                              "in both sample and sweep"),
    "name in base": ({**DOC, "base": {"name": "x"}}, "set by the campaign itself"),
    "seed sampled": ({**DOC, "sample": {"seed": [1, 2]}}, "set by the campaign itself"),
    "version 2": ({**DOC, "version": 2}, "unsupported version 2"),
    "repeated sweep value": ({**DOC, "sweep": {"rig.model": ["paper4", "paper4"]}}, "repeated"),
    "index beyond the list": ({**DOC, "sample": {"sensors.3.baseline_m": [0.2]}},
                              "not an index of the list 'sensors'"),
    "too many jobs": ({**DOC, "jobs": 100_000}, "more than 100000"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_campaign_is_one_line(case):
    doc, expected = BAD[case]
    with pytest.raises(InputError) as err:
        expand(parse_campaign(doc, "c.yaml"), "c.yaml")
    msg = str(err.value)
    assert msg.startswith("c.yaml: ") and expected in msg and "\n" not in msg, msg


@pytest.mark.parametrize("text,expected", [
    ("version: 1\nname: [\n", "broken YAML at line"),
    ("- 1\n- 2\n", "not a mapping"),
    (yaml.safe_dump({**DOC, "jbos": 3}), "jbos: unknown key"),
])
def test_cli_bad_campaign_exit_2_nothing_written(tmp_path, text, expected):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "bumperlab.cli", "campaign", str(p), "--out",
                        str(out)], capture_output=True, text=True, timeout=120)
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert str(p) in lines[0] and expected in lines[0], lines[0]
    assert not out.exists()


def test_cli_expand_prints_every_job(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(DOC))
    r = subprocess.run([sys.executable, "-m", "bumperlab.cli", "campaign", str(p), "--expand"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    docs = list(yaml.safe_load_all(r.stdout))
    assert [d["name"] for d in docs][:2] == ["g-0000-0", "g-0000-1"] and len(docs) == 10


def test_builtin_campaigns_validate():
    from pathlib import Path

    folder = Path(__file__).parents[2] / "examples" / "campaigns"
    sizes = {p.stem: len(load_campaign(p)[1]) for p in sorted(folder.glob("*.yaml"))}
    assert sizes["generalization"] == 240
    assert sizes["empty"] == 120
    assert "depth-sensors" in sizes
