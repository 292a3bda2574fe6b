"""The Sedov–Taylor similarity solution (plugins/iga_fluid/sedov.py) against published constants
and against the conservation law its ODEs do not impose."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from blastfsi.plugins.iga_fluid.sedov import SedovSolution


@pytest.mark.parametrize("j, gamma, alpha", [
    (2, 1.4, 0.9840),      # Kamm & Timmes, LA-UR-07-2849 (2007), cylindrical
    (3, 1.4, 0.8510),      # ibid., spherical
    (3, 5.0 / 3.0, 0.4936),  # ibid., spherical, γ = 5/3
])
def test_energy_constant_matches_kamm_timmes(j, gamma, alpha):
    """α to the table's 4 digits (1e-4 relative ≈ half its last digit)."""
    assert math.isclose(SedovSolution.solve(j, gamma).alpha, alpha, rel_tol=1e-4)


def test_cylindrical_shock_radius_constant():
    """ξ0 = α^(−1/4) ≈ 1.004 for the cylindrical blast, γ = 1.4 (Kamm & Timmes 2007)."""
    assert abs(SedovSolution.solve(2, 1.4).xi0 - 1.004) < 5e-4


@pytest.mark.parametrize("j", [1, 2, 3])
def test_swept_mass_equals_the_ambient_mass(j):
    """Mass inside the shock is the ambient mass it swept, ∫0^1 g ξ^(j−1) dξ = 1/j: a check the
    ODEs do not impose (the energy integral only normalises α)."""
    s = SedovSolution.solve(j, 1.4)
    r = s.shock_radius(1.0)
    mass = quad(lambda x: s(np.array([x]), 1.0)[0][0] * x ** (j - 1), 0.0, r, points=[0.99 * r],
                limit=400, epsabs=1e-12)[0]
    assert abs(mass - r ** j / j) < 1e-6 * r ** j


def test_strong_shock_jump():
    """Just behind the shock ρ/ρ0 → (γ + 1)/(γ − 1) = 6 and the state ahead is the ambient one."""
    s = SedovSolution.solve(2, 1.4)
    r = s.shock_radius(0.5)
    rho, u, p = s(np.array([r * (1 - 1e-9), r * (1 + 1e-9)]), 0.5)
    assert abs(rho[0] - 6.0) < 1e-6 and rho[1] == 1.0 and u[1] == 0.0 and p[1] == 0.0
