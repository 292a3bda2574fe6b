"""J2 under uniaxial strain (plane strain: ε11 ramp, every other strain zero) against the
analytic elastic–plastic curve derived in docs/verification/materials.md §1.

With ε = Σ D11 Δt the accumulated (logarithmic) strain, G = μ, K = λ + 2μ/3:

* elastic: σ11 = (λ + 2μ) ε, σ22 = σ33 = λ ε, q = σ11 − σ22 = 2G ε; yield at ε_y = σ_y0/(2G);
* plastic, any hardening: p = K ε, q = 2G ε − 3G ε̄p = σ_y(ε̄p), σ11 = p + 2q/3, σ22 = p − q/3;
  for linear hardening this gives the tangent dσ11/dε = K + (4/3) G H/(3G + H).

The saturation case solves σ_y(ε̄p) = 2G ε − 3G ε̄p with scipy's brentq, independently of the
code's Newton iteration.
"""

import numpy as np
import pytest
import scipy.optimize

RATE = 1e3    # ε̇ [1/s]
DT = 1e-7     # [s]: Δε = 1e-4 per step
N_STEPS = 100  # ε up to 1e-2 ≈ 7.7 ε_y (ε_y = 300 MPa / (2 · 76.9 GPa) = 1.95e-3)


def _drive(m):
    hist = m.initial_history(1)
    new = {k: v.copy() for k, v in hist.items()}
    cauchy = np.zeros((1, 3, 3))
    L = np.array([[[RATE, 0.0], [0.0, 0.0]]])
    eps, s11, s22, s33, ep = [], [], [], [], []
    for k in range(N_STEPS):
        m.update_stress_into(L, DT, hist, new, cauchy)
        hist, new = new, hist
        eps.append((k + 1) * RATE * DT)
        s11.append(cauchy[0, 0, 0])
        s22.append(cauchy[0, 1, 1])
        s33.append(cauchy[0, 2, 2])
        ep.append(hist["eqps"][0])
        assert np.allclose(hist["rotation"][0], np.eye(3), atol=0)  # no spin: R stays I
    return map(np.array, (eps, s11, s22, s33, ep))


def _analytic_linear(eps, lam, mu, sy0, hard):
    k_bulk = lam + 2 * mu / 3
    eps_y = sy0 / (2 * mu)
    tangent = k_bulk + 4 * mu * hard / (3 * (3 * mu + hard))
    s11 = np.where(eps <= eps_y, (lam + 2 * mu) * eps,
                   (lam + 2 * mu) * eps_y + tangent * (eps - eps_y))
    # q = 2Gε elastic; plastic: q = σ_y0 + H ε̄p with ε̄p = 2G(ε − ε_y)/(3G + H)
    q = np.where(eps <= eps_y, 2 * mu * eps, sy0 + hard * 2 * mu * (eps - eps_y) / (3 * mu + hard))
    return s11, s11 - q


def test_linear_hardening_follows_analytic_curve(j2_linear):
    m = j2_linear
    eps, s11, s22, s33, ep = _drive(m)
    a11, a22 = _analytic_linear(eps, m.lam, m.mu, m.sy0, m.hardening)
    assert (ep > 0).sum() > N_STEPS // 2  # most of the ramp is plastic
    err11 = np.max(np.abs(s11 - a11) / np.abs(a11))
    err22 = np.max(np.abs(s22 - a22)) / np.max(np.abs(a22))
    # acceptance: 1%; radial return is exact for proportional loading with linear hardening,
    # so the measured error is round-off (docs/verification/materials.md, table 1)
    assert err11 < 1e-2 and err22 < 1e-2
    assert err11 < 1e-10 and err22 < 1e-10, (err11, err22)
    assert np.allclose(s33, s22, rtol=1e-12)  # axial symmetry of the response about e1
    # the plastic tangent differs from the elastic slope: the test sees the yield point
    slope = np.diff(s11)[-10:] / np.diff(eps)[-10:]
    assert slope == pytest.approx(np.full(10, m.bulk_modulus + 4 * m.mu * m.hardening
                                          / (3 * (3 * m.mu + m.hardening))), rel=1e-8)


def test_saturation_hardening_follows_analytic_curve(j2_saturation):
    m = j2_saturation
    eps, s11, s22, _, ep = _drive(m)
    g = m.mu

    def sy(e):  # σ_y(ε̄p) of the fixture, written out again here
        return 300e6 + (500e6 - 300e6) * (1 - np.exp(-20.0 * e)) + 1e9 * e

    a11 = np.empty_like(eps)
    a_ep = np.empty_like(eps)
    for i, e in enumerate(eps):
        if 2 * g * e <= 300e6:
            a_ep[i], q = 0.0, 2 * g * e
        else:
            a_ep[i] = scipy.optimize.brentq(lambda x, e=e: sy(x) - (2 * g * e - 3 * g * x),
                                            0.0, 2 * e / 3, xtol=1e-16, rtol=1e-15)
            q = sy(a_ep[i])
        a11[i] = m.bulk_modulus * e + 2 * q / 3
    assert np.max(np.abs(s11 - a11) / np.abs(a11)) < 1e-10
    assert np.max(np.abs(ep - a_ep)) < 1e-12
