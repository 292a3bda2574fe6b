"""Gas model and Euler matrices: A0 = ∂U/∂Y, A_i = ∂F_i/∂Y against finite differences."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.core.registry import get_registry
from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid.gas import GasModel, IdealGas, IdealGasConfig

GAS = IdealGas(IdealGasConfig(gamma=1.4, R=287.05))     # air, SCENES.md (shared)


def U_of_Y(gas, y):
    """Conservation variables from their definitions (not from the thermo table)."""
    p, u1, u2, T = y
    rho = gas.density(p, T)
    etot = gas.internal_energy(p, T) + 0.5 * (u1 * u1 + u2 * u2)
    return np.array([rho, rho * u1, rho * u2, rho * etot], dtype=np.result_type(rho, float))


def F_of_Y(gas, y, i):
    """Inviscid flux F_i (formulation-notes §a.2), from its definition."""
    p, u1, u2, T = y
    u = (u1, u2)[i]
    U = U_of_Y(gas, y)
    return u * U + p * np.array([0.0, i == 0, i == 1, u], dtype=U.dtype)


def fd_jacobian(func, y):
    """Complex-step differences Im f(y + i h e_k)/h: no cancellation, error O(h²) = 0 here."""
    jac = np.empty((4, 4))
    for k in range(4):
        h = 1e-30 * max(abs(y[k]), 1.0)
        e = np.zeros(4, complex)
        e[k] = 1j * h
        jac[:, k] = func(y + e).imag / h
    return jac


def _matrices(y):
    th = np.empty((1, K.N_THERMO))
    GAS.thermo_into(np.array([y[0]]), np.array([y[3]]), th)
    a0, a1, a2 = (np.empty((4, 4)) for _ in range(3))
    K.euler_matrices_into(y, th[0], a0, a1, a2)
    return a0, a1, a2, th[0]


states = st.tuples(st.floats(1e3, 1e9), st.floats(-2e3, 2e3), st.floats(-2e3, 2e3),
                   st.floats(100.0, 5e3))   # blast-range p [Pa], u [m/s], T [K]


@settings(max_examples=60, deadline=None)
@given(states)
def test_matrices_equal_finite_differences_of_fluxes(state):
    y = np.array(state, float)
    a0, a1, a2, _ = _matrices(y)
    # complex-step derivatives are free of step error. The reference's energy row cancels in
    # its T column (∂(ρ c_v T)/∂T with ρ ∝ 1/T: two terms of size ρ c_v), so that row is
    # measured against ρ c_v (1 + |u_i|); the others against their own largest entry.
    # 1e-12: a few ulps of those sizes.
    rho = GAS.density(y[0], y[3])
    for i, (mat, func) in enumerate(((a0, lambda v: U_of_Y(GAS, v)),
                                     (a1, lambda v: F_of_Y(GAS, v, 0)),
                                     (a2, lambda v: F_of_Y(GAS, v, 1)))):
        ref = fd_jacobian(func, y)
        scale = np.maximum(np.abs(ref).max(axis=1, keepdims=True), 1e-12 * np.abs(ref).max())
        u = 1.0 if i == 0 else abs(y[i])
        scale[3] = max(scale[3, 0], rho * GAS.cv * max(u, 1.0))
        err = np.abs(mat - ref) / scale
        assert err.max() <= 1e-12, (err.max(), mat, ref)


@settings(max_examples=30, deadline=None)
@given(states)
def test_ideal_gas_closed_forms(state):
    """A0 and A0⁻¹ against the closed forms of formulation-notes §a.2; eigenvalues u, u, u ± c."""
    y = np.array(state, float)
    p, u1, u2, T = y
    a0, a1, a2, th = _matrices(y)
    g, R = GAS.gamma, GAS.R
    cv = R / (g - 1)
    rho = p / (R * T)
    q = 0.5 * (u1 ** 2 + u2 ** 2)
    E = cv * T + q
    ref_a0 = np.array([[rho / p, 0, 0, -rho / T],
                       [rho / p * u1, rho, 0, -rho / T * u1],
                       [rho / p * u2, 0, rho, -rho / T * u2],
                       [rho / p * E, rho * u1, rho * u2, -rho * q / T]])
    # notes §a.2 writes the last entry ρ(c_v − α_p E) = ρ(c_v − E/T), which is −ρ|u|²/(2T);
    # the latter is used so that the reference does not cancel. 1e-12 relative: round-off.
    np.testing.assert_allclose(a0, ref_a0, rtol=1e-12, atol=0)
    ref_inv = np.array([[(g - 1) * q, -(g - 1) * u1, -(g - 1) * u2, g - 1],
                        [-u1 / rho, 1 / rho, 0, 0],
                        [-u2 / rho, 0, 1 / rho, 0],
                        [(q - cv * T) / (rho * cv), -u1 / (rho * cv), -u2 / (rho * cv),
                         1 / (rho * cv)]])
    inv = np.empty((4, 4))
    K.inv4_into(a0, inv, np.empty((4, 8)))
    np.testing.assert_allclose(inv, ref_inv, rtol=1e-9, atol=1e-12 * np.abs(ref_inv).max())
    c = np.sqrt(g * R * T)
    assert th[K.C_SOUND] == pytest.approx(c, rel=1e-14)
    for mat, u in ((a1, u1), (a2, u2)):
        lam = np.sort(np.linalg.eigvals(ref_inv @ mat).real)
        np.testing.assert_allclose(lam, np.sort([u - c, u, u, u + c]), rtol=0, atol=1e-7 * c)


@settings(max_examples=30, deadline=None)
@given(st.floats(1e3, 1e9), st.floats(100.0, 5e3))
def test_thermo_table_derivatives(p, T):
    th = np.empty((1, K.N_THERMO))
    GAS.thermo_into(np.array([p]), np.array([T]), th)
    rho_p = (GAS.density(p * (1 + 1e-6), T) - GAS.density(p * (1 - 1e-6), T)) / (2e-6 * p)
    rho_T = (GAS.density(p, T * (1 + 1e-6)) - GAS.density(p, T * (1 - 1e-6))) / (2e-6 * T)
    def rhoe(pp, TT):
        return GAS.density(pp, TT) * GAS.internal_energy(pp, TT)

    rhoe_p = (rhoe(p * (1 + 1e-6), T) - rhoe(p * (1 - 1e-6), T)) / (2e-6 * p)
    rhoe_T = (rhoe(p, T * (1 + 1e-6)) - rhoe(p, T * (1 - 1e-6))) / (2e-6 * T)
    assert th[0, K.RHO] == pytest.approx(GAS.density(p, T), rel=1e-15)
    assert th[0, K.RHO_P] == pytest.approx(rho_p, rel=1e-8)
    assert th[0, K.RHO_T] == pytest.approx(rho_T, rel=1e-8)
    assert th[0, K.RHOE_P] == pytest.approx(rhoe_p, rel=1e-8)
    # ideal gas: ρe = p/(γ − 1) does not depend on T; the difference quotient is round-off
    assert th[0, K.RHOE_T] == 0.0 and abs(rhoe_T) * T <= 1e-8 * rhoe(p, T)
    # inverse map returns the state
    pp, TT = GAS.pT_from_rho_e(GAS.density(p, T), GAS.internal_energy(p, T))
    assert pp == pytest.approx(p, rel=1e-14) and TT == pytest.approx(T, rel=1e-14)


def test_gas_registered_as_plugin():
    reg = get_registry()
    assert "ideal" in reg.names("gas")
    gas = reg.build("gas", "ideal", IdealGasConfig(gamma=1.3, R=300.0))
    assert isinstance(gas, GasModel) and gas.cv == pytest.approx(300.0 / 0.3)


def test_ideal_gas_rejects_gamma_below_one():
    with pytest.raises(ValueError, match="gamma must be > 1"):
        IdealGasConfig(gamma=0.9)
