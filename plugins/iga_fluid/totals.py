"""∫U(Y_h) over the box by the residual's quadrature, in one loop: the budget's totals.

The totals are read at every step (the budget) and were five numpy sums over products of
temporaries. :func:`quadrature_totals_into` forms the same products per point and sums each
with :func:`pairwise_sum`, numpy's own summation order for a contiguous float64 array
(``np.add.reduce``: from 0, blocks of 8 partial sums up to 128 entries, halves above), so the
totals are the bits of :func:`quadrature_totals`, the numpy twin.
"""

from __future__ import annotations

import numba
import numpy as np

from . import kernels as K

#: the order of the entries of :func:`quadrature_totals_into`'s result
TOTALS = ("mass", "momentum_x", "momentum_y", "energy", "momentum_magnitude")
#: numpy's pairwise-summation block (``PW_BLOCKSIZE`` of its add loops)
_BLOCK = 128


#: deepest halving of :func:`pairwise_sum` held (2**64 entries: any array)
_DEPTH = 64


@numba.njit(cache=True, nogil=True)
def _block_sum(a, lo, n):
    """Σ a[lo:lo + n], n ≤ 128, as numpy's add loop: 8 partial sums, then the rest."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = lo + 8
    end8 = lo + n - n % 8
    while i < end8:
        r0 += a[i]
        r1 += a[i + 1]
        r2 += a[i + 2]
        r3 += a[i + 3]
        r4 += a[i + 4]
        r5 += a[i + 5]
        r6 += a[i + 6]
        r7 += a[i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < lo + n:
        res += a[i]
        i += 1
    return res


@numba.njit(cache=True, nogil=True)
def _half(n):
    """Where numpy splits n > 128 entries: half of them, down to a multiple of 8."""
    h = n // 2
    return h - h % 8


@numba.njit(cache=True, nogil=True)
def pairwise_sum(a, lo, n):
    """Σ a[lo:lo + n] in numpy's order for a contiguous float64 array (its bits).

    numpy recurses: (first half) + (second half) above 128 entries. Written as a loop over an
    explicit stack (numba's cache cannot hold a recursive function): a frame is (start,
    length, which child is due), the finished left half waits in ``left``.
    """
    if n <= _BLOCK:
        return _block_sum(a, lo, n)
    frames = np.empty((_DEPTH, 3), np.int64)
    left = np.empty(_DEPTH)
    frames[0, 0], frames[0, 1], frames[0, 2] = lo, n, 0
    top = 1
    while True:
        f = top - 1
        start, length = frames[f, 0], frames[f, 1]
        if length > _BLOCK:                        # split: the left half first
            frames[f, 2] = 1
            frames[top, 0], frames[top, 1], frames[top, 2] = start, _half(length), 0
            top += 1
            continue
        val = _block_sum(a, start, length)
        top -= 1
        while top > 0:                             # hand the value to the waiting frames
            p = top - 1
            if frames[p, 2] == 1:                  # its left half: keep it, the right is due
                left[p] = val
                frames[p, 2] = 2
                h = _half(frames[p, 1])
                frames[top, 0], frames[top, 1] = frames[p, 0] + h, frames[p, 1] - h
                frames[top, 2] = 0
                top += 1
                break
            val = left[p] + val                    # its right half: the frame is done
            top -= 1
        if top == 0:
            return val


@numba.njit(cache=True, nogil=True)
def quadrature_totals_into(weights, yq, thermo, scratch, out):
    """``out`` (5,) = Σ_q w_q (ρ, ρu1, ρu2, ρE, ρ|u|) at the quadrature points.

    ``weights`` (m,), ``yq`` (m, 4) Y = (p, u1, u2, T) and ``thermo`` (m, 7) the gas table at
    the points; ``scratch`` (5, m) holds the products. Each product is rounded as numpy's
    expression forms it (w ρ first, then times the factor).
    """
    m = weights.shape[0]
    for q in range(m):
        wr = weights[q] * thermo[q, K.RHO]
        u1 = yq[q, 1]
        u2 = yq[q, 2]
        scratch[0, q] = wr
        scratch[1, q] = wr * u1
        scratch[2, q] = wr * u2
        scratch[3, q] = wr * (thermo[q, K.E_INT] + 0.5 * (u1 * u1 + u2 * u2))
        scratch[4, q] = wr * np.hypot(u1, u2)
    for k in range(out.shape[0]):
        out[k] = 0.0 + pairwise_sum(scratch[k], 0, m)   # np.add.reduce starts from 0


def quadrature_totals(weights: np.ndarray, yq: np.ndarray, thermo: np.ndarray) -> np.ndarray:
    """Plain-numpy twin of :func:`quadrature_totals_into` (allocates; for tests)."""
    wr = weights * thermo[:, K.RHO]
    u1, u2 = yq[:, 1], yq[:, 2]
    etot = thermo[:, K.E_INT] + 0.5 * (u1 * u1 + u2 * u2)
    return np.array([wr.sum(), (wr * u1).sum(), (wr * u2).sum(), (wr * etot).sum(),
                     (wr * np.hypot(u1, u2)).sum()])
