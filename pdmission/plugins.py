"""The plugin manager: loads every plugin from the ``pdmission`` entry-point group, failures isolated.

A plugin that fails to import, or whose hook raises or registers something invalid, is recorded as a
:class:`PluginFailure` (name and reason) and skipped; the others keep working. Set
``PDMISSION_LOAD_PLUGINS`` to a comma-separated list of entry-point names to load only those (an empty
value loads none), as tests do to switch installed plugins off.
"""

from __future__ import annotations

import importlib.metadata
import os
from dataclasses import dataclass, field
from typing import Any

import pluggy

from . import hookspecs
from .energy.base import EnergyModel
from .errors import MissionError
from .model.methods import DetectionMethod
from .plan.solvers import Role, Solver

ENTRY_POINT_GROUP = "pdmission"
LOAD_ENV = "PDMISSION_LOAD_PLUGINS"


@dataclass(frozen=True)
class PluginFailure:
    """A plugin that was skipped, and why."""

    plugin: str
    reason: str


@dataclass
class PluginInfo:
    """A loaded plugin: where it comes from and what it provided."""

    name: str
    distribution: str
    version: str
    provides: list[str] = field(default_factory=list)


@dataclass
class Registry:
    """Everything the loaded plugins provided, by name."""

    methods: dict[str, DetectionMethod] = field(default_factory=dict)
    solvers: dict[str, type[Solver]] = field(default_factory=dict)
    energy_models: dict[str, type[EnergyModel]] = field(default_factory=dict)
    plugins: dict[str, PluginInfo] = field(default_factory=dict)
    failures: list[PluginFailure] = field(default_factory=list)

    def method(self, name: str, field_path: str = "methods") -> DetectionMethod:
        """The detection method ``name``, or a :class:`MissionError` that lists the known ones."""
        if name not in self.methods:
            raise MissionError(self._unknown("detection method", name, self.methods), field=field_path)
        return self.methods[name]

    def solver(self, name: str, field_path: str = "pipeline") -> type[Solver]:
        """The solver class ``name``, or a :class:`MissionError` that lists the known ones."""
        if name not in self.solvers:
            raise MissionError(self._unknown("solver", name, self.solvers), field=field_path)
        return self.solvers[name]

    def energy_model(self, name: str, field_path: str = "energy.model") -> type[EnergyModel]:
        """The energy model class ``name``, or a :class:`MissionError` that lists the known ones."""
        if name not in self.energy_models:
            raise MissionError(self._unknown("energy model", name, self.energy_models), field=field_path)
        return self.energy_models[name]

    def _unknown(self, what: str, name: str, known: dict[str, Any]) -> str:
        reason = f"unknown {what} '{name}' (known: {', '.join(sorted(known)) or 'none'})"
        failed = [f for f in self.failures if f.plugin == name or name in f.reason]
        if failed:
            reason += f"; plugin '{failed[0].plugin}' failed to load: {failed[0].reason}"
        return reason


def plugin_manager() -> pluggy.PluginManager:
    """A plugin manager that knows pdmission's hook specifications and nothing else yet."""
    pm = pluggy.PluginManager("pdmission")
    pm.add_hookspecs(hookspecs)
    return pm


def load_entry_points(pm: pluggy.PluginManager) -> tuple[dict[str, PluginInfo], list[PluginFailure]]:
    """Register each plugin of the entry-point group; a plugin that fails to import is recorded and skipped."""
    wanted = os.environ.get(LOAD_ENV)
    allowed = None if wanted is None else {n.strip() for n in wanted.split(",") if n.strip()}
    infos: dict[str, PluginInfo] = {}
    failures: list[PluginFailure] = []
    for ep in sorted(importlib.metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        if (allowed is not None and ep.name not in allowed) or pm.is_blocked(ep.name) or pm.has_plugin(ep.name):
            continue
        dist = ep.dist
        info = PluginInfo(ep.name, dist.name if dist else "?", dist.version if dist else "?")
        try:
            pm.register(ep.load(), name=ep.name)
        except Exception as exc:  # noqa: BLE001 - any import error is the plugin's, not ours
            failures.append(PluginFailure(ep.name, f"import failed: {type(exc).__name__}: {exc}"))
            continue
        infos[ep.name] = info
    return infos, failures


def collect(pm: pluggy.PluginManager, infos: dict[str, PluginInfo] | None = None) -> Registry:
    """Call every plugin's hooks, one plugin at a time, so that one that raises cannot hide the others."""
    registry = Registry(plugins=dict(infos or {}))
    for plugin_name, plugin in pm.list_name_plugin():
        registry.plugins.setdefault(plugin_name, PluginInfo(plugin_name, "(in process)", "-"))
        for hook_name, add in (
            ("register_detection_methods", lambda obj, p=plugin_name: _add_method(registry, p, obj)),
            ("register_solvers", lambda obj, p=plugin_name: _add_solver(registry, p, obj)),
            ("register_energy_models", lambda obj, p=plugin_name: _add_energy_model(registry, p, obj)),
        ):
            for impl in getattr(pm.hook, hook_name).get_hookimpls():
                if impl.plugin is not plugin:
                    continue
                try:
                    impl.function(register=add)
                except Exception as exc:  # noqa: BLE001 - isolate the plugin
                    registry.failures.append(
                        PluginFailure(plugin_name, f"{hook_name} raised {type(exc).__name__}: {exc}")
                    )
    return registry


def _add_method(registry: Registry, plugin: str, method: object) -> None:
    if not isinstance(method, DetectionMethod):
        raise TypeError(f"expected a DetectionMethod, got {type(method).__name__}")
    if method.name in registry.methods:
        raise ValueError(f"detection method '{method.name}' is already registered by another plugin")
    registry.methods[method.name] = method
    registry.plugins[plugin].provides.append(f"method {method.name} ({method.title}, {method.sensor_mass:g} kg)")


def _add_solver(registry: Registry, plugin: str, solver: object) -> None:
    solver = _declared(solver, Solver, "solver", ("name", "role"))
    if not isinstance(solver.role, Role):
        raise TypeError(f"solver {solver.name} has role {solver.role!r}, not a Role")
    _unclaimed(registry.solvers, solver.name, "solver")
    registry.solvers[solver.name] = solver
    registry.plugins[plugin].provides.append(f"solver {solver.name} ({solver.role.value})")


def _add_energy_model(registry: Registry, plugin: str, model: object) -> None:
    model = _declared(model, EnergyModel, "energy model", ("name", "part_names"))
    _unclaimed(registry.energy_models, model.name, "energy model")
    registry.energy_models[model.name] = model
    registry.plugins[plugin].provides.append(f"energy model {model.name} ({', '.join(model.part_names)})")


def _declared(obj: object, base: type, what: str, attributes: tuple[str, ...]) -> Any:
    """``obj`` if it is a subclass of ``base`` that declares every one of ``attributes``, else a TypeError."""
    if not (isinstance(obj, type) and issubclass(obj, base)):
        article = "an" if base.__name__[0] in "AEIOU" else "a"
        raise TypeError(f"expected {article} {base.__name__} subclass, got {obj!r}")
    for attribute in attributes:
        if not hasattr(obj, attribute):
            raise TypeError(f"{what} {obj.__name__} declares no {attribute}")
    return obj


def _unclaimed(table: dict[str, Any], name: str, what: str) -> None:
    if name in table:
        raise ValueError(f"{what} '{name}' is already registered by another plugin")


def load_registry(extra: list[Any] | None = None, pm: pluggy.PluginManager | None = None) -> Registry:
    """Load the entry points (and any ``extra`` in-process plugins) and collect what they register."""
    pm = pm or plugin_manager()
    for plugin in extra or []:
        pm.register(plugin)
    infos, failures = load_entry_points(pm)
    registry = collect(pm, infos)
    registry.failures[:0] = failures
    return registry

