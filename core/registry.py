"""Plugin discovery and construction through pluggy.

Built-in plugins register through the entry-point group ``blastfsi`` exactly like third-party
ones (see ``pyproject.toml``). :func:`get_registry` loads them once per process.
"""

from __future__ import annotations

import inspect
import logging
from collections.abc import Callable
from importlib import metadata

import attrs
import pluggy

from . import hookspecs, plugin_checks
from .errors import InterfaceError, PluginError, SceneError, did_you_mean

log = logging.getLogger(__name__)

#: hook name for each component kind
KIND_HOOKS = {
    "background": "blastfsi_background_solvers",
    "solid": "blastfsi_solids",
    "coupling": "blastfsi_couplings",
    "material": "blastfsi_materials",
    "damage": "blastfsi_damage_models",
    "gas": "blastfsi_gas_models",
}


@attrs.frozen
class Component:
    """One buildable thing a plugin offers.

    ``name`` is what a scene writes in ``type = "..."``; ``config`` a frozen attrs class of its
    parameters; ``build`` the constructor (its kind's factory Protocol in ``core/hookspecs.py``;
    both are checked when the plugin is loaded);
    ``interface`` the ABC the built object must implement (checked at build time);
    ``example`` returns a small valid config, which the conformance suite
    (``blastfsi.core.testing``) builds for every registered component.
    """

    kind: str
    name: str
    config: type
    build: Callable
    summary: str = ""
    interface: type | None = None
    example: Callable | None = None


@attrs.frozen
class PluginInfo:
    name: str
    module: str
    distribution: str
    version: str


class Registry:
    """The components offered by every registered plugin, by kind and name."""

    def __init__(self):
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        self.plugins: list[PluginInfo] = []
        self._components: dict[str, dict[str, Component]] | None = None
        self._owner: dict[tuple[str, str], PluginInfo] = {}
        self._offered: dict[str, dict[str, list[Component]]] = {}
        #: plugins of the entry-point group that failed to load: {name: PluginError}
        self.failed: dict[str, PluginError] = {}

    def register(self, module, name: str | None = None, distribution: str = "(local)",
                 version: str = "") -> None:
        """Register a plugin module or object (used for entry points and for tests) and check
        what it offers (:mod:`.plugin_checks`); a bad plugin raises PluginError and stays out."""
        name = name or getattr(module, "__name__", repr(module))
        try:
            self.pm.register(module, name=name)
        except ValueError as err:
            raise PluginError(f"plugin {name!r} cannot be registered: {err}") from None
        except pluggy.PluginValidationError as err:
            raise PluginError(f"plugin {name!r} is invalid: {err}") from None
        try:
            offered = self._check(module, name)
        except BaseException:
            self.pm.unregister(module)
            raise
        info = PluginInfo(name, getattr(module, "__name__", name), distribution, version)
        self.plugins.append(info)
        self._offered[name] = offered
        self._components = None

    def _check(self, module, name: str) -> dict[str, list[Component]]:
        try:
            self.pm.check_pending()
        except pluggy.PluginValidationError as err:
            raise PluginError(f"plugin {name!r}: {err}; the hooks are "
                              f"{', '.join(plugin_checks.hook_names())}") from None
        callers = self.pm.get_hookcallers(module) or []
        plugin_checks.check_hook_functions(module, name, {hc.name for hc in callers})
        hook_kind = {hook: kind for kind, hook in KIND_HOOKS.items()}
        offered: dict[str, list[Component]] = {}
        for caller in callers:
            kind = hook_kind[caller.name]
            for impl in caller.get_hookimpls():
                if impl.plugin is module:
                    offered[kind] = plugin_checks.check_offer(name, caller.name, kind,
                                                              impl.function(), Component)
        return offered

    def load_entry_points(self) -> None:
        """Register every plugin of the entry-point group. One that fails to import or to pass
        the load checks is logged and kept in :attr:`failed` (its error is repeated when a scene
        asks for a type it does not find), so a broken plugin does not hide the others."""
        for ep in metadata.entry_points(group=hookspecs.PROJECT):
            if self.pm.has_plugin(ep.name):
                continue
            dist = ep.dist.name if ep.dist else "(unknown)"
            version = ep.dist.version if ep.dist else ""
            try:
                self.register(ep.load(), name=ep.name, distribution=dist, version=version)
            except Exception as err:  # a broken third-party plugin must not hide the others
                if not isinstance(err, PluginError):
                    err = PluginError(f"plugin {ep.name!r} ({ep.value}) failed to load: "
                                      f"{type(err).__name__}: {err}")
                log.warning("%s", err)
                self.failed[ep.name] = err

    def _collect(self) -> dict[str, dict[str, Component]]:
        if self._components is not None:
            return self._components
        table: dict[str, dict[str, Component]] = {k: {} for k in KIND_HOOKS}
        for info in self.plugins:
            for kind, comps in self._offered[info.name].items():
                for comp in comps:
                    if comp.name in table[kind]:
                        other = self._owner[(kind, comp.name)]
                        raise PluginError(
                            f"{kind} {comp.name!r} is registered twice (by {info.name!r} and "
                            f"{other.name!r}); rename one of them")
                    table[kind][comp.name] = comp
                    self._owner[(kind, comp.name)] = info
        self._components = table
        return table

    def names(self, kind: str) -> list[str]:
        return sorted(self._collect()[kind])

    def components(self, kind: str) -> list[Component]:
        return [self._collect()[kind][n] for n in self.names(kind)]

    def owner(self, kind: str, name: str) -> PluginInfo | None:
        self._collect()
        return self._owner.get((kind, name))

    def get(self, kind: str, name: str, path: str = "") -> Component:
        """The component ``name`` of ``kind``; unknown names answer with the registered ones."""
        if kind not in KIND_HOOKS:
            raise PluginError(f"unknown component kind {kind!r}; {did_you_mean(kind, KIND_HOOKS)}")
        table = self._collect()[kind]
        if name not in table:
            hint = did_you_mean(name, table)
            if self.failed:
                hint += "; plugins that failed to load: " + "; ".join(
                    str(err) for err in self.failed.values())
            raise SceneError(path or kind, f"unknown {kind} type", value=name, hint=hint)
        return table[name]

    def name_of(self, config, path: str = "") -> str:
        """The name of the one component whose config class is ``config``'s own class."""
        found = [c.name for k in KIND_HOOKS for c in self.components(k) if type(config) is c.config]
        if len(found) != 1:
            what = "no registered component has" if not found else \
                f"components {', '.join(found)} share"
            raise SceneError(path or "type", f"{what} config class {type(config).__name__}",
                             hint="give the name: ComponentSpec(name, config)")
        return found[0]

    def check_name(self, name: str, config, path: str = "") -> None:
        """A registered ``name`` whose config class ``config`` is not an instance of (in any
        kind) is a SceneError; names this registry does not know are left to the scene's own."""
        classes = [c.config for k in KIND_HOOKS for c in self.components(k) if c.name == name]
        if classes and not any(isinstance(config, cls) for cls in classes):
            raise SceneError(path or "type", f"{name!r} takes a {classes[0].__name__}, not a "
                             f"{type(config).__name__}", value=name,
                             hint=f"ComponentSpec({type(config).__name__}(...)) alone names "
                             "the component after its config")

    def build_nested(self, config, path: str = "") -> dict:
        """Build the components nested in ``config`` (its ``component_field`` entries, e.g. a
        fluid's gas) through this registry: ``{field name: built component}``. A scene hands
        them to the part's ``build`` (``parts``), so no part looks up a registry itself."""
        parts = {}
        for field in attrs.fields(type(config)):
            kind = field.metadata.get("kind")
            if kind is not None:
                spec = getattr(config, field.name)
                parts[field.name] = self.build(kind, spec.type, spec.config,
                                               path=f"{path}.{field.name}.type".lstrip("."))
        return parts

    def build(self, kind: str, name: str, config, *args, path: str = ""):
        """Build a component and check that the result implements its interface."""
        comp = self.get(kind, name, path)
        if comp.build is None:
            raise PluginError(f"{kind} {name!r} is config-only (its Component has no build)")
        try:
            obj = comp.build(config, *args)
        except TypeError as err:
            if "abstract" not in str(err):
                raise
            raise InterfaceError(f"{kind} {name!r}: {err}; implement the missing methods of "
                                 f"{comp.interface.__name__ if comp.interface else 'its interface'}"
                                 ) from None
        if comp.interface is not None:
            check_implements(obj, comp.interface, f"{kind} {name!r}")
        return obj


def check_implements(obj, interface: type, what: str) -> None:
    """Raise InterfaceError naming the abstract methods that ``obj``'s class leaves out, or the
    attributes the interface declares (annotated, with no class default) that ``obj`` lacks."""
    if isinstance(obj, interface):
        missing = sorted(getattr(type(obj), "__abstractmethods__", ()))
        if not missing:
            unset = declared_attributes_missing(obj, interface)
            if unset:
                raise InterfaceError(f"{what}: {type(obj).__name__} does not set "
                                     f"{', '.join(unset)} of {interface.__name__}; set them "
                                     "when it is built (the interface's docstrings say what "
                                     "they hold)")
            return
    else:
        missing = sorted(name for name, member in inspect.getmembers(interface)
                         if getattr(member, "__isabstractmethod__", False)
                         and not hasattr(obj, name))
        if not missing:
            raise InterfaceError(f"{what}: built object {type(obj).__name__} is not a "
                                 f"{interface.__name__}; subclass it")
    raise InterfaceError(f"{what}: {type(obj).__name__} does not implement "
                         f"{', '.join(missing)} of {interface.__name__}; add these methods")


def declared_attributes_missing(obj, interface: type) -> list[str]:
    """The attributes ``interface`` declares by annotation alone (no class default) that
    ``obj`` does not have: e.g. a solid built without the ``levels`` it was built for."""
    declared = inspect.get_annotations(interface)
    return sorted(name for name in declared
                  if not hasattr(interface, name) and not hasattr(obj, name))


_REGISTRY: Registry | None = None


def get_registry(reload: bool = False) -> Registry:
    """The process-wide registry with every entry-point plugin loaded."""
    global _REGISTRY
    if _REGISTRY is None or reload:
        reg = Registry()
        reg.load_entry_points()
        _REGISTRY = reg
    return _REGISTRY
