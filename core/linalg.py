"""Node-by-node dense solves for block-lumped left-hand sides.

The numba kernel is compiled on first use only (importing this module compiles nothing); its
numpy twin :func:`solve_blocks_np` is the reference in tests.
"""

from __future__ import annotations

import numpy as np

_KERNEL = None


def _kernel():
    global _KERNEL
    if _KERNEL is None:
        import numba

        @numba.njit(cache=True, nogil=True)
        def solve_blocks(lhs, rhs, fixed, out):
            n, k = rhs.shape
            a = np.empty((k, k))
            b = np.empty(k)
            for node in range(n):
                for i in range(k):
                    b[i] = 0.0 if fixed[node, i] else rhs[node, i]
                    for j in range(k):
                        if fixed[node, i] or fixed[node, j]:
                            a[i, j] = 1.0 if i == j else 0.0
                        else:
                            a[i, j] = lhs[node, i, j]
                # Gaussian elimination with partial pivoting.
                for c in range(k):
                    piv = c
                    big = abs(a[c, c])
                    for r in range(c + 1, k):
                        if abs(a[r, c]) > big:
                            big = abs(a[r, c])
                            piv = r
                    if piv != c:
                        for j in range(k):
                            a[c, j], a[piv, j] = a[piv, j], a[c, j]
                        b[c], b[piv] = b[piv], b[c]
                    inv = 1.0 / a[c, c]
                    for r in range(c + 1, k):
                        f = a[r, c] * inv
                        if f != 0.0:
                            for j in range(c, k):
                                a[r, j] -= f * a[c, j]
                            b[r] -= f * b[c]
                for i in range(k - 1, -1, -1):
                    s = b[i]
                    for j in range(i + 1, k):
                        s -= a[i, j] * out[node, j]
                    out[node, i] = s / a[i, i]

        _KERNEL = solve_blocks
    return _KERNEL


def solve_blocks_into(lhs: np.ndarray, rhs: np.ndarray, fixed: np.ndarray, out: np.ndarray) -> None:
    """Solve ``lhs[n] out[n] = rhs[n]`` for every node, fixed DOFs held at zero.

    ``lhs`` (n, k, k), ``rhs`` (n, k), ``fixed`` (n, k) bool, ``out`` (n, k) written in place.
    """
    _kernel()(lhs, rhs, fixed, out)


def solve_blocks_np(lhs: np.ndarray, rhs: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """Plain-numpy twin of :func:`solve_blocks_into` (allocates; for tests)."""
    a = lhs.copy()
    b = np.where(fixed, 0.0, rhs)
    rows, cols = np.nonzero(fixed)
    a[rows, cols, :] = 0.0
    a[rows, :, cols] = 0.0
    a[rows, cols, cols] = 1.0
    return np.linalg.solve(a, b[..., None])[..., 0]
