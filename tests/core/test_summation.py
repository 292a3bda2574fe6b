"""numpy's summation order as a loop: the bits of ``ndarray.sum`` (the twin)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.core.summation import pairwise_sum


@settings(max_examples=60, deadline=None)
@given(n=st.integers(0, 5000), seed=st.integers(0, 10_000))
def test_pairwise_sum_is_numpys_sum_bitwise(n, seed):
    # entries over six decades, both signs: any other order of the additions rounds differently
    rng = np.random.default_rng(seed)
    a = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 3, n)
    assert 0.0 + pairwise_sum(a, 0, n) == a.sum()


@settings(max_examples=40, deadline=None)
@given(rows=st.integers(1, 40), cols=st.integers(1, 140), seed=st.integers(0, 10_000))
def test_each_row_is_numpys_row_sum_bitwise(rows, cols, seed):
    # a.sum(axis=1) of a C-ordered array sums each row as a contiguous array (the penalty's
    # drag per node); cols up to 140 cross the 8-entry and 128-entry blocks
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((rows, cols)) * 10.0 ** rng.uniform(-3, 3, (rows, cols))
    flat = a.ravel()
    got = np.array([0.0 + pairwise_sum(flat, r * cols, cols) for r in range(rows)])
    assert got.tobytes() == a.sum(axis=1).tobytes()
