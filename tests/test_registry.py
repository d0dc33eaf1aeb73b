"""The registries of bumperlab.registry: names written once, code loaded on first use."""

import sys
from importlib import metadata
from types import SimpleNamespace

import pytest

from bumperlab.errors import InputError
from bumperlab.registry import SENSORS, STEREO_METHODS, Registry, load_target


def test_register_lists_loads_lazily_and_refuses_a_second_entry():
    reg = Registry("shape", {"round": "math:pi"})
    assert reg.register("square", 4.0) == 4.0
    assert reg.names() == ("round", "square") and len(reg) == 2 and list(reg) == ["round", "square"]
    assert reg["square"] == 4.0 and round(reg["round"], 5) == 3.14159
    with pytest.raises(ValueError, match="registered already"):
        reg.register("square", 5.0)
    assert reg.register("square", 5.0, replace=True) == 5.0 and reg["square"] == 5.0

    @reg.register("triangle")
    def three():
        return 3

    assert reg["triangle"] is three
    for bad in ("Round", "", "a b", "-x", 3):
        with pytest.raises(ValueError, match="shape name"):
            reg.register(bad, 1)
    reg.unregister("triangle")
    assert "triangle" not in reg
    with pytest.raises(KeyError, match="unknown shape 'triangle'; one of round, square"):
        reg["triangle"]
    with pytest.raises(KeyError):
        reg.unregister("triangle")


def test_a_lazy_entry_is_imported_only_when_its_object_is_asked_for():
    reg = Registry("thing", {"missing": "bumperlab_no_such_module:thing"})
    assert "missing" in reg and reg.names() == ("missing",)      # no import so far
    assert "bumperlab_no_such_module" not in sys.modules
    with pytest.raises(ModuleNotFoundError):
        reg["missing"]
    assert load_target("os.path:join.__name__") == "join" and load_target(7) == 7


def test_patched_holds_for_the_block_only():
    reg = Registry("shape", {"round": 1})
    with reg.patched("round", 2):
        assert reg["round"] == 2
    assert reg["round"] == 1
    reg.register("square", 4)
    with reg.patched("round"):
        assert "round" not in reg
    with reg.patched("new", 3):
        assert reg.names() == ("round", "square", "new")
    assert reg.names() == ("round", "square")           # in their order


def test_plugins_arrive_through_entry_points_after_the_built_in_names(monkeypatch):
    eps = [metadata.EntryPoint("cube", "math:e", "bumperlab.shapes"),
           metadata.EntryPoint("round", "math:tau", "bumperlab.shapes"),   # built-in wins
           metadata.EntryPoint("Bad Name", "math:e", "bumperlab.shapes")]
    asked = []

    def entry_points(group):
        asked.append(group)
        return eps

    monkeypatch.setattr(metadata, "entry_points", entry_points)
    reg = Registry("shape", {"round": "math:pi"}, group="bumperlab.shapes")
    assert "round" in reg and asked == []     # not read for a built-in name (nor at import)
    with pytest.warns(UserWarning, match="Bad Name"):
        assert reg.names() == ("round", "cube")
    assert round(reg["cube"], 3) == 2.718 and round(reg["round"], 3) == 3.142
    reg.names()
    assert asked == ["bumperlab.shapes"]                  # read once


def test_the_built_in_tables_name_the_scenarios_values():
    from bumperlab.scenario import SENSOR_KINDS

    assert STEREO_METHODS.names()[:6] == ("sparse-edge", "dense", "dense-rowcol", "poi-ssd",
                                          "poi-vnc", "poi-ssd-vnc")
    assert SENSORS.names()[:len(SENSOR_KINDS)] == SENSOR_KINDS


def test_a_registered_sensor_kind_is_built_by_make_sensor():
    # the toy sensor kind: one class and one registration; the scenario file
    # still takes only the kinds it has a model for (CONTRIBUTING.md)
    from bumperlab.scenario import parse_scenario
    from bumperlab.sensors import make_sensor

    class Toy:
        def __init__(self, name, config):
            self.name, self.config = name, config

    with SENSORS.patched("toy", Toy):
        sensor = make_sensor("t", SimpleNamespace(kind="toy"))
        assert isinstance(sensor, Toy) and sensor.name == "t"
        with pytest.raises(InputError, match="kind"):
            parse_scenario({"version": 1, "name": "x", "sensors": [{"kind": "toy"}]})
    with pytest.raises(ValueError, match="unknown kind 'toy'"):
        make_sensor("t", SimpleNamespace(kind="toy"))


def test_a_registered_preset_rig_and_evaluation_model_run_through_a_scenario():
    # each is one object and one registration line (CONTRIBUTING.md)
    from bumperlab.pipeline import evaluate
    from bumperlab.registry import ENVIRONMENT_PRESETS, EVALUATION_MODELS, RIG_MODELS
    from bumperlab.evaluation.evaluate import grid_model
    from bumperlab.rig.catalogue import paper4_items
    from bumperlab.scenario import parse_scenario
    from bumperlab.world.environments import BASEMENT, Preset

    def standing_cylinder_only(surface, path_width_m):
        items, offset = paper4_items(surface, path_width_m)
        return [it for it in items if not it.evaluated or it.name == "B"], offset

    models_built = []

    def counted_grid(*args, **kwargs):
        models_built.append(kwargs.get("surface") is not None)
        return grid_model(*args, **kwargs)

    doc = {"version": 1, "name": "toys", "seed": 3, "ground_truth": "exact",
           "environment": {"preset": "toy-room"}, "rig": {"model": "toy-rig", "distance_m": 3.0},
           "evaluation": {"model": "toy-grid"}, "sensors": [{"kind": "kinect"}]}
    with pytest.raises(InputError, match="toy-room"):
        parse_scenario(doc)
    with (ENVIRONMENT_PRESETS.patched("toy-room", Preset(BASEMENT.build, "plain", "plain")),
          RIG_MODELS.patched("toy-rig", standing_cylinder_only),
          EVALUATION_MODELS.patched("toy-grid", counted_grid)):
        results, _, _ = evaluate(parse_scenario(doc))
    objects = results["sensors"]["kinect"]["objects"]
    assert list(objects) == ["B"] and objects["B"]["tpr"] > 0.5
    # built for the item rule (capped by the samples) and for the thesis rule (not)
    assert sorted(set(models_built)) == [False, True]
