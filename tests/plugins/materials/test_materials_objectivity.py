"""Objectivity of the Green–Naghdi / Flanagan–Taylor update (formulation-notes §d.1).

* A rigid rotation of 90° in 1000 increments rotates a pre-stressed point's stress exactly and
  creates no stress in an unstressed one (acceptance: 1e-10 relative, 1e-8·E).
* The rotation stays orthogonal to round-off; the flipped Rodrigues sign of the public codes
  would not (shown with the formula written out here, so the check is known to be sensitive).
* Under a constant L = D + W the accumulated (V, R) converge at first order to the polar
  decomposition F = V R of F = exp(t L) computed by scipy.
"""

import numpy as np
import pytest
import scipy.linalg

# exact 90° rotation about e3 (cos 90° = 0, sin 90° = 1)
R90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
# a pre-stress with every plane-strain component non-zero [Pa] (arbitrary round values)
SIG0 = np.array([[120e6, 35e6, 0.0], [35e6, -60e6, 0.0], [0.0, 0.0, 25e6]])
N_INC = 1000  # acceptance: 90° in 1000 increments
T_END = 1e-3  # [s]; the spin rate is (π/2)/T_END


def _run(material, L, dt, steps, hist):
    """Advance ``steps`` increments at constant velocity gradient ``L`` (n, d, d)."""
    n = L.shape[0]
    new = {k: v.copy() for k, v in hist.items()}
    cauchy = np.zeros((n, 3, 3))
    for _ in range(steps):
        material.update_stress_into(L, dt, hist, new, cauchy)
        hist, new = new, hist
    return hist, cauchy


def _spin2d(rate):
    return np.array([[[0.0, -rate], [rate, 0.0]]])


@pytest.mark.parametrize("which", ["elastic", "j2_linear"])
def test_rigid_rotation_rotates_prestress_exactly(which, request):
    m = request.getfixturevalue(which)
    hist = m.initial_history(2)
    hist["stress"][0] = SIG0  # point 0 pre-stressed (below yield: q ≈ 162 MPa < 300 MPa)
    L = np.repeat(_spin2d(0.5 * np.pi / T_END), 2, axis=0)
    hist, cauchy = _run(m, L, T_END / N_INC, N_INC, hist)
    expected = R90 @ SIG0 @ R90.T
    rel = np.max(np.abs(cauchy[0] - expected)) / np.max(np.abs(SIG0))
    assert rel < 1e-10, f"rotated stress off by {rel:.2e} (relative)"
    # stress in the rotated frame unchanged: Rᵀ σ R = σ0
    back = hist["rotation"][0].T @ cauchy[0] @ hist["rotation"][0]
    assert np.max(np.abs(back - SIG0)) / np.max(np.abs(SIG0)) < 1e-10
    # the unstressed point stays unstressed: below 1e-8 E
    assert np.max(np.abs(cauchy[1])) < 1e-8 * m.youngs_modulus
    # R is the 90° rotation and orthogonal to round-off
    assert np.max(np.abs(hist["rotation"][0] - R90)) < 1e-12
    rtr = hist["rotation"][0].T @ hist["rotation"][0]
    assert np.max(np.abs(rtr - np.eye(3))) < 1e-13
    if "eqps" in hist:
        assert hist["eqps"][0] == 0.0  # a rigid rotation never yields


def test_rigid_rotation_3d_oblique_axis(elastic):
    axis = np.array([1.0, 2.0, 2.0]) / 3.0  # unit vector (|(1,2,2)| = 3)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rate = 0.5 * np.pi / T_END
    L = (rate * k)[None]
    hist = elastic.initial_history(1)
    s0 = np.array([[100e6, 20e6, -30e6], [20e6, -50e6, 10e6], [-30e6, 10e6, 40e6]])
    hist["stress"][0] = s0
    hist, cauchy = _run(elastic, L, T_END / N_INC, N_INC, hist)
    q_exact = scipy.linalg.expm(0.5 * np.pi * k)  # rotation by 90° about the axis
    expected = q_exact @ s0 @ q_exact.T
    assert np.max(np.abs(cauchy[0] - expected)) / np.max(np.abs(s0)) < 1e-10


def test_rotation_stays_orthogonal_and_flipped_sign_would_not(elastic):
    rng = np.random.default_rng(5)
    n = 50
    hist = elastic.initial_history(n)
    # random 3D spins with Δt|W| ~ 0.05 per step over 200 steps (rotations of several radians)
    # plus a stretching 25x smaller (total log-strain O(0.1), V stays well conditioned)
    a = rng.normal(size=(n, 3, 3))
    L = 50.0 * 0.5 * (a - a.transpose(0, 2, 1)) + 2.0 * 0.5 * (a + a.transpose(0, 2, 1))
    hist, _ = _run(elastic, L, 1e-3, 200, hist)
    r = hist["rotation"]
    err = np.max(np.abs(r.transpose(0, 2, 1) @ r - np.eye(3)))
    assert err < 1e-13
    assert np.allclose(np.linalg.det(r), 1.0, rtol=0, atol=1e-13)
    # the same increment with the flipped Ω² sign: orthogonality error O(θ²) per step (θ = 0.05)
    theta = 0.05
    k = np.array([[0, -1.0, 0], [1.0, 0, 0], [0, 0, 0]])
    q_bad = np.eye(3) + np.sin(theta) * k - (1 - np.cos(theta)) * k @ k
    assert np.max(np.abs(q_bad.T @ q_bad - np.eye(3))) > 1e-3


def test_stretch_and_rotation_converge_to_polar_decomposition(elastic):
    # constant L with stretch and spin of comparable size (dimensionless; T = 1 s)
    L = np.array([[0.3, -1.0], [0.6, -0.1]])
    F = scipy.linalg.expm(np.pad(L, ((0, 1), (0, 1))))  # F(T = 1) for F' = L F, F(0) = I
    r_exact, v_exact = scipy.linalg.polar(F, side="left")  # F = V R
    errs = []
    for n_steps in (250, 500, 1000):
        hist = elastic.initial_history(1)
        hist, _ = _run(elastic, L[None], 1.0 / n_steps, n_steps, hist)
        errs.append(max(np.max(np.abs(hist["rotation"][0] - r_exact)),
                        np.max(np.abs(hist["stretch"][0] - v_exact))))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - 1.0) < 0.05), f"observed rates {rates}, errors {errs}"
    assert errs[-1] < 3e-4, errs  # measured 1.9e-4 at 1000 steps
