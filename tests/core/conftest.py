"""A registry of config-only components for the scene tests: validation never builds them."""

import attrs
import pytest

from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.registry import Component, Registry


@attrs.frozen
class BoxConfig:
    lower: tuple[float, float] = (0.0, 0.0)
    upper: tuple[float, float] = (1.0, 1.0)
    cells: int = attrs.field(default=4)

    def bounds(self):
        return self.lower, self.upper

    @cells.validator
    def _cells(self, attribute, value):
        if value < 1:
            raise ValueError("cells must be >= 1")


@attrs.frozen
class MatConfig:
    density: float = 1.0


@attrs.frozen
class TieConfig:
    pass


@attrs.frozen
class CouplingConfig:
    beta: float = 1.0
    requires_damage: bool = False


class FakePlugin:
    """Components that only carry configs: scene validation never builds anything."""

    @hookimpl
    def blastfsi_background_solvers(self):
        return [Component("background", "box", BoxConfig, None)]

    @hookimpl
    def blastfsi_solids(self):
        return [Component("solid", "blob", BoxConfig, None)]

    @hookimpl
    def blastfsi_materials(self):
        return [Component("material", "mat", MatConfig, None)]

    @hookimpl
    def blastfsi_couplings(self):
        # "tie" has no keys: switching "glue" (with beta) to it shows whether beta leaks
        return [Component("coupling", "glue", CouplingConfig, None),
                Component("coupling", "tie", TieConfig, None)]


@pytest.fixture(scope="module")
def reg():
    """A registry holding only the fake components."""
    r = Registry()
    r.register(FakePlugin(), name="fake")
    return r
