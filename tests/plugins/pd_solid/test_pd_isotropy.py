"""Isotropy of the bond-based PMB at its default (circular) support: the P-wave speed along the
grid axis and the diagonal against the model's own ``wave_speed()`` (acceptance: within 1 %) and
against the continuum plane-strain c_p = sqrt((λ + 2μ)/ρ) with the model's ν = 1/4.

The continuum value is independent of the lattice: λ + 2μ = E(1 − ν)/((1 + ν)(1 − 2ν)) = 1.2 E
for ν = 1/4, the Poisson ratio a bond-based solid has in plane strain (Cauchy relation λ = μ).
"""

import math

import numpy as np
import pytest

E, RHO = 200e9, 7800.0  # the conftest's steel-like round numbers
C_CONT = math.sqrt(1.2 * E / RHO)  # plane strain, ν = 1/4: λ + 2μ = 1.2 E


def _pmb(pdh, side, h, **kw):
    mat = pdh.SmallStrainElastic(density=RHO, youngs_modulus=E, poisson_ratio=0.25)
    return pdh.rectangle_solid((0, 0), (side, side), h, material=mat, model="bond_based", **kw)


def _mode_speed(s, angle, wavelength):
    """Phase speed of a long plane P wave from one force evaluation.

    u = U e sin(k e·X): interior points (the family complete) feel f = −m ω² u exactly, so
    c = ω/k from the force of the solid's own kernel (no lattice formula involved).
    """
    e = np.array([math.cos(angle), math.sin(angle)])
    k = 2 * math.pi / wavelength
    X = s.reference_positions
    u = 1e-6 * np.sin(k * (X @ e))[:, None] * e[None, :]
    s.block.qa[0][...] = u
    f = np.empty_like(u)
    s.internal_force_into(0.0, 1e-9, f)
    lo, hi = X.min(0) + 2 * s.delta, X.max(0) - 2 * s.delta
    inner = np.all((X > lo) & (X < hi), axis=1) & (np.abs(u @ e) > 0.5e-6)
    omega2 = -(f[inner] @ e) / (s.masses[inner] * (u[inner] @ e))
    return math.sqrt(np.median(omega2)) / k


@pytest.mark.parametrize("degrees", [0, 45])
def test_long_wave_speed_matches_wave_speed_axis_and_diagonal(pdh, degrees):
    s = _pmb(pdh, 0.1, 1e-3)
    c = _mode_speed(s, math.radians(degrees), 0.08)   # λ = 32 δ: dispersion below 0.1 %
    assert s.config.support == "circular"
    # acceptance: within 1 % of the reported speed; and the continuum's within 1 %
    assert abs(c / s.wave_speed() - 1) < 0.01, (degrees, c / s.wave_speed() - 1)
    assert abs(c / C_CONT - 1) < 0.01, (degrees, c / C_CONT - 1)
    # the lattice analysis behind wave_speed() and the stable step predicts this direction
    assert abs(c / s.forces.lattice_p_speeds()[degrees] - 1) < 2e-3


def test_rectangular_support_is_anisotropic(pdh):
    """The square family's lattice is 3.6 % slow along the axis and 3.5 % fast on the diagonal
    (fourth moments of the 24-bond family); the stable step uses the fastest direction."""
    s = _pmb(pdh, 0.1, 1e-3, support="rectangular")
    axis = _mode_speed(s, 0.0, 0.08) / C_CONT - 1
    diag = _mode_speed(s, math.pi / 4, 0.08) / C_CONT - 1
    assert -0.04 < axis < -0.03 and 0.03 < diag < 0.04, (axis, diag)
    c_max = s.forces.lattice_p_speeds().max()
    assert s.stable_dt().dt == pytest.approx(s.config.dt_safety * s.spacing / c_max)


def test_surface_correction_restores_the_bulk_stiffness_at_edges(pdh):
    """A uniform expansion e: with the correction every point, edges and corners included,
    stores the bulk energy density 2(λ + μ)e² = 1.6 E e² (ν = 1/4); without it a corner point
    stores about a third of it."""
    s = _pmb(pdh, 0.02, 1e-3, precracks=[{"start": [0.0, 0.01], "end": [0.008, 0.01]}])
    e = 1e-4
    own = s.fam.owners()
    intact = s.forces._intact.astype(float)
    g = 0.5 * (s.forces._surface[own] + s.forces._surface[s._nbr])
    w = 0.25 * s.forces.micromodulus * np.bincount(
        own, weights=intact * g * s.volumes[s._nbr] / s.forces._inv_len, minlength=s.n) * e * e
    # the conjugate-gradient solve runs to a relative residual of 1e-10
    np.testing.assert_allclose(w, 1.6 * E * e * e, rtol=1e-6)
    assert s.forces._surface.max() > 2.5  # a corner point's family is about a third of the bulk's


@pytest.mark.slow
@pytest.mark.parametrize("degrees", [0, 45])
def test_pmb_pulse_travels_at_wave_speed(pdh, degrees):
    """Wave propagation: a Gaussian velocity pulse (width 12 mm = 4.8 δ) in a 200 mm square,
    speed of the kinetic-energy centroid of the forward half inside a 40 mm band over 35 mm of
    travel (before the edges' disturbances reach the band)."""
    side, width, band = 0.2, 0.012, 0.02
    a = math.radians(degrees)
    e = np.array([math.cos(a), math.sin(a)])
    c0 = np.full(2, side / 2)

    def v0(X):
        return np.exp(-(((X - c0) @ e) / width) ** 2)[:, None] * e[None, :]

    s = _pmb(pdh, side, 1e-3, initial_velocity=v0)
    c, dt = s.wave_speed(), s.stable_dt().dt
    n1 = int(round(1.5 * width / c / dt))
    n2 = n1 + int(round(0.035 / c / dt))
    rel = s.reference_positions - c0
    along, across = rel @ e, rel @ np.array([-e[1], e[0]])
    sel = (along > 0) & (np.abs(across) < band)
    rec = {}

    def cb(k, t):
        if k + 1 in (n1, n2):
            en = s.masses * np.sum(s.block.q[1] ** 2, axis=1)
            rec[k + 1] = (t, np.sum(en[sel] * along[sel]) / np.sum(en[sel]))

    pdh.run(s, n2, dt, callback=cb)
    (ta, xa), (tb, xb) = rec[n1], rec[n2]
    speed = (xb - xa) / (tb - ta)
    assert abs(speed / c - 1) < 0.01, speed / c - 1
    assert abs(speed / C_CONT - 1) < 0.01, speed / C_CONT - 1


def test_critical_stretch_from_fracture_energy(pdh):
    """s0 from G0: breaking every bond across a straight line, each at stretch s0, releases G0
    per unit length (counted bond by bond across a line in the bulk), and s0 is the continuum
    disc's sqrt(5πG0/(12Eδ)) (plane strain, ν = 1/4: c = 48E/(5πδ³), G0 = c s0² δ⁴/4) to 1 %."""
    from blastfsi.plugins.pd_solid.families import bonds_crossing

    g0 = 22170.0  # J/m², any positive value
    s = _pmb(pdh, 0.06, 1e-3, fracture_energy=g0)
    X = s.reference_positions
    cut = bonds_crossing(X, s._pairs, (0.03, 0.02), (0.03, 0.04))   # 20 mm in the bulk
    i, j = s._pairs[cut, 0], s._pairs[cut, 1]
    pmb = s.forces
    stiff = 0.5 * (pmb._surface[i] + pmb._surface[j])
    energy = np.sum(0.5 * pmb.micromodulus * stiff * pmb.critical_stretch ** 2
                    * pmb._len_pair[cut] * s.volumes[i] * s.volumes[j])
    assert energy / 0.02 == pytest.approx(g0, rel=0.02)   # the line's ends: ±δ of 20 mm
    assert pmb.critical_stretch == pytest.approx(math.sqrt(5 * math.pi * g0 / (12 * E * s.delta)),
                                                 rel=0.01)
