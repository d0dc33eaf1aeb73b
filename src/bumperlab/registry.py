"""Registries of the kinds a newcomer extends: each name written once, its code loaded on use.

A :class:`Registry` maps names to objects (a stereo method, a sensor class).
An entry is the object itself or a ``"module:attribute"`` text imported on
first use, so the scenario, which every command reads, learns the allowed
names without importing a stage. Entries come from the built-in tables below,
from :meth:`Registry.register` calls (a test, a script), and from the entry
points of installed packages in the registry's group (a plugin, as Pandora's
``pandora.plugin``), e.g. in a plugin's ``pyproject.toml``::

    [project.entry-points."bumperlab.stereo_methods"]
    my-method = "my_package.stereo:METHOD"

This module imports no stage (it is one of the foundations of
``tests/test_layering.py``); CONTRIBUTING.md has the recipes.
"""

from __future__ import annotations

import importlib
import re
import warnings
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any

#: What a registered name may look like (a scenario value, a folder-safe word).
NAME_PATTERN = re.compile(r"^[a-z0-9][a-z0-9_.-]{0,63}$")


def load_target(target: Any) -> Any:
    """The object an entry names: ``"module:attribute"`` imported, else the entry itself.

    Parameters
    ----------
    target : object or str
        A ``"package.module:name"`` text (the attribute may be dotted), or
        any other object, returned as it is.

    Returns
    -------
    object
        The attribute of the imported module, or ``target``.
    """
    if not isinstance(target, str):
        return target
    module_name, _, attr = target.partition(":")
    obj = importlib.import_module(module_name)
    for part in attr.split(".") if attr else ():
        obj = getattr(obj, part)
    return obj


class Registry(Mapping):
    """Names of one kind and their objects, loaded on first use (a read-only mapping).

    Parameters
    ----------
    kind : str
        What the names are, for messages ("stereo method").
    builtin : dict, optional
        name → object or ``"module:attribute"``, in the order names are listed.
    group : str, optional
        Entry-point group read once, when a name is asked for that is neither
        built in nor registered, or when the names are listed; a built-in or
        registered name wins over a plugin's of the same name.

    Examples
    --------
    >>> shapes = Registry("shape", {"round": "math:pi"})
    >>> _ = shapes.register("square", 4.0)
    >>> shapes.names(), round(shapes["round"], 2), "hexagon" in shapes
    (('round', 'square'), 3.14, False)
    """

    def __init__(self, kind: str, builtin: dict[str, Any] | None = None, *,
                 group: str | None = None):
        self.kind = kind
        self.group = group
        self._entries: dict[str, Any] = {}
        self._loaded: dict[str, Any] = {}
        self._plugins_read = group is None     # entry points are read on first use
        for name, target in (builtin or {}).items():
            self._entries[self._checked(name)] = target

    def _checked(self, name: object) -> str:
        if not isinstance(name, str) or not NAME_PATTERN.match(name):
            raise ValueError(f"{self.kind} name {name!r}: use lower-case letters, digits, "
                             "'-', '_' or '.' (at most 64)")
        return name

    def _read_plugins(self) -> None:
        if self._plugins_read:
            return
        self._plugins_read = True
        from importlib import metadata   # on first use only (commands that never ask skip it)

        for ep in metadata.entry_points(group=self.group):
            if NAME_PATTERN.match(ep.name):
                self._entries.setdefault(ep.name, ep.value)
            else:
                warnings.warn(f"{self.kind} {ep.name!r} of entry point group {self.group!r} "
                              "ignored: not a valid name", stacklevel=2)

    def register(self, name: str, target: Any = None, *, replace: bool = False):
        """Add ``name``; without ``target``, a decorator that registers what it decorates.

        Parameters
        ----------
        name : str
            Lower-case letters, digits, ``-``, ``_``, ``.`` (:data:`NAME_PATTERN`).
        target : object or str, optional
            The object, or ``"module:attribute"`` to import on first use.
        replace : bool
            Replace an entry of that name (else a second one is refused).

        Returns
        -------
        object
            ``target`` (or the decorator).

        Raises
        ------
        ValueError
            A malformed name, or one registered already without ``replace``.
        """
        if target is None:
            return lambda obj: self.register(name, obj, replace=replace)
        self._checked(name)
        if name in self._entries and not replace:
            raise ValueError(f"{self.kind} {name!r} is registered already (replace=True "
                             "replaces it)")
        self._entries[name] = target
        self._loaded.pop(name, None)
        return target

    def unregister(self, name: str) -> None:
        """Remove ``name`` (e.g. what a test registered).

        Raises
        ------
        KeyError
            ``name`` is not registered.
        """
        if name not in self:
            raise KeyError(self.unknown(name))
        del self._entries[name]
        self._loaded.pop(name, None)

    @contextmanager
    def patched(self, name: str, target: Any = None):
        """Within a ``with`` block, ``name`` is ``target`` (None: not registered); for tests.

        Parameters
        ----------
        name : str
            A registered name or a new one.
        target : object or str, optional
            What ``name`` maps to inside the block; None removes it there.

        Yields
        ------
        Registry
            This registry; on exit ``name`` is restored as it was.
        """
        self._read_plugins()
        entries, loaded = dict(self._entries), dict(self._loaded)
        self._loaded.pop(name, None)
        if target is None:
            self._entries.pop(name, None)
        else:
            self._entries[self._checked(name)] = target
        try:
            yield self
        finally:   # the entries as they were, in their order
            self._entries.clear()
            self._entries.update(entries)
            self._loaded.clear()
            self._loaded.update(loaded)

    def names(self) -> tuple[str, ...]:
        """The registered names: the built-in ones in order, then the others."""
        self._read_plugins()
        return tuple(self._entries)

    def unknown(self, name: object) -> str:
        """The message for a name that is not registered (it lists the names)."""
        return f"unknown {self.kind} {name!r}; one of {', '.join(self.names())}"

    def __contains__(self, name: object) -> bool:
        # without loading the entry; the plugins are looked at only for a
        # name that is neither built in nor registered
        if name in self._entries:
            return True
        self._read_plugins()
        return name in self._entries

    def __getitem__(self, name: str) -> Any:
        if name not in self._loaded:
            if name not in self:
                raise KeyError(self.unknown(name))
            self._loaded[name] = load_target(self._entries[name])
        return self._loaded[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}: {', '.join(self.names())})"


#: Stereo methods, the scenario's ``sensors[].method``: name →
#: :class:`bumperlab.stereo.registry.Method`.
STEREO_METHODS = Registry("stereo method", {
    "sparse-edge": "bumperlab.stereo.sparse_edge:METHOD",
    "dense": "bumperlab.stereo.dense:METHOD",
    "dense-rowcol": "bumperlab.stereo.rowcol:METHOD",
    "poi-ssd": "bumperlab.stereo.poi:SSD_METHOD",
    "poi-vnc": "bumperlab.stereo.poi:VNC_METHOD",
    "poi-ssd-vnc": "bumperlab.stereo.poi:SSD_VNC_METHOD",
}, group="bumperlab.stereo_methods")

#: Simulated sensors by the scenario's ``sensors[].kind``: name → the sensor
#: class, built as ``cls(name=..., config=...)`` (:func:`bumperlab.sensors.make_sensor`).
SENSORS = Registry("sensor kind", {
    "trinocular": "bumperlab.sensors.trinocular:TrinocularCamera",
    "stereo": "bumperlab.sensors.trinocular:StereoCamera",
    "kinect": "bumperlab.sensors.kinect:Kinect",
    "tof": "bumperlab.sensors.tof:TofCamera",
    "lidar2d": "bumperlab.sensors.lidar2d:Lidar2D",
}, group="bumperlab.sensors")

#: Environment presets, the scenario's ``environment.preset``: name →
#: :class:`bumperlab.world.environments.Preset`.
ENVIRONMENT_PRESETS = Registry("environment preset", {
    "corridor": "bumperlab.world.environments:CORRIDOR",
    "workshop": "bumperlab.world.environments:WORKSHOP",
    "basement": "bumperlab.world.environments:BASEMENT",
    "open-hall": "bumperlab.world.environments:OPEN_HALL",
    "warehouse": "bumperlab.world.environments:WAREHOUSE",
}, group="bumperlab.environments")

#: Rig models, the scenario's ``rig.model``: name → a function
#: ``(surface, path_width_m) -> (items, reflector_offset)`` in the rig's frame,
#: or None for ``"none"`` (:func:`bumperlab.rig.catalogue.build_rig`).
RIG_MODELS = Registry("rig model", {
    "paper4": "bumperlab.rig.catalogue:paper4_items",
    "paper3": "bumperlab.rig.catalogue:paper3_items",
    "en1525": "bumperlab.rig.catalogue:en1525_items",
    "b56.5-2012": "bumperlab.rig.catalogue:b56_5_items",
    "iso3691-4": "bumperlab.rig.catalogue:iso3691_4_items",
    "pallet": "bumperlab.rig.catalogue:pallet_items",
    "none": None,
}, group="bumperlab.rigs")

#: Spatial models of the evaluation, the scenario's ``evaluation.model``: name →
#: ``(cloud, angular_resolution, settings, surface=None) -> SpatialModel``.
EVALUATION_MODELS = Registry("evaluation model", {
    "grid": "bumperlab.evaluation.evaluate:grid_model",
    "ndt": "bumperlab.evaluation.evaluate:ndt_model",
}, group="bumperlab.evaluation_models")
