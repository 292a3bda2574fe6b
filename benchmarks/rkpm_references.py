"""Independent references for the RKPM solid's spectrum, shared by its tests and
``benchmarks/rkpm_verification.py``: a Q4 finite-element plate and the dense spectrum of M⁻¹K."""

from __future__ import annotations

import numpy as np
import scipy.linalg


def q4_frequencies(material, h, count, lx=1.0, ly=0.6):
    """Lowest ``count`` non-rigid ω [rad/s] of a Q4 plane-strain FE model (2×2 Gauss, row-sum
    lumped mass) of the lx × ly plate [m]: an independent reference."""
    nx, ny = int(round(lx / h)), int(round(ly / h))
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
