"""The step-levels contract: a 3D test-only solid runs the whole solid conformance suite (the
second, central-difference integrator included) with no core change, and that suite's
second-integrator check catches a solid that keeps generalized-α's levels of its own."""

import itertools

import numpy as np
import pytest

from blastfsi.core.blocks import Block, DtLimit
from blastfsi.core.errors import InterfaceError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.interfaces import ForegroundSolid, budget_quantities
from blastfsi.core.registry import check_implements
from blastfsi.core.state import load_state_into
from blastfsi.core.system import UncoupledSystem, solid_integrals
from blastfsi.core.testing import CentralDifference, SolidConformance

H = 0.01          # lattice spacing [m]
STIFFNESS = 1e6   # spring stiffness [N/m]
DENSITY = 1000.0  # [kg/m³]


class SpringLattice(ForegroundSolid):
    """A 3 × 3 × 2 cubic lattice of points joined by linear springs to their axis neighbours:
    F_i = Σ_j k (d_j − d_i), a small 3D solid written against the interface alone."""

    dim = 3
    has_damage = False
    spacing = H
    youngs_modulus = STIFFNESS / H     # k = E h for a cubic lattice [Pa]

    def __init__(self, levels):
        self.levels = levels
        grid = np.array(list(itertools.product(range(3), range(3), range(2))), float)
        self.reference_positions = H * grid
        n = len(grid)
        self.volumes = np.full(n, H ** 3)
        self.masses = DENSITY * self.volumes
        dist = np.linalg.norm(grid[:, None] - grid[None, :], axis=-1)
        self.pairs = np.argwhere(np.triu(np.isclose(dist, 1.0)))
        self.block = Block.zeros("lattice", 2, n, 3)

    def spring_force(self, disp: np.ndarray, out: np.ndarray) -> None:
        i, j = self.pairs.T
        stretch = STIFFNESS * (disp[j] - disp[i])
        out[...] = 0.0
        np.add.at(out, i, stretch)
        np.subtract.at(out, j, stretch)

    def internal_force_into(self, t, dt, out):
        self.spring_force(self.block.qa[0], out)

    def accept_step(self, t_new, dt):
        pass

    def stable_dt(self):
        # ω_max ≤ sqrt(4 k z / m) with z = 6 neighbours at most (Gershgorin); the levels' limit
        omega = np.sqrt(24.0 * STIFFNESS / self.masses.min())
        return DtLimit(self.levels.omega_dt_limit() / omega, "spring lattice")

    def damage(self):
        return np.zeros(len(self.masses))

    def point_data(self):
        return {"displacement": self.block.q[0]}

    def state_dict(self):
        return self.block.state_dict()

    def load_state_dict(self, state):
        load_state_into(state, self.block.state_arrays(), "spring lattice")
        self.block.reset_levels()


class OwnAlphaLattice(SpringLattice):
    """The defect the contract removes: a solid that keeps generalized-α's α_f at ρ∞ = 0.5 of
    its own (as the solids' old ``0.5`` fallbacks did) and evaluates its force at that level,
    reading qa[0] as the integrator's α_f level. Exact under generalized-α at ρ∞ = 0.5."""

    OWN_ALPHA_F = 1.0 / 1.5

    def __init__(self, levels):
        super().__init__(levels)
        self._d_n = np.zeros(self.block.shape)
        self._level = np.zeros(self.block.shape)

    def internal_force_into(self, t, dt, out):
        # d_{n+1} recovered from qa[0] with the integrator's α_f, then the force taken at its own
        d_end = self._d_n + (self.block.qa[0] - self._d_n) / self.levels.alpha_f
        np.multiply(d_end - self._d_n, self.OWN_ALPHA_F, out=self._level)
        self._level += self._d_n
        self.spring_force(self._level, out)

    def accept_step(self, t_new, dt):
        np.copyto(self._d_n, self.block.q[0])


class TestSpringLattice3D(SolidConformance):
    def make(self, levels):
        return SpringLattice(levels)


class _OwnAlphaSuite(SolidConformance):
    def make(self, levels):
        return OwnAlphaLattice(levels)


def test_the_second_integrator_check_catches_a_solid_with_its_own_alpha():
    suite = _OwnAlphaSuite()
    suite.test_rest_state_has_no_force()     # it passes the static checks ...
    with pytest.raises(AssertionError):      # ... but its force lags a third of a step under
        suite.test_second_integrator_agrees_to_second_order()   # central difference


def test_a_3d_solid_gets_its_momentum_columns_from_its_dimension():
    s = SpringLattice(GeneralizedAlpha().levels)
    s.block.q[1][...] = [1.0, 2.0, 3.0]                  # a uniform velocity [m/s]
    out = solid_integrals("b", s)
    mass = s.masses.sum()
    assert [out[f"b_momentum_{a}"] for a in "xyz"] == pytest.approx([mass, 2 * mass, 3 * mass])
    assert budget_quantities(3) == ("mass", "momentum_x", "momentum_y", "momentum_z", "energy")
    assert budget_quantities(2) == ("mass", "momentum_x", "momentum_y", "energy")


def test_central_difference_conserves_the_lattice_energy():
    # velocity Verlet is symplectic: the energy of a linear lattice oscillates by O((ωΔt)²)
    # about its initial value and does not drift (Hairer, Lubich & Wanner, Geometric Numerical
    # Integration, §IX.8)
    cd = CentralDifference()
    s = SpringLattice(cd.levels)
    rng = np.random.default_rng(7)
    s.block.q[1][...] = rng.normal(size=s.block.shape)
    system = UncoupledSystem(cd.levels, solids=[s])
    force = np.zeros(s.block.shape)

    def energy():
        s.spring_force(s.block.q[0], force)
        strain = -0.5 * np.sum(force * s.block.q[0])     # ½ dᵀK d with F = −K d
        return 0.5 * np.sum(s.masses[:, None] * s.block.q[1] ** 2) + strain

    e0 = energy()
    dt = 0.1 * s.stable_dt().dt                          # ω Δt ≤ 0.2
    history = []
    for k in range(2000):
        cd.step(system, k * dt, dt)
        history.append(energy())
    history = np.array(history)
    assert np.abs(history - e0).max() < 0.01 * e0        # (ωΔt)²/4 = 1 % at most
    # no drift: the last tenth's mean is the first tenth's to a tenth of the oscillation
    assert abs(history[-200:].mean() - history[:200].mean()) < 0.1 * np.ptp(history) + 1e-15


def test_a_solid_that_keeps_no_levels_is_refused_at_build_naming_them():
    # ForegroundSolid declares `levels` (annotation, no default): a solid that never sets it is
    # an InterfaceError where the registry checks the built object, not an AttributeError later
    # when a system reads it
    s = SpringLattice(GeneralizedAlpha().levels)
    check_implements(s, ForegroundSolid, "solid 'lattice'")        # complete: passes
    del s.levels
    with pytest.raises(InterfaceError, match=r"does not set levels of ForegroundSolid"):
        check_implements(s, ForegroundSolid, "solid 'lattice'")
