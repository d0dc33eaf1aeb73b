"""Campaign files (CONTRACT 1.1): a base scenario, distributions and sweeps
that expand into jobs, each a complete scenario.

Every job's values and scenario seed come from its own stream of the
campaign's ``seed`` (job index as the stream key): raising ``jobs`` keeps the
earlier jobs as they were, and every sweep value of one sampled job runs on
the same scenery (a paired comparison).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal, Union

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, StrictBool, StrictFloat, StrictInt, StrictStr
from pydantic import ValidationError, field_validator, model_validator

from bumperlab import yaml12
from bumperlab.errors import InputError
from bumperlab.io.atomic import json_dumps
from bumperlab.scenario import Scenario, parse_scenario
from bumperlab.scenario.loader import resolved_dict
from bumperlab.text import shorten

#: Largest campaign file read, bytes.
MAX_CAMPAIGN_BYTES = 1 << 20
#: Most jobs one campaign expands into (sampled jobs × sweep combinations).
MAX_JOBS = 100_000
#: Sampled uniform values are rounded to this many decimals, so that the
#: expanded scenario (``--expand``) re-runs the job exactly.
UNIFORM_DECIMALS = 3
#: Keys a campaign sets itself, never through ``base``, ``sample`` or ``sweep``.
_OWN_KEYS = ("version", "name", "seed")

Scalar = Union[StrictBool, StrictInt, StrictFloat, StrictStr]


class Uniform(BaseModel):
    """``{uniform: [lo, hi]}``: a value drawn uniformly in [lo, hi]."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    uniform: tuple[float, float]

    @field_validator("uniform")
    @classmethod
    def _ordered(cls, v):
        lo, hi = v
        if not (np.isfinite(lo) and np.isfinite(hi)) or lo > hi:
            raise ValueError(f"must be [lo, hi] with finite lo <= hi (got [{lo}, {hi}])")
        return v


Choices = Annotated[list[Scalar], Field(min_length=1, max_length=10_000)]


class CampaignFile(BaseModel):
    """A campaign file, version 1 (CONTRACT 1.1)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    version: Literal[1]
    name: Annotated[str, Field(min_length=1, max_length=200)]
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] = 0
    jobs: Annotated[int, Field(ge=1, le=MAX_JOBS)] = 1
    base: dict = Field(default_factory=dict)
    sample: dict[str, Union[Uniform, Choices]] = Field(default_factory=dict)
    sweep: dict[str, Choices] = Field(default_factory=dict)
    bins: dict[str, Annotated[list[float], Field(min_length=2, max_length=1000)]] = Field(
        default_factory=dict)

    @field_validator("bins")
    @classmethod
    def _one_increasing(cls, v):
        if len(v) > 1:
            raise ValueError("give one key (rows are grouped by one parameter's bins)")
        for key, edges in v.items():
            if not all(np.isfinite(edges)) or any(b <= a for a, b in zip(edges, edges[1:])):
                raise ValueError(f"{key}: edges must be finite and increasing")
        return v

    @model_validator(mode="after")
    def _keys(self):
        for block in ("base", "sample", "sweep"):
            for key in getattr(self, block):
                if key.split(".")[0] in _OWN_KEYS:
                    raise ValueError(f"{block}.{key}: set by the campaign itself, not here")
        both = sorted(set(self.sample) & set(self.sweep))
        if both:
            raise ValueError(f"{both[0]}: in both sample and sweep; give it in one")
        for key, values in self.sweep.items():
            if len({repr(v) for v in values}) != len(values):
                raise ValueError(f"sweep.{key}: a value is repeated")
        n_sweep = int(np.prod([len(v) for v in self.sweep.values()])) if self.sweep else 1
        if self.jobs * n_sweep > MAX_JOBS:
            raise ValueError(f"jobs × sweep values = {self.jobs * n_sweep}, more than {MAX_JOBS}")
        return self


@dataclass(frozen=True)
class Job:
    """One expanded job: a complete scenario and the values the campaign gave it.

    Attributes
    ----------
    job_id : str
        ``NNNN`` (sampled index), with ``-K`` (sweep combination) when the
        campaign sweeps more than one combination.
    params : dict
        Dotted key → value, for every sampled and swept key, in key order.
    scenario : Scenario
    digest : str
        SHA-256 of the resolved scenario: a stored job counts only for this one.
    document : dict
        The scenario as the campaign wrote it (base with the values set).
    """

    job_id: str
    params: dict
    scenario: Scenario
    digest: str
    document: dict


def _set(doc: dict, dotted: str, value, source: str) -> None:
    """Set ``doc[a][b]...`` for ``a.b...``; an integer part indexes a list."""
    parts = dotted.split(".")
    node = doc
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise InputError(f"{source}: {dotted}: '{part}' is not an index of the list "
                                 f"'{'.'.join(parts[:i])}' (0 to {len(node) - 1})")
            part = int(part)
        elif not isinstance(node, dict):
            raise InputError(f"{source}: {dotted}: '{'.'.join(parts[:i])}' is not a block of keys")
        if last:
            node[part] = value
        else:
            if isinstance(node, dict) and part not in node:
                node[part] = {}
            node = node[part]


def _draw(spec, rng: np.random.Generator):
    if isinstance(spec, Uniform):
        lo, hi = spec.uniform
        return round(float(rng.uniform(lo, hi)), UNIFORM_DECIMALS)
    return spec[int(rng.integers(len(spec)))]


def scenario_digest(scenario: Scenario) -> str:
    """SHA-256 (hex) of a scenario's resolved JSON: equal digests, equal runs."""
    return hashlib.sha256(json_dumps(resolved_dict(scenario)).encode()).hexdigest()


def expand(campaign: CampaignFile, source: str = "<campaign>") -> list[Job]:
    """Every job of a campaign, each scenario validated (all before any work).

    Parameters
    ----------
    campaign : CampaignFile
    source : str
        File name used in messages.

    Returns
    -------
    list of Job
        Sampled index (outer) by sweep combination (inner, keys sorted).

    Raises
    ------
    InputError
        A key that is not the scenario's, or a job that does not validate:
        ``"<source>: job NNNN: <key>: <what is wrong>"``.
    """
    sweep_keys = sorted(campaign.sweep)
    combos = list(itertools.product(*(campaign.sweep[k] for k in sweep_keys)))
    jobs = []
    for i in range(campaign.jobs):
        rng = np.random.default_rng(np.random.SeedSequence(campaign.seed, spawn_key=(i,)))
        seed = int(rng.integers(0, 2**31))
        sampled = {k: _draw(campaign.sample[k], rng) for k in sorted(campaign.sample)}
        for k, combo in enumerate(combos):
            job_id = f"{i:04d}" + (f"-{k}" if len(combos) > 1 else "")
            params = {**sampled, **dict(zip(sweep_keys, combo))}
            doc = {"version": 1, "name": f"{campaign.name}-{job_id}", "seed": seed,
                   **copy.deepcopy(campaign.base)}
            for key in sorted(params):
                _set(doc, key, params[key], f"{source}: job {job_id}")
            scenario = parse_scenario(doc, f"{source}: job {job_id}")
            jobs.append(Job(job_id, params, scenario, scenario_digest(scenario), doc))
    return jobs


def parse_campaign(data, source: str = "<campaign>") -> CampaignFile:
    """Validate a parsed campaign document (one line naming every problem)."""
    if not isinstance(data, dict):
        raise InputError(f"{source}: the campaign is not a mapping of keys; expected "
                         "'version: 1', 'name', 'base', 'sample'...")
    yaml12.check_version(data, source)
    try:
        return CampaignFile.model_validate(data)
    except ValidationError as exc:
        parts = []
        for e in exc.errors():
            loc = ".".join(str(p) for p in e["loc"] if p not in ("list[union[bool,int,float,str]]",
                                                                   "Uniform"))
            msg = e["msg"].removeprefix("Value error, ").replace("Input should be", "must be", 1)
            if e["type"] == "extra_forbidden":
                msg = "unknown key"
            parts.append(f"{shorten(loc) or '(top level)'}: {msg}")
        raise InputError(f"{source}: " + "; ".join(dict.fromkeys(parts))) from None


def load_campaign(path: str | Path) -> tuple[CampaignFile, list[Job]]:
    """Read, validate and expand a campaign file.

    Parameters
    ----------
    path : str or Path
        A UTF-8 YAML 1.2 file of at most :data:`MAX_CAMPAIGN_BYTES`.

    Returns
    -------
    campaign : CampaignFile
    jobs : list of Job
        As :func:`expand`.

    Raises
    ------
    InputError
        One line naming ``path`` and what is wrong.
    """
    path = Path(path)
    data = yaml12.read_document(path, max_bytes=MAX_CAMPAIGN_BYTES, what="a YAML campaign")
    campaign = parse_campaign(data, str(path))
    return campaign, expand(campaign, str(path))


def expanded_yaml(jobs: list[Job]) -> str:
    """The jobs as a stream of scenario YAML documents (``campaign --expand``);
    each one, saved alone, runs with ``bumperlab run``."""
    return "".join(f"--- # job {job.job_id}\n"
                   + yaml.safe_dump(job.document, sort_keys=False, allow_unicode=True)
                   for job in jobs)
