"""Correspondence bonds broken at a critical stretch calibrated from the fracture energy G0.

The calibration is checked against the continuum disc of a bond-based solid (Silling & Askari
2005, plane strain): c = 48E/(5πδ³) for ν = 1/4 and G0 = c s0² δ⁴/4, so s0 = sqrt(5πG0/(12Eδ));
the breaking against a uniform expansion, whose bond stretch is the expansion itself.
"""

import math

import numpy as np
import pytest

E, RHO = 200e9, 7800.0  # the conftest's steel-like round numbers
G0 = 22170.0            # J/m², the Kalthoff–Winkler scenes' value (any positive one does)


def _cc(pdh, nu, **kw):
    mat = pdh.SmallStrainElastic(density=RHO, youngs_modulus=E, poisson_ratio=nu)
    return pdh.rectangle_solid((0, 0), (0.06, 0.06), 1e-3, material=mat, fracture_energy=G0,
                               **kw)


def test_correspondence_critical_stretch_is_the_continuum_disc_s0(pdh):
    s = _cc(pdh, 0.25, support="circular")
    assert s.config.model == "correspondence" and s.has_damage
    # the disc's value to 1 % (the lattice's Σ|ξ|V and first moment differ from the disc's
    # integrals by the discretisation, as for the PMB in test_pd_isotropy.py)
    assert s.forces.critical_stretch == pytest.approx(
        math.sqrt(5 * math.pi * G0 / (12 * E * s.delta)), rel=0.01)


def test_critical_stretch_follows_the_bulk_modulus(pdh):
    """The micromodulus is set by λ + μ = E/(2(1 + ν)(1 − 2ν)) (plane strain), so s0² ∝ 1/(λ+μ):
    from ν = 1/4 to 0.3 the ratio of s0 is sqrt((1.3·0.4)/(1.25·0.5)) (same family)."""
    s25 = _cc(pdh, 0.25).forces.critical_stretch
    s30 = _cc(pdh, 0.3).forces.critical_stretch
    assert s30 / s25 == pytest.approx(math.sqrt(1.3 * 0.4 / (1.25 * 0.5)), rel=1e-12)


@pytest.mark.parametrize("factor, broken", [(0.99, False), (1.01, True)])
def test_uniform_expansion_breaks_every_bond_above_s0(pdh, factor, broken):
    s = _cc(pdh, 0.25)
    s0 = s.forces.critical_stretch
    damage = np.zeros(s.fam.n_pairs)
    # u = e X stretches every bond by e exactly (up to rounding, far below 1 % of s0)
    grew = s.forces._breaker.break_into(factor * s0 * s.reference_positions, damage)
    assert grew is broken
    assert np.all(damage == (1.0 if broken else 0.0))
    # irreversible and idempotent: a second call at the same state reports no growth
    assert s.forces._breaker.break_into(factor * s0 * s.reference_positions, damage) is False


def test_correspondence_without_fracture_energy_breaks_nothing(pdh):
    s = pdh.rectangle_solid((0, 0), (0.02, 0.02), 1e-3)
    assert s.forces.critical_stretch is None and not s.has_damage
