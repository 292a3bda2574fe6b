"""The measured explicit limit ω·Δt of the core integrator on an order-2 block."""

import math

import numpy as np
import pytest

from blastfsi.core.errors import SceneError
from blastfsi.core.integrator import AlphaParameters
from blastfsi.plugins.rkpm_solid.stability import explicit_limit, spectral_radius


def test_rho_one_limit_is_where_the_corrector_stops_contracting():
    # ρ∞ = 1 is the trapezoidal rule (radius 1 at any ω·Δt once converged); the mass-only
    # corrector contracts while α_f β (ω·Δt)² / α_m < 1, i.e. ω·Δt < sqrt(α_m/(α_f β)) = 2
    p = AlphaParameters.from_rho_inf(1.0)
    bound = math.sqrt(p.alpha_m / (p.alpha_f * p.beta))
    assert bound == pytest.approx(2.0)
    assert explicit_limit(1.0, 3) == pytest.approx(bound, abs=0.01)


@pytest.mark.parametrize("rho,passes", [(0.5, 3), (0.75, 3), (0.5, 2)])
def test_limit_separates_bounded_from_growing_runs(rho, passes):
    lim = explicit_limit(rho, passes)
    assert spectral_radius(0.97 * lim, rho, passes) <= 1.0 + 1e-9
    assert spectral_radius(1.03 * lim, rho, passes) > 1.0 + 1e-9


def test_measured_values():
    # the numbers quoted in docs/verification/rkpm.md (scan step 0.005)
    assert explicit_limit(0.5, 3) == pytest.approx(1.17, abs=0.006)
    assert explicit_limit(0.75, 3) == pytest.approx(0.85, abs=0.006)
    assert explicit_limit(0.5, 4) == pytest.approx(1.915, abs=0.006)


def test_one_pass_is_refused():
    with pytest.raises(SceneError, match="passes"):
        explicit_limit(0.5, 1)


def test_solid_uses_the_scene_time_settings(make_solid):
    from blastfsi.core.config import from_mapping
    from blastfsi.core.scene import TimeConfig
    from blastfsi.plugins.rkpm_solid.config import RKPMSolidConfig
    from blastfsi.plugins.rkpm_solid.model import RKPMSolid

    s = make_solid(upper=(0.5, 0.3), h=0.05)
    cfg = from_mapping(RKPMSolidConfig, {"geometry": {"shape": "rectangle", "lower": [0, 0],
                                                      "upper": [0.5, 0.3], "spacing": 0.05}})
    s75 = RKPMSolid(cfg, s.material, None, TimeConfig(end=1.0, rho_inf=0.75))
    ratio = s75.stable_dt().dt / s.stable_dt().dt
    assert ratio == pytest.approx(explicit_limit(0.75, 3) / explicit_limit(0.5, 3), rel=1e-12)
    assert np.isfinite(ratio) and ratio < 1
