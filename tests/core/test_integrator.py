"""Verification of the generalized-α predictor–multicorrector on ODEs with known solutions."""

import numpy as np
import pytest

from blastfsi.core.integrator import GeneralizedAlpha, generalized_alpha_levels
from blastfsi.core.linalg import solve_blocks, solve_blocks_into
from blastfsi.core.odes import FirstOrderODE, SecondOrderODE, amplification_matrix, spectral_radius

ROTATION = np.array([[0.0, -1.0], [1.0, 0.0]])  # ẏ = i y written for (Re y, Im y)


def run(system, integrator, dt, t_end):
    n = int(round(t_end / dt))
    t = 0.0
    for _ in range(n):
        integrator.step(system, t, dt)
        t += dt
    return system


def observed_order(errors, dts):
    return np.polyfit(np.log(dts), np.log(errors), 1)[0]


def test_parameters_for_rho_half():
    # formulation-notes §b.1: ρ∞ = 0.5 gives α_m = 5/6, α_f = 2/3, γ = 2/3, β = 49/144.
    p = generalized_alpha_levels(0.5, 3)
    assert (p.alpha_m, p.alpha_f, p.gamma) == pytest.approx((5 / 6, 2 / 3, 2 / 3), abs=1e-15)
    assert p.beta == pytest.approx(49 / 144, abs=1e-15)


@pytest.mark.parametrize("full_tangent, passes", [(False, 3), (True, 1)])
def test_second_order_accuracy_linear_decay(full_tangent, passes):
    # y' = −y, y(0) = 1: exact y(1) = e^{-1}.
    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    errors = []
    for dt in dts:
        s = run(FirstOrderODE([[-1.0]], [1.0], full_tangent), GeneralizedAlpha(0.5, passes), dt,
                1.0)
        errors.append(abs(s.block.q[0][0, 0] - np.exp(-1.0)))
    rate = observed_order(errors, dts)
    assert rate == pytest.approx(2.0, abs=0.1), f"observed order {rate:.3f}, errors {errors}"


@pytest.mark.parametrize("full_tangent, passes", [(False, 3), (True, 1)])
def test_second_order_accuracy_oscillator_first_order_form(full_tangent, passes):
    # (x, v)' = (−v... ) : ẏ = i y, y(0) = 1 → y(1) = (cos 1, sin 1).
    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    errors = []
    for dt in dts:
        s = run(FirstOrderODE(ROTATION, [1.0, 0.0], full_tangent), GeneralizedAlpha(0.5, passes),
                dt, 1.0)
        errors.append(np.linalg.norm(s.block.q[0][0] - [np.cos(1.0), np.sin(1.0)]))
    rate = observed_order(errors, dts)
    assert rate == pytest.approx(2.0, abs=0.1), f"observed order {rate:.3f}, errors {errors}"


@pytest.mark.parametrize("full_tangent, passes", [(False, 3), (True, 1)])
def test_second_order_accuracy_oscillator_second_order_block(full_tangent, passes):
    # ẍ + x = 0, x(0) = 1, ẋ(0) = 0 → x(1) = cos 1.
    dts = np.array([0.1, 0.05, 0.025, 0.0125])
    errors = []
    for dt in dts:
        s = run(SecondOrderODE(1.0, 0.0, 1.0, 1.0, 0.0, full_tangent),
                GeneralizedAlpha(0.5, passes), dt, 1.0)
        errors.append(abs(s.block.q[0][0, 0] - np.cos(1.0)))
    rate = observed_order(errors, dts)
    assert rate == pytest.approx(2.0, abs=0.1), f"observed order {rate:.3f}, errors {errors}"


@pytest.mark.parametrize("rho_inf", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("problem", ["decay", "oscillation"])
def test_amplification_at_large_step_equals_rho_inf(rho_inf, problem):
    # Jansen–Whiting–Hulbert: the spectral radius of the implicit first-order scheme tends to ρ∞
    # as |λ|Δt → ∞. Where the limit eigenvalue is defective (ρ∞ = 0; the oscillatory pair) the gap
    # closes only like (|λ|Δt)^(-1/2) (measured: 7.1e-7 at 1e12), so 1e14 puts it below 1e-6.
    a = [[-1.0]] if problem == "decay" else ROTATION
    y0 = [1.0] if problem == "decay" else [1.0, 0.0]
    amp = amplification_matrix(lambda: FirstOrderODE(a, y0, full_tangent=True),
                               GeneralizedAlpha(rho_inf, 1), 1e14)
    assert spectral_radius(amp) == pytest.approx(rho_inf, abs=1e-6)


@pytest.mark.parametrize("passes, omega_dt, expected", [
    # METHOD.md "Time integration": y' = iωy, ρ∞ = 0.5, mass-only LHS (independent derivation).
    (1, 0.1, 1.0066), (2, 0.5, 1.0149), (3, 0.5, 0.989), (3, 1.0, 0.867)])
def test_explicit_spectral_radius_matches_method_table(passes, omega_dt, expected):
    amp = amplification_matrix(lambda: FirstOrderODE(ROTATION, [1.0, 0.0]),
                               GeneralizedAlpha(0.5, passes), omega_dt)
    assert spectral_radius(amp) == pytest.approx(expected, abs=6e-4)


def test_one_and_two_passes_unstable_three_stable_for_undamped_oscillation():
    # The undamped mode must not grow: 1–2 passes grow for every tested ω·dt, 3 passes do not.
    for passes, stable in [(1, False), (2, False), (3, True)]:
        radii = [spectral_radius(amplification_matrix(
            lambda: FirstOrderODE(ROTATION, [1.0, 0.0]), GeneralizedAlpha(0.5, passes), w))
            for w in (0.1, 0.3, 0.5)]
        assert all(r <= 1.0 for r in radii) == stable, (passes, radii)


def test_dense_block_solver_twins_agree():
    rng = np.random.default_rng(0)
    lhs = rng.normal(size=(50, 4, 4)) + 4 * np.eye(4)
    rhs = rng.normal(size=(50, 4))
    fixed = rng.random((50, 4)) < 0.2
    out = np.empty_like(rhs)
    solve_blocks_into(lhs, rhs, fixed, out)
    np.testing.assert_allclose(out, solve_blocks(lhs, rhs, fixed), rtol=1e-12, atol=1e-12)
    assert np.all(out[fixed] == 0.0)


def test_invalid_parameters_rejected():
    with pytest.raises(ValueError, match="rho_inf"):
        GeneralizedAlpha(rho_inf=1.5)
    with pytest.raises(ValueError, match="passes"):
        GeneralizedAlpha(passes=0)


def test_debug_check_raises_on_shapes_and_reports_non_finite_values():
    from blastfsi.core import debug
    from blastfsi.core.blocks import Block, Tangent

    block = Block("b", order=1, q=[np.zeros((3, 2)), np.zeros((3, 2))])
    ok = Tangent((np.ones((3, 2)), np.ones((3, 2))))
    assert debug.check_block_outputs(block, ok) is None
    block.residual[1, 0] = np.nan          # an unstable state's NaN: reported, not raised
    assert "node 1, component 0" in debug.check_block_outputs(block, ok)
    with pytest.raises(AssertionError, match="shape"):
        debug.check_block_outputs(block, Tangent((np.ones((3, 2)), np.ones((2, 2)))))
