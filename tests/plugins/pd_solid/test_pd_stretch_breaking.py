"""Correspondence bonds broken at a critical stretch calibrated from the fracture energy G0.

The calibration is checked against the energy a straight cut actually releases: the model's
potential Ψ = Σ_pairs V_i V_j ω_p (1/m_i + 1/m_j) W(ε_p) (the one whose gradient its force is,
test_pd_forces.py::test_total_lagrangian_force_is_minus_energy_gradient) under a uniform
expansion e, where W = 2(λ + μ)e² (plane strain); the breaking against a uniform expansion,
whose bond stretch is the expansion itself.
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


@pytest.mark.parametrize("support", ["rectangular", "circular"])
def test_a_straight_cut_at_s0_releases_the_fracture_energy(pdh, support):
    """Cut the bulk along x = const at the uniform expansion e = s0: the pairs it breaks held
    G0 per unit length. Counted on the body's own pairs, weights and shape masses, over the rows
    farther than 2δ from the top and bottom edges (full families on both sides of each pair)."""
    from blastfsi.plugins.pd_solid.families import bonds_crossing

    s = _cc(pdh, 0.25, support=support)
    assert s.config.model == "correspondence" and s.has_damage
    s0, h, delta = s.forces.critical_stretch, s.spacing, s.delta
    nu = 0.25
    lam_mu = E / (2 * (1 + nu) * (1 - 2 * nu))
    X, fam, vol = s.local_positions, s.fam, s.volumes
    i, j = fam.pairs[:, 0], fam.pairs[:, 1]
    own = fam.owners()
    first = own < fam.neighbors
    omega = np.empty(fam.n_pairs)
    omega[fam.pair_of[first]] = s._omega0_ref[first]
    held = vol[i] * vol[j] * omega * (1 / s._m0_ref[i] + 1 / s._m0_ref[j]) * 2 * lam_mu * s0 ** 2
    # the line halfway between two columns (no bond ends on it); rows numbered from the bottom
    xc = X[np.argmin(np.abs(X[:, 0])), 0] + 0.5 * h
    row = np.round((X[:, 1] - X[:, 1].min()) / h)
    skip = math.ceil(2 * delta / h)
    band = (row[i] >= skip) & (row[i] <= row.max() - skip)
    # each pair counted once, by its first point's row: every row of the band holds every bond
    # type that crosses the line once per column it spans
    cut = bonds_crossing(X, fam.pairs, (xc, X[:, 1].min() - h), (xc, X[:, 1].max() + h))
    released = np.sum(held[cut & band]) / ((row.max() - 2 * skip + 1) * h)
    # exact on the lattice up to rounding; with the PMB's weights |ξ|V it would be 0.49 G0
    # (rectangular) / 0.55 G0 (circular) at m = 2.5
    assert released == pytest.approx(G0, rel=1e-9)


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
