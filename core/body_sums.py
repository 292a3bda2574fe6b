"""A body's sums that the step books once a step, as numba loops in numpy's order (its bits).

``CoupledSystem.accept_step`` books Σ_P f_P and Σ_P f_P·v_P of each body, and
``ParticipantSystem.budget_totals`` its Σ m_P and Σ ½ m_P |v_P|². In numpy these were a
reduction along the rows (``f.sum(axis=0)``: row by row from zero) and full sums of temporary
products (``np.sum(f * v)``: numpy's pairwise order over the flattened products), ≈ 40 µs a step
on the demo's bar (docs/benchmarks/step_overhead.md §1g). The loops form the same products and
sum them in those orders (:mod:`.summation`), so the results are the numpy forms' bits (the
twins :func:`force_sums` and :func:`mass_sums`, tests/core/test_body_sums.py). ``m @ v`` stays
BLAS's.
"""

from __future__ import annotations

import numba
import numpy as np

from .summation import pairwise_sum


@numba.njit(cache=True, nogil=True)
def force_sums_into(force, velocity, scratch, total):
    """``total`` (d,) = Σ_P force_P (row by row from zero); returns Σ_P force_P·velocity_P
    (the products in ``scratch`` (≥ n d,), summed pairwise from zero)."""
    n, dim = force.shape
    for j in range(dim):
        total[j] = 0.0
    for p in range(n):
        for j in range(dim):
            total[j] += force[p, j]
            scratch[p * dim + j] = force[p, j] * velocity[p, j]
    return 0.0 + pairwise_sum(scratch, 0, n * dim)


def force_sums(force, velocity):
    """Plain-numpy twin of :func:`force_sums_into`: (Σ f (d,), Σ f·v)."""
    return force.sum(axis=0), float(np.sum(force * velocity))


@numba.njit(cache=True, nogil=True)
def mass_sums_into(mass, velocity, scratch):
    """(Σ_P m_P, Σ_P ½ m_P |v_P|²) of ``mass`` (n,) and ``velocity`` (n, d): ``m.sum()`` and
    ``0.5 * np.sum(m[:, None] * v * v)`` (the products (m v) v in ``scratch`` (≥ n d,))."""
    n, dim = velocity.shape
    for p in range(n):
        for j in range(dim):
            scratch[p * dim + j] = (mass[p] * velocity[p, j]) * velocity[p, j]
    return 0.0 + pairwise_sum(mass, 0, n), 0.5 * (0.0 + pairwise_sum(scratch, 0, n * dim))


def mass_sums(mass, velocity):
    """Plain-numpy twin of :func:`mass_sums_into`."""
    return float(mass.sum()), float(0.5 * np.sum(mass[:, None] * velocity * velocity))
