"""The pair limits of :class:`.limiter.PairFluxLimiter` with the pair steps computed only where
they are read.

:func:`.limiter.pair_limits_into` reads the step of a pair (i, j) towards the base,
``steps[k]``, only where i is in the limited set S, and its step back from U^H, ``back[k]``,
only where i is not and the pair's limit is below 1 (1 − l_ij > back_ij cannot hold for l_ij = 1:
back ≥ 0). :func:`.limiter.pair_steps_into` computed both for every pair, twice the bound's
root per pair, the largest part of the limiting at 20² (docs/benchmarks/fluid_limiter.md). Here
a row's steps are computed when the row joins S, a pair's step back when it is first read, by
the same expressions, so the limits are the eager ones' bits (the twin test,
tests/plugins/iga_fluid/test_limiter_work.py, against the eager kernels and the numpy twins of
:mod:`.reference`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .limiter import _largest_step, limits_of_into, pair_direction


@njit(cache=True, nogil=True)
def _row_steps_into(i, base, flux, mass, row_ptr, cols, bounds, exempt, g, out_t):
    """out_t over row i as :func:`.limiter.pair_steps_into` forms it (1 where i is exempt)."""
    s = (row_ptr[i + 1] - row_ptr[i] - 1) / mass[i]
    for k in range(row_ptr[i], row_ptr[i + 1]):
        zero = pair_direction(flux, k, s, g)
        if exempt[i] or cols[k] == i or zero:
            out_t[k] = 1.0
        else:
            out_t[k] = _largest_step(base[i], g, bounds[i])


@njit(cache=True, nogil=True)
def _step_back(i, k, u_high, flux, mass, row_ptr, cols, bounds, exempt, g):
    """out_back[k] of :func:`.limiter.pair_steps_into` for the pair k of row i (1 where i is
    exempt)."""
    s = (row_ptr[i + 1] - row_ptr[i] - 1) / mass[i]
    zero = pair_direction(flux, k, s, g)
    if exempt[i] or cols[k] == i or zero:
        return 1.0
    for r in range(4):
        g[r] = -g[r]
    return _largest_step(u_high[i], g, bounds[i])


@njit(cache=True, nogil=True)
def lazy_pair_limits_into(base, u_high, flux, mass, row_ptr, cols, bounds, transpose, exempt,
                          limited, steps, back, have_steps, have_back, out_l):
    """:func:`.limiter.pair_steps_into` (base the low-order state, the pairs of ``exempt`` rows
    at 1) followed by :func:`.limiter.pair_limits_into`, the steps computed where they are read
    (into ``steps``, ``back``; ``have_steps`` (n,) and ``have_back`` (nnz,) are work flags).
    ``limited`` on entry: the points outside their bounds; on return the set S. Returns its
    size."""
    n = row_ptr.size - 1
    g = np.empty(4)
    have_steps[:] = False
    have_back[:] = False
    while True:
        for i in range(n):
            if limited[i] and not have_steps[i]:
                _row_steps_into(i, base, flux, mass, row_ptr, cols, bounds, exempt, g, steps)
                have_steps[i] = True
        limits_of_into(steps, row_ptr, cols, transpose, limited, out_l)
        grown = False
        for i in range(n):
            if limited[i]:
                continue
            for k in range(row_ptr[i], row_ptr[i + 1]):
                if out_l[k] == 1.0:
                    continue                     # 1 − l = 0 > back_k cannot hold
                if not have_back[k]:
                    back[k] = _step_back(i, k, u_high, flux, mass, row_ptr, cols, bounds,
                                         exempt, g)
                    have_back[k] = True
                if 1.0 - out_l[k] > back[k]:
                    limited[i] = True
                    grown = True
                    break
        if not grown:
            break
    size = 0
    for i in range(n):
        size += limited[i]
    return size
