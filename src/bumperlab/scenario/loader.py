"""Reading a scenario file: YAML 1.2, validation, one-line messages."""

from __future__ import annotations

import re
from pathlib import Path

from pydantic import ValidationError

from bumperlab import yaml12
from bumperlab.errors import InputError, ScenarioError
from bumperlab.scenario.models import Scenario
from bumperlab.scenario.sensors import SENSOR_KINDS
from bumperlab.text import shorten

def _loc(loc: tuple) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in SENSOR_KINDS:  # pydantic's discriminated-union tag; not a key
            continue
        else:
            out += ("." if out else "") + str(part)
    return shorten(out) if out else "(top level)"


#: YAML 1.1's booleans, text in YAML 1.2 (:mod:`bumperlab.yaml12`).
_YAML11_BOOLS = {"yes", "no", "on", "off", "y", "n"}


def _describe(err: dict) -> str:
    kind = err["type"]
    ctx = err.get("ctx") or {}
    got = err.get("input")
    # a bad value is named, cut to a readable length (a 10 MB string is not echoed)
    got_s = "" if isinstance(got, (dict, list)) else f" (got {shorten(repr(got))})"
    if kind == "bool_type" and isinstance(got, str) and got.lower() in _YAML11_BOOLS:
        return f"must be true or false{got_s}; YAML 1.2 reads {got} as text"
    if kind == "extra_forbidden":
        return "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind in ("literal_error", "union_tag_invalid"):
        expected = ctx.get("expected") or ctx.get("expected_tags")
        return f"must be one of {expected}{got_s}"
    if kind == "union_tag_not_found":
        return f"needs 'kind', one of {', '.join(SENSOR_KINDS)}"
    if kind == "finite_number":
        return f"must be a finite number{got_s}"
    # pydantic's "Input should be ..." read as a rule about the key
    msg = err["msg"].removeprefix("Value error, ").replace("Input should be", "must be", 1)
    return f"{msg}{got_s}"


#: A message that starts with the dotted key it is about.
_KEY_FIRST = re.compile(r"^[a-z_]+(\.[a-z_]+)*: ")


def parse_scenario(data, source: str = "<scenario>") -> Scenario:
    """Validate a parsed YAML document.

    Parameters
    ----------
    data : object
        What ``yaml.safe_load`` returned.
    source : str
        File name used in messages.

    Returns
    -------
    Scenario
        The validated, frozen scenario with defaults filled in.

    Raises
    ------
    ScenarioError
        With every problem in one line.
    """
    if not isinstance(data, dict):
        what = "empty" if data is None else f"a {type(data).__name__}, not a mapping of keys"
        raise ScenarioError(f"{source}: the scenario is {what}; expected keys such as "
                            "'version: 1', 'name', 'sensors'")
    try:
        yaml12.check_version(data, source)
    except InputError as exc:
        raise ScenarioError(str(exc)) from None
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        parts = []
        for e in exc.errors():
            loc = _loc(e["loc"]) + (".kind" if e["type"] == "union_tag_invalid" else "")
            text = _describe(e)
            # a rule across blocks names its own key (motion.speed_mps: ...)
            parts.append(text if not e["loc"] and _KEY_FIRST.match(text) else f"{loc}: {text}")
        raise ScenarioError(f"{source}: " + "; ".join(parts)) from None


#: Largest scenario file read, bytes (the examples are ~1 kB).
MAX_SCENARIO_BYTES = 1 << 20


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        A UTF-8 YAML 1.2 file (core schema: ``010`` is ten, ``yes`` is text,
        no repeated key), a regular file of at most :data:`MAX_SCENARIO_BYTES`.

    Returns
    -------
    Scenario
        As :func:`parse_scenario`, messages naming ``path``.

    Raises
    ------
    ScenarioError
        The file is missing, unreadable, not a regular file, too large, not
        YAML (a repeated key or too deep a nesting included), or does not
        validate.
    """
    path = Path(path)
    try:
        data = yaml12.read_document(path, max_bytes=MAX_SCENARIO_BYTES, what="a YAML scenario")
    except InputError as exc:
        raise ScenarioError(str(exc)) from None
    return parse_scenario(data, str(path))


def resolved_dict(scenario: Scenario) -> dict:
    """The scenario with every default filled in (written into ``--out``).

    Parameters
    ----------
    scenario : Scenario
        A validated scenario.

    Returns
    -------
    dict
        A scenario document that validates again as the same scenario: keys
        spelled as CONTRACT spells them (a sensor's mount height as
        ``height_m``), and each sensor's effective ``name`` (its ``kind``
        where the file gave none, as the output folders are named).
    """
    d = scenario.model_dump(mode="json", by_alias=True)
    if d.get("motion") is None:
        d.pop("motion", None)         # a still scenario reads as it did before drives
    for i, sensor in enumerate(d["sensors"]):
        sensor["name"] = scenario.sensor_name(i)
    return d
