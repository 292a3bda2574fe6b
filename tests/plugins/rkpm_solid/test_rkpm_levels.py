"""The RKPM solid's stable step follows the integrator levels it is built for."""

import numpy as np
import pytest

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.stability import explicit_limit


def limit(rho, passes):
    return explicit_limit(GeneralizedAlpha(rho, passes))


def test_solid_stable_dt_follows_the_levels(make_solid):
    from blastfsi.core.config import from_mapping
    from blastfsi.plugins.rkpm_solid.config import RKPMSolidConfig
    from blastfsi.plugins.rkpm_solid.model import RKPMSolid

    s = make_solid(upper=(0.5, 0.3), h=0.05)
    cfg = from_mapping(RKPMSolidConfig, {"geometry": {"shape": "rectangle", "lower": [0, 0],
                                                      "upper": [0.5, 0.3], "spacing": 0.05}})
    s75 = RKPMSolid(cfg, s.material, None, GeneralizedAlpha(0.75, 3).levels)
    ratio = s75.stable_dt().dt / s.stable_dt().dt
    assert ratio == pytest.approx(limit(0.75, 3) / limit(0.5, 3), rel=1e-12)
    assert np.isfinite(ratio) and ratio < 1
