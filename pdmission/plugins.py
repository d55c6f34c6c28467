"""The plugin manager: loads every plugin from the ``pdmission`` entry-point group, failures isolated.

A plugin that fails to import, or whose hook raises or registers something invalid, is recorded as a
:class:`PluginFailure` (name, reason and distribution) and skipped; the others keep working. A name that
two plugins register is refused for both, so that no plugin silently replaces another's; which plugin
(distribution and version) supplied each name is kept, for reports (see ``docs/robustness.md``). Set
``PDMISSION_LOAD_PLUGINS`` to a comma-separated list of entry-point names to load only those (an empty
value loads none), as tests do to switch installed plugins off.

A plugin may register a solver or energy model by import path and name,
``register("pkg.module:Class", name="x")``, instead of the class itself: the class is then imported the
first time a mission names it (a run pays only for the solvers and energy model it uses), and a failure
to import it is recorded then. :meth:`Registry.load_all` imports every one, as ``pdmission plugins`` does.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import pluggy

from . import hookspecs
from .energy.base import EnergyModel
from .errors import MissionError
from .model.methods import DetectionMethod
from .roles import Role, Solver

ENTRY_POINT_GROUP = "pdmission"
LOAD_ENV = "PDMISSION_LOAD_PLUGINS"


@dataclass(frozen=True)
class PluginFailure:
    """A plugin that was skipped (or a name refused), why, and the distribution it came from."""

    plugin: str
    reason: str
    distribution: str = ""
    conflict: bool = False
    """Whether this is a name two plugins registered (``plugin`` then lists both), not a plugin that failed."""

    def line(self) -> str:
        """The failure in one line (a reason that spans lines, as an import error's may, joined), naming the
        distribution."""
        reason = " ".join(self.reason.split())
        if self.conflict:
            return f"name refused: {reason}"
        return f"plugin '{self.plugin}' ({self.distribution or 'unknown distribution'}) skipped: {reason}"


@dataclass
class PluginInfo:
    """A loaded plugin: where it comes from and what it provided."""

    name: str
    distribution: str
    version: str
    provides: list[str] = field(default_factory=list)

    @property
    def origin(self) -> str:
        """``distribution version``, as reports record it."""
        return f"{self.distribution} {self.version}"


@dataclass(frozen=True)
class ClassPath:
    """A class registered by ``module:Class`` under its name, imported on first look-up."""

    path: str
    name: str
    plugin: str


class Classes(Mapping[str, type]):
    """Registered classes by name; one registered as a :class:`ClassPath` is imported on first look-up.

    Listing names and ``in`` import nothing; a look-up (``table[name]``, ``get``) imports the class,
    checks that it is what it was registered as, and keeps it; or records why not in :attr:`failed` and
    answers as if it were absent.
    """

    def __init__(self, check: Any) -> None:
        self._check = check
        self._classes: dict[str, type | ClassPath] = {}
        self.failed: list[PluginFailure] = []

    def __setitem__(self, name: str, value: type | ClassPath) -> None:
        self._classes[name] = value

    def loaded(self, name: str) -> bool:
        """Whether a look-up of ``name`` would import nothing."""
        return not isinstance(self._classes.get(name), ClassPath)

    def __iter__(self) -> Iterator[str]:
        return iter(self._classes)

    def __len__(self) -> int:
        return len(self._classes)

    def __getitem__(self, name: str) -> type:
        value = self._classes[name]
        if not isinstance(value, ClassPath):
            return value
        module, _, attribute = value.path.partition(":")
        try:
            _, declared, cls, _ = self._check(getattr(importlib.import_module(module), attribute))
            if declared != name:
                raise TypeError(f"registered as '{name}' but {cls.__name__} declares name '{declared}'")
        except Exception as exc:  # noqa: BLE001 - any import or declaration error is the plugin's
            del self._classes[name]
            self.failed.append(PluginFailure(value.plugin, f"{name} ({value.path}): {type(exc).__name__}: {exc}"))
            raise KeyError(name) from exc
        self._classes[name] = cls
        return cls


KINDS = {"methods": "detection method", "solvers": "solver", "energy_models": "energy model"}
"""The registry's tables and what each holds."""


@dataclass
class Registry:
    """Everything the loaded plugins provided, by name, and which plugin provided each."""

    methods: dict[str, DetectionMethod] = field(default_factory=dict)
    solvers: Classes = field(default_factory=lambda: Classes(_solver))
    energy_models: Classes = field(default_factory=lambda: Classes(_energy_model))
    plugins: dict[str, PluginInfo] = field(default_factory=dict)
    failures: list[PluginFailure] = field(default_factory=list)
    providers: dict[tuple[str, str], str] = field(default_factory=dict)
    """(table, name) → the plugin that registered it."""
    conflicts: dict[tuple[str, str], str] = field(default_factory=dict)
    """(table, name) → why the name is refused: two plugins registered it."""

    def method(self, name: str, field_path: str = "methods") -> DetectionMethod:
        """The detection method ``name``, or a :class:`MissionError` that lists the known ones."""
        return self._lookup("methods", name, field_path)

    def solver(self, name: str, field_path: str = "pipeline") -> type[Solver]:
        """The solver class ``name``, or a :class:`MissionError` that lists the known ones."""
        return self._lookup("solvers", name, field_path)

    def energy_model(self, name: str, field_path: str = "energy.model") -> type[EnergyModel]:
        """The energy model class ``name``, or a :class:`MissionError` that lists the known ones."""
        return self._lookup("energy_models", name, field_path)

    def origin(self, table: str, name: str) -> str:
        """``distribution version`` of the plugin that supplied ``name`` in ``table`` (``methods``, ``solvers``,
        ``energy_models``)."""
        plugin = self.providers.get((table, name))
        return self.plugins[plugin].origin if plugin in self.plugins else "(unknown)"

    def load_all(self) -> Registry:
        """Import every class registered by path (failures join :attr:`failures`), e.g. to list them all."""
        for table in (self.solvers, self.energy_models):
            for name in list(table):
                table.get(name)
        self._note_failures()
        for info in self.plugins.values():
            info.provides = [self._described(entry) for entry in info.provides]
        return self

    def _described(self, entry: str) -> str:
        """A path-registered class's 'provides' line, with its role or parts once it is imported."""
        what, _, name = entry.rpartition(" ")
        if what == "solver" and name in self.solvers and self.solvers.loaded(name):
            return f"{entry} ({self.solvers[name].role.value})"
        if what == "energy model" and name in self.energy_models and self.energy_models.loaded(name):
            return f"{entry} ({', '.join(self.energy_models[name].part_names)})"
        return entry

    def _note_failures(self) -> None:
        """Move failed look-ups of path-registered classes into :attr:`failures`, once each."""
        for table in (self.solvers, self.energy_models):
            for failure in table.failed:
                info = self.plugins.get(failure.plugin)
                failure = replace(failure, distribution=info.origin if info else "")
                if failure not in self.failures:
                    self.failures.append(failure)

    def _lookup(self, table: str, name: str, field_path: str) -> Any:
        known: Mapping[str, Any] = getattr(self, table)
        if known.get(name) is not None:
            return known[name]
        self._note_failures()
        if (table, name) in self.conflicts:
            raise MissionError(self.conflicts[table, name], field=field_path)
        raise MissionError(self._unknown(KINDS[table], name, known), field=field_path)

    def _unknown(self, what: str, name: str, known: Mapping[str, Any]) -> str:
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
            failures.append(PluginFailure(ep.name, f"import failed: {type(exc).__name__}: {exc}", info.origin))
            continue
        infos[ep.name] = info
    return infos, failures


def collect(pm: pluggy.PluginManager, infos: dict[str, PluginInfo] | None = None) -> Registry:
    """Call every plugin's hooks, one plugin at a time, so that one that raises cannot hide the others; a name two
    plugins register is refused for both (neither can be used until one is removed), whichever loaded first."""
    registry = Registry(plugins=dict(infos or {}))
    claims: dict[tuple[str, str], list[tuple[str, Any, str]]] = {}
    for plugin_name, plugin in pm.list_name_plugin():
        info = registry.plugins.setdefault(plugin_name, PluginInfo(plugin_name, "(in process)", "-"))
        for hook_name, check in (
            ("register_detection_methods", _method),
            ("register_solvers", _solver),
            ("register_energy_models", _energy_model),
        ):
            for impl in getattr(pm.hook, hook_name).get_hookimpls():
                if impl.plugin is not plugin:
                    continue

                def add(obj: object, name: str | None = None, p: str = plugin_name, check: Any = check) -> None:
                    table, name, value, line = _by_path(check, obj, name, p) if name else check(obj)
                    claims.setdefault((table, name), []).append((p, value, line))

                try:
                    impl.function(register=add)
                except Exception as exc:  # noqa: BLE001 - isolate the plugin
                    registry.failures.append(
                        PluginFailure(plugin_name, f"{hook_name} raised {type(exc).__name__}: {exc}", info.origin)
                    )
    for (table, name), claimants in claims.items():
        if len(claimants) > 1:
            _refuse(registry, table, name, [p for p, _, _ in claimants])
            continue
        plugin, value, line = claimants[0]
        getattr(registry, table)[name] = value
        registry.providers[table, name] = plugin
        registry.plugins[plugin].provides.append(line)
    return registry


def _refuse(registry: Registry, table: str, name: str, plugins: list[str]) -> None:
    """``name`` is registered by every one of ``plugins``: refused for all, in one line naming each."""
    who = " and ".join(f"{registry.plugins[p].origin} (plugin '{p}')" for p in plugins)
    reason = f"{KINDS[table]} '{name}' is registered by both {who}; neither is used until one is uninstalled"
    registry.conflicts[table, name] = reason
    registry.failures.append(
        PluginFailure(", ".join(plugins), reason, ", ".join(registry.plugins[p].origin for p in plugins), conflict=True)
    )


def _by_path(check: Any, path: object, name: str, plugin: str) -> tuple[str, str, ClassPath, str]:
    """A solver or energy model registered as ``register("module:Class", name=...)``, imported when looked up."""
    table = {_solver: "solvers", _energy_model: "energy_models"}.get(check)
    if table is None:
        raise TypeError("only solvers and energy models may be registered by path")
    if not isinstance(path, str) or ":" not in path:
        raise TypeError(f"a {KINDS[table]} registered by name needs a 'module:Class' path, got {path!r}")
    return table, name, ClassPath(path, name, plugin), f"{KINDS[table]} {name}"


def _method(method: object) -> tuple[str, str, Any, str]:
    if not isinstance(method, DetectionMethod):
        raise TypeError(f"expected a DetectionMethod, got {type(method).__name__}")
    return "methods", method.name, method, f"method {method.name} ({method.title}, {method.sensor_mass:g} kg)"


def _solver(solver: object) -> tuple[str, str, Any, str]:
    solver = _declared(solver, Solver, "solver", ("name", "role"))
    if not isinstance(solver.role, Role):
        raise TypeError(f"solver {solver.name} has role {solver.role!r}, not a Role")
    return "solvers", solver.name, solver, f"solver {solver.name} ({solver.role.value})"


def _energy_model(model: object) -> tuple[str, str, Any, str]:
    model = _declared(model, EnergyModel, "energy model", ("name", "part_names"))
    return "energy_models", model.name, model, f"energy model {model.name} ({', '.join(model.part_names)})"


def _declared(obj: object, base: type, what: str, attributes: tuple[str, ...]) -> Any:
    """``obj`` if it is a subclass of ``base`` that declares every one of ``attributes``, else a TypeError."""
    if not (isinstance(obj, type) and issubclass(obj, base)):
        article = "an" if base.__name__[0] in "AEIOU" else "a"
        raise TypeError(f"expected {article} {base.__name__} subclass, got {obj!r}")
    for attribute in attributes:
        if not hasattr(obj, attribute):
            raise TypeError(f"{what} {obj.__name__} declares no {attribute}")
    return obj


def load_registry(extra: list[Any] | None = None, pm: pluggy.PluginManager | None = None) -> Registry:
    """Load the entry points (and any ``extra`` in-process plugins) and collect what they register."""
    pm = pm or plugin_manager()
    for plugin in extra or []:
        pm.register(plugin)
    infos, failures = load_entry_points(pm)
    registry = collect(pm, infos)
    registry.failures[:0] = failures
    return registry

