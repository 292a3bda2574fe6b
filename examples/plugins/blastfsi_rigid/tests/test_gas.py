"""Stiffened gas: its table against the defining relations, A0 against complex-step U(Y)."""

import numpy as np
import pytest
from blastfsi_rigid.config import StiffenedGasConfig
from blastfsi_rigid.gas import StiffenedGas
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid.gas import IdealGas, IdealGasConfig

WATER = StiffenedGas(StiffenedGasConfig(gamma=4.4, p_inf=6e8, cv=588.0))  # config defaults

states = st.tuples(st.floats(1e3, 1e9), st.floats(-2e3, 2e3), st.floats(-2e3, 2e3),
                   st.floats(100.0, 5e3))   # p [Pa], u [m/s], T [K]


def U_of_Y(gas, y):
    """Conservation variables from ρ(p, T) and e(p, T) alone (not from the table)."""
    p, u1, u2, T = y
    rho = gas.density(p, T)
    etot = gas.internal_energy(p, T) + 0.5 * (u1 * u1 + u2 * u2)
    return np.array([rho, rho * u1, rho * u2, rho * etot], dtype=np.result_type(rho, float))


def complex_step_jacobian(func, y):
    jac = np.empty((4, 4))
    for k in range(4):
        h = 1e-30 * max(abs(y[k]), 1.0)
        e = np.zeros(4, complex)
        e[k] = 1j * h
        jac[:, k] = func(y + e).imag / h
    return jac


def table(gas, p, T):
    out = np.full((np.size(p), K.N_THERMO), np.nan)
    gas.thermo_into(np.atleast_1d(np.asarray(p, float)), np.atleast_1d(np.asarray(T, float)),
                    out)
    return out


@settings(max_examples=60, deadline=None)
@given(states)
def test_a0_equals_complex_step_derivative_of_U(state):
    y = np.array(state, float)
    th = table(WATER, y[0], y[3])[0]
    a0, a1, a2 = (np.empty((4, 4)) for _ in range(3))
    K.euler_matrices_into(y, th, a0, a1, a2)
    ref = complex_step_jacobian(lambda v: U_of_Y(WATER, v), y)
    # row scales as in blastfsi's ideal-gas test; the energy row's T column cancels two terms
    # of size ρ c_v (1 + |u|) (ρe = ρ c_v T + p∞ with ρ ∝ 1/T); 1e-12: a few ulps of that
    rho = WATER.density(y[0], y[3])
    scale = np.maximum(np.abs(ref).max(axis=1, keepdims=True), 1e-12 * np.abs(ref).max())
    scale[3] = max(scale[3, 0], rho * WATER.cv * max(abs(y[1]) + abs(y[2]), 1.0))
    assert (np.abs(a0 - ref) / scale).max() <= 1e-12


@settings(max_examples=40, deadline=None)
@given(st.floats(1e3, 1e9), st.floats(100.0, 5e3))
def test_equation_of_state_and_inverse(p, T):
    rho, e = WATER.density(p, T), WATER.internal_energy(p, T)
    g, pinf = 4.4, 6e8                                       # WATER's constants
    assert (g - 1) * rho * e - g * pinf == pytest.approx(p, rel=1e-9, abs=1e-9 * pinf)
    p2, T2 = WATER.pT_from_rho_e(rho, e)
    assert p2 == pytest.approx(p, rel=1e-9, abs=1e-9 * pinf)
    assert T2 == pytest.approx(T, rel=1e-12)
    # sound speed from its definition c² = (∂p/∂ρ)_s = γ (p + p∞)/ρ for a stiffened gas
    assert WATER.sound_speed(p, T) == pytest.approx(np.sqrt(g * (p + pinf) / rho), rel=1e-12)
    th = table(WATER, p, T)[0]
    np.testing.assert_allclose(th[[K.RHO, K.E_INT, K.C_SOUND]],
                               [rho, e, WATER.sound_speed(p, T)], rtol=1e-13)


def test_water_at_room_conditions():
    # 1 bar, 300 K: ρ ≈ 1000 kg/m³ and c ≈ 1625 m/s, the values the defaults were chosen for
    assert WATER.density(1e5, 300.0) == pytest.approx(1000.0, rel=1e-3)
    assert WATER.sound_speed(1e5, 300.0) == pytest.approx(1625.0, rel=1e-3)


def test_zero_p_inf_is_the_ideal_gas():
    gas = StiffenedGas(StiffenedGasConfig(gamma=1.4, p_inf=0.0, cv=717.5))
    ideal = IdealGas(IdealGasConfig(gamma=1.4, R=0.4 * 717.5))
    p, T = np.array([1e5, 3e6]), np.array([300.0, 2500.0])
    np.testing.assert_allclose(table(gas, p, T), table(ideal, p, T), rtol=1e-14)


def test_thermo_into_writes_every_column():
    assert np.isfinite(table(WATER, [1e5, 1e8], [300.0, 900.0])).all()
