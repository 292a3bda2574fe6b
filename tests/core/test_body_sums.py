"""A body's per-step sums (core/body_sums.py) against the numpy forms they replace, bit for bit:
sizes across numpy's pairwise block (128) and its halvings, magnitudes over many decades."""

import numpy as np
import pytest

from blastfsi.core.body_sums import force_sums, force_sums_into, mass_sums, mass_sums_into


def _bits(x):
    return np.asarray(x, dtype=float).view(np.int64)


@pytest.mark.parametrize("n", [1, 3, 7, 63, 64, 65, 200, 450, 1031])
@pytest.mark.parametrize("dim", [2, 3])
def test_force_and_mass_sums_equal_the_numpy_forms_bitwise(n, dim):
    rng = np.random.default_rng(n * 10 + dim)
    force = rng.normal(size=(n, dim)) * 10.0 ** rng.uniform(-6, 6, (n, dim))
    velocity = rng.normal(size=(n, dim)) * 10.0 ** rng.uniform(-3, 3, (n, dim))
    mass = 10.0 ** rng.uniform(-4, 0, n)
    scratch, total = np.empty(n * dim), np.full(dim, np.nan)
    power = force_sums_into(force, velocity, scratch, total)
    want_total, want_power = force_sums(force, velocity)
    assert np.array_equal(_bits(total), _bits(want_total))
    assert _bits(power) == _bits(want_power)
    got = mass_sums_into(mass, velocity, scratch)
    want = mass_sums(mass, velocity)
    assert np.array_equal(_bits(got), _bits(want))
