"""A plugin's mistakes give a PluginError naming the plugin when it is loaded, not later."""

import types

import attrs
import pytest

from blastfsi.core import registry as registry_module
from blastfsi.core.errors import PluginError, SceneError
from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.registry import Component, Registry


@attrs.frozen
class GoodConfig:
    gamma: float = 1.4


@attrs.define
class MutableConfig:
    gamma: float = 1.4


class PlainConfig:
    gamma = 1.4


def build_gas(config):
    return object()


def plugin(**hooks):
    """A plugin module whose attributes are ``hooks`` (functions, decorated or not)."""
    return types.SimpleNamespace(**hooks)


def gas_hook(*components):
    @hookimpl
    def blastfsi_gas_models():
        return list(components)
    return blastfsi_gas_models


def load_error(module) -> str:
    reg = Registry()
    with pytest.raises(PluginError) as err:
        reg.register(module, name="mygas")
    assert "mygas" in str(err.value)
    assert not reg.plugins and not reg.pm.get_plugins()   # a bad plugin stays out
    return str(err.value)


def test_a_good_plugin_loads():
    reg = Registry()
    reg.register(plugin(blastfsi_gas_models=gas_hook(
        Component("gas", "g", GoodConfig, build_gas))), name="mygas")
    assert reg.names("gas") == ["g"]


def test_misnamed_hook_with_hookimpl():
    @hookimpl
    def blastfsi_gas_model():               # the hook is blastfsi_gas_models
        return []
    msg = load_error(plugin(blastfsi_gas_model=blastfsi_gas_model))
    assert "blastfsi_gas_model" in msg and "blastfsi_gas_models" in msg


def test_misnamed_hook_without_hookimpl():
    def blastfsi_solid():
        return []
    msg = load_error(plugin(blastfsi_solid=blastfsi_solid))
    assert "did you mean 'blastfsi_solids'" in msg


def test_missing_hookimpl():
    def blastfsi_gas_models():
        return [Component("gas", "g", GoodConfig, build_gas)]
    msg = load_error(plugin(blastfsi_gas_models=blastfsi_gas_models))
    assert "not decorated with @hookimpl" in msg


def test_a_plugin_without_hooks():
    assert "implements no blastfsi hook" in load_error(plugin(helper=lambda: None))


def test_bare_component_instead_of_a_list():
    @hookimpl
    def blastfsi_gas_models():
        return Component("gas", "g", GoodConfig, build_gas)
    msg = load_error(plugin(blastfsi_gas_models=blastfsi_gas_models))
    assert "bare Component" in msg and "'g'" in msg


@pytest.mark.parametrize("entry, words", [
    ({"name": "g"}, "must return Component entries (got dict"),
    (Component("solid", "g", GoodConfig, build_gas), "move it to the hook of kind 'solid'"),
    (Component("gas", "g", MutableConfig, build_gas), "MutableConfig is mutable"),
    (Component("gas", "g", PlainConfig, build_gas), "must be an attrs class"),
    (Component("gas", "g", GoodConfig, "build"), "build must be callable"),
])
def test_wrong_return_types_and_configs(entry, words):
    assert words in load_error(plugin(blastfsi_gas_models=gas_hook(entry)))


def test_build_with_a_parameter_the_kind_never_passes():
    def build(config, mesh):
        return object()
    msg = load_error(plugin(blastfsi_gas_models=gas_hook(Component("gas", "g", GoodConfig,
                                                                   build))))
    assert "gas 'g'" in msg and "'mesh'" in msg and "build(config)" in msg


def test_build_that_takes_too_few_parameters():
    @hookimpl
    def blastfsi_couplings():
        return [Component("coupling", "tie", GoodConfig, lambda config: object())]
    msg = load_error(plugin(blastfsi_couplings=blastfsi_couplings))
    assert "coupling 'tie'" in msg and "'levels'" in msg


@pytest.mark.parametrize("build", [
    lambda config, levels, parts=None: None,      # an optional last parameter
    lambda *args: None,
    lambda config, levels, parts, *, extra=1: None,
])
def test_builds_that_fit_their_protocol(build):
    @hookimpl
    def blastfsi_background_solvers():
        return [Component("background", "b", GoodConfig, build)]
    Registry().register(plugin(blastfsi_background_solvers=blastfsi_background_solvers))


def test_entry_point_failures_are_kept_and_named_by_an_unknown_type(monkeypatch):
    bad = plugin(blastfsi_gas_models=gas_hook(Component("gas", "jwl", MutableConfig,
                                                        build_gas)))

    class EntryPoint:
        name, value, dist = "jwl_plugin", "jwl.plugin", None

        def load(self):
            return bad

    monkeypatch.setattr(registry_module.metadata, "entry_points",
                        lambda group: [EntryPoint()])
    reg = Registry()
    reg.load_entry_points()
    assert "jwl_plugin" in reg.failed
    with pytest.raises(SceneError) as err:
        reg.get("gas", "jwl", "background.gas.type")
    assert "jwl_plugin" in str(err.value) and "MutableConfig is mutable" in str(err.value)


def test_every_built_in_plugin_passes_the_load_checks():
    reg = registry_module.get_registry(reload=True)
    assert not reg.failed
    assert {"iga_fluid", "pd_solid", "materials", "rkpm_solid", "couplings"} <= {
        p.name for p in reg.plugins}                                  # pyproject's entry points


def test_plugins_command_lists_a_plugin_that_failed_to_load(monkeypatch, capsys):
    from blastfsi.tools import cli

    reg = Registry()
    reg.failed["jwl_plugin"] = PluginError("plugin 'jwl_plugin': config JWLConfig is mutable")
    monkeypatch.setattr(registry_module, "get_registry", lambda: reg)
    assert cli.main(["plugins"]) == 0
    assert "jwl_plugin     FAILED TO LOAD: plugin 'jwl_plugin': config JWLConfig is mutable" in \
        capsys.readouterr().out


def test_factory_protocols_give_each_kinds_build_arguments():
    from blastfsi.core import plugin_checks
    from blastfsi.core.registry import KIND_HOOKS

    # the build(...) table of core/hookspecs.py's docstring and docs/plugins.md §1
    assert {k: plugin_checks.factory_parameters(k) for k in KIND_HOOKS} == {
        "background": ["config", "levels", "parts"],
        "solid": ["config", "material", "damage", "levels"],
        "coupling": ["config", "levels"], "material": ["config"], "damage": ["config"],
        "gas": ["config"]}
