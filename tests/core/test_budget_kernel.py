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


def _numpy_accept(budget, totals, rates, dt):
    """Budget.accept's numpy path (the kernel's twin): sum of the sides, two impulses."""
    budget.sides = rates.sides
    budget.boundary.add(sum(rates.sides.values()), dt)
    budget.defect.add(rates.defect, dt)
    np.subtract(totals, budget.totals, out=budget.step_change)
    budget.totals[...] = totals


@pytest.mark.parametrize("dim", [2, 3])
def test_accept_kernel_is_the_numpy_path(dim):
    from blastfsi.core.budget import Budget
    from blastfsi.core.interfaces import BoundaryRates

    levels = GeneralizedAlpha(rho_inf=0.5, passes=1).levels
    compiled, twin = Budget(levels, dim), Budget(levels, dim)
    n = dim + 2
    rng = np.random.default_rng(11)
    start = rng.normal(size=n)
    compiled.start(start)
    twin.start(start)
    for _ in range(5):
        scale = 10.0 ** rng.integers(-8, 8)          # forces of any size, signs mixed
        rates = BoundaryRates(sides={s: rng.normal(size=n) * scale for s in "abcd"},
                              defect=rng.normal(size=n) * scale)
        totals, dt = rng.normal(size=n), float(rng.uniform(1e-8, 1e-3))
        compiled.accept(totals, rates, dt)
        _numpy_accept(twin, totals, rates, dt)
        for a, b in ((compiled.boundary, twin.boundary), (compiled.defect, twin.defect)):
            for name in ("rate", "step", "total"):
                np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
        np.testing.assert_array_equal(compiled.totals, twin.totals)
        np.testing.assert_array_equal(compiled.step_change, twin.step_change)
