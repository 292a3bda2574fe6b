"""The measured explicit limit ω·Δt of an integrator on an order-2 block (core/stability.py),
and the levels that hand it to the solids."""

import math

import pytest

from blastfsi.core.errors import SceneError
from blastfsi.core.integrator import GeneralizedAlpha, generalized_alpha_levels
from blastfsi.core.stability import explicit_limit, spectral_radius
from blastfsi.core.testing import CentralDifference


def limit(rho, passes):
    return explicit_limit(GeneralizedAlpha(rho, passes))


def test_rho_one_limit_is_where_the_corrector_stops_contracting():
    # ρ∞ = 1 is the trapezoidal rule (radius 1 at any ω·Δt once converged); the mass-only
    # corrector contracts while α_f β (ω·Δt)² / α_m < 1, i.e. ω·Δt < sqrt(α_m/(α_f β)) = 2
    p = generalized_alpha_levels(1.0, 3)
    bound = math.sqrt(p.alpha_m / (p.alpha_f * p.beta))
    assert bound == pytest.approx(2.0)
    assert limit(1.0, 3) == pytest.approx(bound, abs=0.01)


@pytest.mark.parametrize("rho,passes", [(0.5, 3), (0.75, 3), (0.5, 2)])
def test_limit_separates_bounded_from_growing_runs(rho, passes):
    lim = limit(rho, passes)
    integ = GeneralizedAlpha(rho, passes)
    assert spectral_radius(integ, 0.97 * lim) <= 1.0 + 1e-9
    assert spectral_radius(integ, 1.03 * lim) > 1.0 + 1e-9


def test_measured_values():
    # the numbers quoted in docs/verification/rkpm.md (scan step 0.005)
    assert limit(0.5, 3) == pytest.approx(1.17, abs=0.006)
    assert limit(0.75, 3) == pytest.approx(0.85, abs=0.006)
    assert limit(0.5, 4) == pytest.approx(1.915, abs=0.006)


def test_levels_hand_the_measured_limit_to_the_solids():
    assert generalized_alpha_levels(0.5, 3).omega_dt_limit() == limit(0.5, 3)


def test_central_difference_limit_is_two():
    # the test-only central difference is stable for ω·Δt ≤ 2 (Hughes, The Finite Element
    # Method, §9.1.3): measured on its own step, and the closed form its levels quote
    assert explicit_limit(CentralDifference()) == pytest.approx(2.0, abs=0.006)
    assert CentralDifference.levels.omega_dt_limit() == 2.0


def test_one_pass_is_refused():
    with pytest.raises(SceneError, match="passes"):
        generalized_alpha_levels(0.5, 1).omega_dt_limit()
