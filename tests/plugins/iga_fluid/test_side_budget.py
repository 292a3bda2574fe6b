"""The side budget's loops equal the numpy operations they replace, bit for bit."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.plugins.iga_fluid.budget import SIDES, _add_reaction_into


@settings(max_examples=40, deadline=None)
@given(n_ctrl=st.integers(1, 40), seed=st.integers(0, 2**31 - 1))
def test_reaction_sums_equal_bincount_bitwise(n_ctrl, seed):
    rng = np.random.default_rng(seed)
    side = rng.integers(-1, len(SIDES), (n_ctrl, 4))        # −1: a free row
    flat = np.flatnonzero(side.ravel() >= 0)
    key = side.ravel()[flat] * 4 + flat % 4
    residual = rng.normal(size=(n_ctrl, 4)) * 10.0 ** rng.uniform(-3, 3, (n_ctrl, 4))
    reaction = rng.normal(size=(len(SIDES), 4))
    # the array form: np.take, then np.bincount added to the reactions
    want = reaction.ravel() + np.bincount(key, weights=residual.ravel()[flat],
                                          minlength=reaction.size)
    _add_reaction_into(residual.reshape(-1), flat, key, np.empty(reaction.size),
                       reaction.reshape(-1))
    assert np.array_equal(reaction.ravel().view(np.int64), want.view(np.int64))
