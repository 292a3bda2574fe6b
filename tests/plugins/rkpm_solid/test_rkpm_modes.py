"""Spectrum of the free plate: only the three rigid modes have zero energy, and the lowest
elastic frequencies match an independent bilinear finite-element model (written here)."""

import numpy as np
import pytest
import scipy.linalg

LX, LY = 1.0, 0.6  # plate [m]


def q4_frequencies(material, h, count):
    """Lowest ``count`` non-rigid ω [rad/s] of a Q4 plane-strain FE model (2×2 Gauss, row-sum
    lumped mass) of the LX × LY plate: an independent reference."""
    nx, ny = int(round(LX / h)), int(round(LY / h))
    nn = (nx + 1) * (ny + 1)
    lam, mu = material.lam, material.mu
    C = np.array([[lam + 2 * mu, lam, 0], [lam, lam + 2 * mu, 0], [0, 0, mu]])
    g = np.array([-1, 1]) / np.sqrt(3)
    ke = np.zeros((8, 8))
    for a in g:
        for b in g:
            dN = 0.25 * np.array([[-(1 - b), 1 - b, 1 + b, -(1 + b)],
                                  [-(1 - a), -(1 + a), 1 + a, 1 - a]]) * 2 / h
            B = np.zeros((3, 8))
            B[0, 0::2], B[1, 1::2] = dN[0], dN[1]
            B[2, 0::2], B[2, 1::2] = dN[1], dN[0]
            ke += B.T @ C @ B * (h * h / 4)
    K = np.zeros((2 * nn, 2 * nn))
    M = np.zeros(2 * nn)
    for i in range(nx):
        for j in range(ny):
            nodes = [i * (ny + 1) + j, (i + 1) * (ny + 1) + j, (i + 1) * (ny + 1) + j + 1,
                     i * (ny + 1) + j + 1]
            dofs = np.array([[2 * n, 2 * n + 1] for n in nodes]).ravel()
            K[np.ix_(dofs, dofs)] += ke
            M[dofs] += material.density * h * h / 4
    w2 = scipy.linalg.eigvalsh(K / np.sqrt(np.outer(M, M)))
    return np.sqrt(np.abs(w2[3:3 + count]))


def rkpm_spectrum(s):
    """ω of M⁻¹K in the block's unknowns (nodal: Λ⁻ᵀ K Λ⁻¹), ascending, dense."""
    K = s.linear_stiffness().toarray()
    if s.nodal:
        lam = np.kron(s.shape_matrix(s.reference_positions).toarray(), np.eye(2))
        li = np.linalg.inv(lam)
        K = li.T @ K @ li
    M = np.repeat(s.masses, 2)
    w2 = scipy.linalg.eigvalsh(K / np.sqrt(np.outer(M, M)))
    return np.sign(w2) * np.sqrt(np.abs(w2))


@pytest.fixture(scope="module")
def q4_reference(steel):
    # h = 0.05 (20 × 12 elements) is converged to 0.3% in these modes (h = 0.025: 11.63 vs 11.59)
    return q4_frequencies(steel, 0.05, 3)


@pytest.mark.parametrize("integration", ["scni", "scni_subcells"])
@pytest.mark.parametrize("jitter", [0.0, 0.35])
def test_only_rigid_modes_have_zero_energy(make_solid, integration, jitter, q4_reference):
    s = make_solid(upper=(LX, LY), h=0.1, integration=integration, jitter=jitter, seed=7)
    w = rkpm_spectrum(s)
    zero = np.abs(w) < 1e-6 * w[-1]
    assert zero.sum() == 3, np.round(w[:6])
    # no spurious low-energy mode: the lowest elastic frequencies are those of the continuum
    # (Q4 reference) to the discretisation error of h = L/10 (measured within 2.5%)
    assert w[3:6] == pytest.approx(q4_reference, rel=0.05)


def test_coefficient_unknowns_show_spurious_low_modes(make_solid, q4_reference):
    """The documented reason for the default: with RK coefficients as unknowns and the lumped
    mass, a near-Nyquist coefficient pattern (filtered out by the smooth Ψ) has a tiny strain
    energy but a full lumped kinetic energy; at a = 2.5h its frequency is 1/6 of the first
    elastic mode (docs/verification/rkpm.md §4)."""
    s = make_solid(upper=(LX, LY), h=0.1, integration="scni", unknowns="coefficients")
    w = rkpm_spectrum(s)
    assert w[3] < 0.3 * q4_reference[0]


@pytest.mark.parametrize("unknowns", ["nodal", "coefficients"])
def test_power_iteration_finds_omega_max(make_solid, unknowns):
    s = make_solid(upper=(LX, LY), h=0.1, unknowns=unknowns, jitter=0.2)
    w = rkpm_spectrum(s)
    # estimate = 1.02 × power iteration; it must bound the true ω_max and be close to it
    assert w[-1] <= s.omega_max <= 1.05 * w[-1]
