"""Every scenario option a simulated sensor reads is a key of its schema."""

import ast
from pathlib import Path

import bumperlab.sensors
from bumperlab.scenario import KinectConfig, Lidar2dConfig, StereoConfig, TofConfig, TrinocularConfig

SCHEMA_KEYS = set().union(*(set(m.model_fields) for m in (
    TrinocularConfig, StereoConfig, KinectConfig, TofConfig, Lidar2dConfig)))


def _config_reads(path: Path):
    """Attribute names read from ``config`` / ``cfg`` / ``c`` in a module:
    ``self.config.X``, ``cfg.X`` and ``getattr(self.config, "X", ...)``."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "getattr" \
                and len(node.args) >= 2 and isinstance(node.args[1], ast.Constant):
            target = node.args[0]
            if (getattr(target, "attr", None) == "config"
                    or getattr(target, "id", None) in ("config", "cfg")):
                yield node.lineno, node.args[1].value
        elif isinstance(node, ast.Attribute) and (
                getattr(node.value, "attr", None) == "config"
                or getattr(node.value, "id", None) in ("config", "cfg")):
            yield node.lineno, node.attr


def test_every_option_a_sensor_reads_is_in_the_schema():
    package = Path(bumperlab.sensors.__file__).parent
    reads = [(p.name, line, key) for p in sorted(package.glob("*.py"))
             for line, key in _config_reads(p)]
    assert len(reads) > 20                       # the scan sees the sensors' reads
    # model properties and methods (range_m, n_beams, rays_per_cast) count too
    allowed = SCHEMA_KEYS | {name for m in (TrinocularConfig, StereoConfig, KinectConfig,
                                            TofConfig, Lidar2dConfig) for name in dir(m)
                             if not name.startswith("_")}
    missing = [f"{f}:{line} reads {key!r}" for f, line, key in reads if key not in allowed]
    assert not missing, missing
