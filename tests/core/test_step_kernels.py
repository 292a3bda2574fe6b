"""The integrator's per-block loops are the numpy forms they replace, bit for bit."""

import numpy as np
import pytest

from blastfsi.core.integrator import generalized_alpha_levels
from blastfsi.core.step_kernels import (
    alpha_level,
    alpha_levels_into,
    predict,
    predict_into,
    update,
    update_into,
)

LEVELS = generalized_alpha_levels(0.5, 3)   # the scene default's α_m, α_f, γ, β


def _arrays(rng, shape, count):
    # six decades, both signs: a reassociated or fused operation rounds differently
    return [rng.normal(size=shape) * 10.0 ** rng.uniform(-3, 3, shape) for _ in range(count)]


@pytest.mark.parametrize("shape", [(1, 1), (450, 2), (484, 4)])   # the demo's bar and fluid
@pytest.mark.parametrize("order", [1, 2])
def test_alpha_levels_equal_the_numpy_twin_bitwise(shape, order):
    rng = np.random.default_rng(shape[0] + order)
    q, old = _arrays(rng, shape, order + 1), _arrays(rng, shape, order + 1)
    qa = [np.empty(shape) for _ in q]
    alpha_levels_into(q, old, qa, LEVELS.alpha_f, LEVELS.alpha_m)
    for i in range(order + 1):
        a = LEVELS.alpha_m if i == order else LEVELS.alpha_f
        assert qa[i].tobytes() == alpha_level(q[i], old[i], a).tobytes()


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("bad", [False, True])
def test_update_equals_the_numpy_twin_bitwise(order, bad):
    rng = np.random.default_rng(order + 2 * bad)
    q = _arrays(rng, (37, 3), order + 1)
    delta = _arrays(rng, (37, 3), 1)[0]
    if bad:
        delta[20, 1] = np.nan                      # reported, after every entry is updated
    dt = 1.25e-7                                   # the demo's step
    twin = [a.copy() for a in q]
    finite = update_into(q, delta, dt, LEVELS.gamma, LEVELS.beta)
    assert finite == update(twin, delta, dt, LEVELS.gamma, LEVELS.beta) == (not bad)
    for a, b in zip(q, twin):
        assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("order", [1, 2])
def test_predict_equals_the_numpy_twin_bitwise(order):
    rng = np.random.default_rng(10 + order)
    old = _arrays(rng, (450, 2), order + 1)        # the demo bar's shape
    q, twin = _arrays(rng, (450, 2), order + 1), _arrays(rng, (450, 2), order + 1)
    dt = 1.25e-7                                   # the demo's step
    predict_into(q, old, dt, LEVELS.gamma, LEVELS.beta)
    predict(twin, old, dt, LEVELS.gamma, LEVELS.beta)
    for a, b in zip(q, twin):
        assert a.tobytes() == b.tobytes()
