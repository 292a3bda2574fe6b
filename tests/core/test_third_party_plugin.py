"""A third-party plugin installed the way a user would: a distribution with an entry point.

The package is written to a temporary directory, installed with pip into a private target
directory, found through its entry point, and used by a scene that the run driver runs. Its solid
is a row of independent mass–spring oscillators, so the run can be checked against cos(ωt).
"""

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from blastfsi.core.registry import get_registry
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation

PLUGIN = '''
import attrs
import numpy as np

from blastfsi.core.blocks import Block, DtLimit
from blastfsi.core.config import positive
from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.interfaces import ForegroundSolid, Material
from blastfsi.core.registry import Component
from blastfsi.core.state import load_state_into


@attrs.frozen
class SpringRowConfig:
    n: int = attrs.field(default=4, validator=positive)
    stiffness: float = attrs.field(default=4.0, validator=positive)
    x0: float = 1e-3

    def bounds(self):
        return (0.0, 0.0), (float(self.n), 0.0)


@attrs.frozen
class UnitMaterialConfig:
    density: float = attrs.field(default=1.0, validator=positive)


class UnitMaterial(Material):
    youngs_modulus, poisson_ratio = 1.0, 0.25

    def __init__(self, density):
        self.density = density

    def history_layout(self):
        return {}

    def initial_history(self, n):
        return {}

    def update_stress_into(self, vel_grad, dt, old, new, cauchy_out):
        cauchy_out[...] = 0.0


class SpringRow(ForegroundSolid):
    """Points anchored by springs: m x'' = -k x per point, unit mass."""

    dim, has_damage, spacing = 2, False, 1.0

    def __init__(self, config, material, levels):
        self.levels = levels          # the integrator's step levels (unused by this force)
        n = config.n
        self.k = config.stiffness
        self.youngs_modulus = material.youngs_modulus
        self.reference_positions = np.column_stack([np.arange(n, dtype=float), np.zeros(n)])
        self.volumes = np.ones(n)
        self.masses = material.density * self.volumes
        x = np.zeros((n, 2))
        x[:, 0] = config.x0
        self.block = Block(name="springs", order=2, q=[x, np.zeros((n, 2)), -self.k * x])

    def internal_force_into(self, t, dt, out):
        np.multiply(self.block.qa[0], -self.k, out=out)

    def accept_step(self, t_new, dt):
        pass

    def stable_dt(self):
        return DtLimit(0.1 / np.sqrt(self.k), "spring period / 10pi")

    def damage(self):
        return np.zeros(len(self.masses))

    def point_data(self):
        return {"displacement": self.block.q[0]}

    def state_dict(self):
        return self.block.state_dict()

    def load_state_dict(self, state):
        load_state_into(state, self.block.state_arrays(), "spring row")
        self.block.reset_levels()


@hookimpl
def blastfsi_solids():
    return [Component("solid", "spring_row", SpringRowConfig,
                      lambda cfg, mat, dmg, levels: SpringRow(cfg, mat, levels),
                      "independent mass-spring points", ForegroundSolid)]


@hookimpl
def blastfsi_materials():
    return [Component("material", "unit", UnitMaterialConfig,
                      lambda cfg: UnitMaterial(cfg.density), "stress-free test material",
                      Material)]
'''

PYPROJECT = '''
[build-system]
requires = ["setuptools>=61"]
build-backend = "setuptools.build_meta"

[project]
name = "blastfsi-springs"
version = "0.3.1"

[project.entry-points.blastfsi]
springs = "blastfsi_springs"

[tool.setuptools]
py-modules = ["blastfsi_springs"]
'''


@pytest.fixture(scope="module")
def installed_plugin(tmp_path_factory):
    src = tmp_path_factory.mktemp("src")
    (src / "pyproject.toml").write_text(textwrap.dedent(PYPROJECT))
    (src / "blastfsi_springs.py").write_text(textwrap.dedent(PLUGIN))
    site = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--target", str(site), str(src)], check=True)
    sys.path.insert(0, str(site))
    yield get_registry(reload=True)
    sys.path.remove(str(site))
    sys.modules.pop("blastfsi_springs", None)
    get_registry(reload=True)


def test_plugin_is_listed_with_its_distribution(installed_plugin):
    reg = installed_plugin
    assert "spring_row" in reg.names("solid")
    owner = reg.owner("solid", "spring_row")
    assert (owner.distribution, owner.version) == ("blastfsi-springs", "0.3.1")


def test_scene_using_the_plugin_runs(installed_plugin, tmp_path):
    scene = Scene.from_dict({
        "name": "springs",
        "bodies": [{"name": "row", "solid": {"type": "spring_row", "stiffness": 4.0},
                    "material": {"type": "unit"}}],
        "time": {"end": 1.0, "dt": 1e-3},
    }, registry=installed_plugin)
    sim = Simulation(scene, run_dir=tmp_path, registry=installed_plugin).run()
    # x'' = -4x, x(0) = 1e-3, x'(0) = 0 → x(1) = 1e-3 cos 2; generalized-α is second order,
    # so with dt = 1e-3 the error is O(dt²·ω²) ~ 1e-6 relative (bound 1e-5).
    np.testing.assert_allclose(sim.solids["row"].block.q[0][:, 0], 1e-3 * np.cos(2.0), rtol=1e-5)


def test_unknown_plugin_name_lists_registered(installed_plugin):
    from blastfsi.core.errors import SceneError

    with pytest.raises(SceneError, match=r"bodies\[0\]\.solid\.type.*spring_row"):
        Scene.from_dict({"bodies": [{"name": "a", "solid": {"type": "spring_rows"},
                                     "material": {"type": "unit"}}],
                         "time": {"end": 1.0}}, registry=installed_plugin)
