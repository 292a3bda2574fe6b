"""The budget's compiled impulse recursion against its plain-numpy twin, bit for bit."""

import numpy as np
import pytest

from blastfsi.core.budget import AlphaImpulse
from blastfsi.core.integrator import GeneralizedAlpha


def _twin(rate, total, source, dt, alpha_m, gamma):
    """AlphaImpulse.add as numpy expressions (its implementation before the kernel)."""
    new = (source - (1.0 - alpha_m) * rate) / alpha_m
    step = dt * ((1.0 - gamma) * rate + gamma * new)
    return new, step, total + step


@pytest.mark.parametrize("rho_inf", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("shape, source_shape", [(4, (4,)), ((3, 2), (3, 2)), ((3, 2), (2,))])
def test_impulse_recursion_is_the_numpy_expression(rho_inf, shape, source_shape):
    levels = GeneralizedAlpha(rho_inf=rho_inf, passes=1).levels
    imp = AlphaImpulse(levels, shape)
    rng = np.random.default_rng(7)
    rate, total = np.zeros(shape), np.zeros(shape)
    for _ in range(5):
        source = rng.normal(size=source_shape) * 10.0 ** rng.integers(-8, 8)
        dt = float(rng.uniform(1e-8, 1e-3))
        imp.add(source, dt)
        rate, step, total = _twin(rate, total, source, dt, levels.alpha_m, levels.gamma)
        np.testing.assert_array_equal(imp.rate, rate)
        np.testing.assert_array_equal(imp.step, step)
        np.testing.assert_array_equal(imp.total, total)
