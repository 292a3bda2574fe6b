"""The lumped LHS assembled by loops is the numpy twin's, bit for bit, for every mix of dense
(n, k, k) and diagonal (n, k) parts in any order (the fluid under penalty: a diagonal drag,
then the dense mass)."""

import itertools

import numpy as np
import pytest

from blastfsi.core.linalg import lumped_lhs, lumped_lhs_into


@pytest.mark.parametrize("kinds", [kinds for r in (1, 2, 3)
                                   for kinds in itertools.product(("dense", "diagonal"),
                                                                  repeat=r)])
def test_lumped_lhs_equals_the_numpy_twin_bitwise(kinds):
    rng = np.random.default_rng(len(kinds))
    n, k = 37, 4
    # coefficients of the generalized-α LHS's size range (α_f γ Δt ≈ 1e-7 ... α_m ≈ 0.8)
    parts = [(float(rng.uniform(1e-8, 1.0)),
              rng.normal(size=(n, k, k) if kind == "dense" else (n, k)) * 1e3)
             for kind in kinds]
    parts[0][1][0, 0, ...] = -0.0                         # a signed zero: 0 + (−0) is +0
    lhs = np.full((n, k, k), np.nan)                      # every entry must be written
    lumped_lhs_into(parts, lhs)
    assert lhs.tobytes() == lumped_lhs(parts, n, k).tobytes()
