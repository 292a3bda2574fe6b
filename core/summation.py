"""numpy's own summation order for a contiguous float64 array, as a numba loop (its bits).

``np.add.reduce`` of a contiguous array (``a.sum()``, and each row of ``a.sum(axis=-1)`` for a
C-ordered ``a``) starts from 0 and sums by blocks of 8 partial sums up to 128 entries, and by
halves above. A loop that must give the bits of such a numpy sum calls
``0.0 + pairwise_sum(a, lo, n)``.
"""

from __future__ import annotations

import numba
import numpy as np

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
