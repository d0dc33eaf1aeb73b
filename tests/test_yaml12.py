"""Scenario files are read as YAML 1.2, core schema (issue 12, item 10)."""

import math

import pytest

from bumperlab import yaml12
from bumperlab.errors import ScenarioError
from bumperlab.scenario import load_scenario

# every plain-scalar form whose meaning differs between YAML 1.1 and 1.2, and
# every form of the 1.2 core schema
FORMS = [
    # null
    ("~", None), ("null", None), ("Null", None), ("NULL", None), ("", None), ("nUll", "nUll"),
    # bool: only true/false in three spellings
    ("true", True), ("True", True), ("TRUE", True), ("false", False), ("False", False),
    ("FALSE", False), ("tRue", "tRue"), ("yes", "yes"), ("no", "no"), ("on", "on"),
    ("off", "off"), ("y", "y"), ("n", "n"), ("Yes", "Yes"), ("ON", "ON"), ("Off", "Off"),
    # int: decimal (leading zeros too), 0o octal, 0x hex; never 1.1's octal
    ("010", 10), ("007", 7), ("+12", 12), ("-0", 0), ("-010", -10), ("0o10", 8),
    ("0o19", "0o19"), ("0x1F", 31), ("0xff", 255), ("0x", "0x"), ("+0x10", "+0x10"),
    ("0b101", "0b101"), ("1_000", "1_000"), ("1:30", "1:30"), ("190:20:30", "190:20:30"),
    # float
    ("1e6", 1e6), ("1E6", 1e6), ("-2E-3", -2e-3), (".5", 0.5), ("5.", 5.0), ("0.", 0.0),
    ("-1.5e-3", -1.5e-3), ("+3.25", 3.25), ("1.0e+6", 1e6), ("1_0.5", "1_0.5"),
    ("1:30.5", "1:30.5"), (".", "."), ("e6", "e6"),
    (".inf", math.inf), (".Inf", math.inf), (".INF", math.inf), ("+.inf", math.inf),
    ("-.inf", -math.inf), ("-.Inf", -math.inf), (".iNf", ".iNf"),
    # YAML 1.1's other implicit types: text
    ("2026-12-22", "2026-12-22"), ("=", "="),
]


@pytest.mark.parametrize("text, value", FORMS, ids=[repr(f) for f, _ in FORMS])
def test_plain_scalars_resolve_as_the_yaml_1_2_core_schema(text, value):
    got = yaml12.load(f"k: {text}\n")["k"]
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("text", [".nan", ".NaN", ".NAN"])
def test_nan_forms(text):
    assert math.isnan(yaml12.load(f"k: {text}")["k"])
    assert yaml12.load("k: .Nan")["k"] == ".Nan"


def test_explicit_tags_follow_1_2_too():
    assert yaml12.load("k: !!int 010")["k"] == 10
    assert yaml12.load("k: !!float 010")["k"] == 10.0
    with pytest.raises(yaml12.yaml.YAMLError, match="not a YAML 1.2 boolean"):
        yaml12.load("k: !!bool yes")


GOOD = "version: 1\nname: t\nsensors: [{kind: stereo}]\n"


def _load(tmp_path, text):
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return load_scenario(p)


def test_010_is_ten_never_eight(tmp_path):
    sc = _load(tmp_path, GOOD + "seed: 010\nvehicle: {braking_distance_m: 010}\n")
    assert sc.seed == 10 and sc.vehicle.braking_distance_m == 10.0
    sc = _load(tmp_path, GOOD + "seed: 0o10\nvehicle: {braking_distance_m: 0x0A}\n")
    assert sc.seed == 8 and sc.vehicle.braking_distance_m == 10.0


@pytest.mark.parametrize("key, text", [("environment.daylight", "environment: {daylight: yes}"),
                                       ("environment.daylight", "environment: {daylight: on}"),
                                       ("sensors[0].vignetting", "sensors: [{kind: stereo, vignetting: off}]"),
                                       ("sensors[0].vignetting", "sensors: [{kind: stereo, vignetting: No}]")])
def test_yaml_1_1_booleans_are_refused_with_a_clear_message(tmp_path, key, text):
    body = GOOD.replace("sensors: [{kind: stereo}]\n", "") if text.startswith("sensors") else GOOD
    with pytest.raises(ScenarioError) as exc:
        _load(tmp_path, body + text + "\n")
    word = text.split(": ")[-1].rstrip("}]")
    assert str(exc.value) == (f"{tmp_path / 's.yaml'}: {key}: must be true or false (got "
                              f"'{word}'); YAML 1.2 reads {word} as text")
