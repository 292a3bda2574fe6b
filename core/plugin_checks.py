"""Checks of a plugin when it is loaded, so that its mistakes surface as a PluginError that names
the plugin (and the component and parameter), not later as ``unknown gas type`` or a TypeError.

* every function named ``blastfsi_*`` is a hook of :mod:`.hookspecs` and carries ``@hookimpl``
  (pluggy alone registers nothing for an undecorated function and accepts a misnamed one);
* the plugin implements at least one hook;
* each hook returns a list of :class:`~.registry.Component` of the hook's kind;
* each config is a frozen attrs class;
* each ``build`` can be called the way its kind's factory Protocol (:data:`.hookspecs.FACTORIES`)
  says.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

import attrs

from . import hookspecs
from .errors import PluginError, did_you_mean

_HOOK_PREFIX = hookspecs.PROJECT + "_"


def hook_names() -> list[str]:
    return [n for n in dir(hookspecs) if n.startswith(_HOOK_PREFIX)]


def check_hook_functions(plugin, name: str, implemented: set[str]) -> None:
    """Undecorated or misnamed hook functions, and plugins that implement no hook."""
    known = hook_names()
    for attr in dir(plugin):
        if not attr.startswith(_HOOK_PREFIX) or not callable(getattr(plugin, attr, None)):
            continue
        if attr not in known:
            raise PluginError(f"plugin {name!r}: {attr} is not a blastfsi hook; "
                              f"{did_you_mean(attr, known)}")
        if attr not in implemented:
            raise PluginError(f"plugin {name!r}: {attr} is not decorated with @hookimpl "
                              "(from blastfsi.core.hookspecs import hookimpl), so it registers "
                              "nothing")
    if not implemented:
        raise PluginError(f"plugin {name!r} implements no blastfsi hook; the hooks are "
                          f"{', '.join(known)}, each decorated with @hookimpl")


def check_offer(plugin: str, hook: str, kind: str, offered, component_type: type) -> list:
    """The components one hook of ``plugin`` returned, each checked."""
    if isinstance(offered, component_type):
        raise PluginError(f"plugin {plugin!r}: {hook} returned a bare Component "
                          f"({offered.name!r}); return a list of them: [Component(...)]")
    if offered is None:
        return []
    if not isinstance(offered, list | tuple):
        raise PluginError(f"plugin {plugin!r}: {hook} must return a list of Component "
                          f"entries (got {type(offered).__name__})")
    for comp in offered:
        if not isinstance(comp, component_type):
            raise PluginError(f"plugin {plugin!r}: {hook} must return Component entries "
                              f"(got {type(comp).__name__}: {comp!r})")
        what = f"plugin {plugin!r}, {comp.kind} {comp.name!r}"
        if comp.kind != kind:
            raise PluginError(f"{what}: returned by {hook}, which offers kind {kind!r}; "
                              f"move it to the hook of kind {comp.kind!r}")
        check_config(comp.config, what)
        check_build(comp.build, kind, what)
        for field in ("interface", "example"):
            value = getattr(comp, field)
            if value is not None and not callable(value):
                raise PluginError(f"{what}: {field} must be a class or callable "
                                  f"(got {value!r})")
    return list(offered)


def check_config(config: type, what: str) -> None:
    if not (isinstance(config, type) and attrs.has(config)):
        raise PluginError(f"{what}: config must be an attrs class decorated with @attrs.frozen "
                          f"(got {config!r})")
    # attrs gives a frozen class its own __setattr__ that raises FrozenInstanceError
    if getattr(config.__setattr__, "__name__", "") != "_frozen_setattrs":
        raise PluginError(f"{what}: config {config.__name__} is mutable; decorate it with "
                          "@attrs.frozen so a scene's parameters cannot change under a run")


def factory_parameters(kind: str) -> list[str]:
    """The positional arguments ``build`` of ``kind`` receives, from its factory Protocol."""
    sig = inspect.signature(hookspecs.FACTORIES[kind].__call__)
    return [p for p in sig.parameters if p != "self"]


def check_build(build: Callable | None, kind: str, what: str) -> None:
    """``build`` must accept the positional arguments of its kind and require no others; None
    marks a config-only component (scenes validate it, nothing builds it: test registries)."""
    if build is None:
        return
    if not callable(build):
        raise PluginError(f"{what}: build must be callable (got {build!r})")
    try:
        sig = inspect.signature(build)
    except (TypeError, ValueError):  # a builtin without a signature: nothing to check
        return
    given = factory_parameters(kind)
    call = f"build({', '.join(given)})"
    try:
        sig.bind(*given)
    except TypeError:
        params = list(sig.parameters.values())
        positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
        star = any(p.kind == p.VAR_POSITIONAL for p in params)
        extra = [p for p in params if p.default is p.empty and p.kind != p.VAR_POSITIONAL
                 and p.kind != p.VAR_KEYWORD and (p not in positional
                                                  or positional.index(p) >= len(given))]
        if extra:
            raise PluginError(f"{what}: build parameter {extra[0].name!r} is never passed; "
                              f"a {kind} is built as {call}") from None
        if not star and len(positional) < len(given):
            missing = given[len(positional)]
            raise PluginError(f"{what}: build takes no parameter for {missing!r}; a {kind} is "
                              f"built as {call}") from None
        raise PluginError(f"{what}: build cannot be called as {call}") from None
