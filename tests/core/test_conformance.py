"""Run the conformance suite over every registered component that offers an example config,
through the installed helper a plugin author uses (``blastfsi.core.testing``).

A plugin installed by entry point is covered here without a test of its own.
"""

from blastfsi.core import testing
from blastfsi.core.registry import KIND_HOOKS, get_registry

REG = get_registry()
COMPONENTS = [(kind, comp.name) for kind in KIND_HOOKS for comp in REG.components(kind)
              if comp.example is not None]


def test_every_kind_has_a_built_in_component_under_test():
    assert {kind for kind, _ in COMPONENTS} == set(KIND_HOOKS) == set(testing.SUITES)


@testing.parametrize_with_checks(COMPONENTS, registry=REG)
def test_conformance(check):
    check()
