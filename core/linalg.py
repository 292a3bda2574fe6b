"""Node-by-node solves of lumped left-hand sides: the dense per-node kernel, and the lumped
step solve ``LHS Δ = −R`` of a block for given :class:`~blastfsi.core.levels.StepLevels`
(the integrator's own solve, and a coupling's when it solves its blocks jointly).

The numba kernels are compiled on first use only (importing this module compiles nothing);
their numpy twins :func:`solve_blocks` and :func:`lumped_lhs` are the references in tests.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .blocks import Block, Tangent
    from .levels import StepLevels

_KERNELS: dict = {}


def _kernel():
    """The node-by-node solve (compiled on first use)."""
    if "solve" not in _KERNELS:
        _compile()
    return _KERNELS["solve"]


def _compile() -> None:
    import numba

    @numba.njit(cache=True, nogil=True)
    def solve_blocks_kernel(lhs, rhs, fixed, out):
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

    @numba.njit(cache=True, nogil=True)
    def add_dense_into(lhs, c, m, first):
        """lhs = c m (``first``) or lhs += c m, m (n, k, k)."""
        n, k, _ = lhs.shape
        for node in range(n):
            for i in range(k):
                for j in range(k):
                    term = c * m[node, i, j]
                    lhs[node, i, j] = term if first else lhs[node, i, j] + term

    @numba.njit(cache=True, nogil=True)
    def add_diagonal_into(lhs, c, m, first):
        """lhs = diag(c m) (``first``: 0 off the diagonal) or its diagonal += c m, m (n, k)."""
        n, k, _ = lhs.shape
        for node in range(n):
            for i in range(k):
                if first:
                    for j in range(k):
                        lhs[node, i, j] = 0.0
                lhs[node, i, i] += c * m[node, i]

    _KERNELS.update(solve=solve_blocks_kernel, dense=add_dense_into, diagonal=add_diagonal_into)


def solve_blocks_into(lhs: np.ndarray, rhs: np.ndarray, fixed: np.ndarray, out: np.ndarray) -> None:
    """Solve ``lhs[n] out[n] = rhs[n]`` for every node, fixed DOFs held at zero.

    ``lhs`` (n, k, k), ``rhs`` (n, k), ``fixed`` (n, k) bool, ``out`` (n, k) written in place.
    """
    _kernel()(lhs, rhs, fixed, out)


def solve_blocks(lhs: np.ndarray, rhs: np.ndarray, fixed: np.ndarray) -> np.ndarray:
    """Plain-numpy twin of :func:`solve_blocks_into` (allocates; for tests)."""
    a = lhs.copy()
    b = np.where(fixed, 0.0, rhs)
    rows, cols = np.nonzero(fixed)
    a[rows, cols, :] = 0.0
    a[rows, :, cols] = 0.0
    a[rows, cols, cols] = 1.0
    return np.linalg.solve(a, b[..., None])[..., 0]


def lumped_lhs_into(parts: list[tuple[float, np.ndarray]], lhs: np.ndarray) -> None:
    """``lhs`` (n, k, k) = Σ c m over ``parts`` in their order: m (n, k, k) dense per node,
    m (n, k) on the diagonal (each part's products rounded, then added: the bits of
    :func:`lumped_lhs`, the numpy twin)."""
    if "solve" not in _KERNELS:
        _compile()
    for step, (c, m) in enumerate(parts):
        _KERNELS["dense" if m.ndim == 3 else "diagonal"](lhs, float(c), m, step == 0)


def lumped_lhs(parts: list[tuple[float, np.ndarray]], n: int, k: int) -> np.ndarray:
    """Plain-numpy twin of :func:`lumped_lhs_into` (allocates; for tests)."""
    lhs = np.empty((n, k, k))
    diag = np.arange(k)
    first = True
    for c, m in parts:
        if m.ndim == 3 and first:
            np.multiply(m, c, out=lhs)
        elif m.ndim == 3:
            lhs += c * m
        else:
            if first:
                lhs[...] = 0.0
            lhs[:, diag, diag] += c * m
        first = False
    return lhs


def lhs_coefficients(order: int, dt: float, p: StepLevels) -> list[float]:
    """Coefficient of ∂R/∂q[i] in the LHS, for i = 0..order."""
    if order == 1:
        return [p.alpha_f * p.gamma * dt, p.alpha_m]
    return [p.alpha_f * p.beta * dt * dt, p.alpha_f * p.gamma * dt, p.alpha_m]


def solve_lumped_into(block: Block, tangent: Tangent, dt: float, p: StepLevels,
                      out: np.ndarray, work: dict | None = None) -> None:
    """Solve ``LHS Δ = −R`` node by node; fixed DOFs get Δ = 0.

    Diagonal tangents are solved by division; dense per-node blocks by
    :func:`~blastfsi.core.linalg.solve_blocks_into`. ``work`` caches the dense LHS buffer.
    """
    if tangent.by_order[block.order] is None:
        raise ValueError(f"block {block.name!r}: the tangent has no mass (∂R/∂q[{block.order}])")
    coeffs = lhs_coefficients(block.order, dt, p)
    parts = [(c, m) for c, m in zip(coeffs, tangent.by_order) if m is not None]
    if all(m.ndim == 2 for _, m in parts):
        c0, m0 = parts[0]
        np.multiply(m0, c0, out=out)
        for c, m in parts[1:]:
            out += c * m
        np.divide(block.residual, out, out=out)
        np.negative(out, out=out)
        out[block.fixed] = 0.0
        return
    n, k = block.shape
    lhs = work.get("lhs") if work is not None else None
    if lhs is None or lhs.shape != (n, k, k):
        lhs = np.empty((n, k, k))
        if work is not None:
            work["lhs"] = lhs
    lumped_lhs_into(parts, lhs)
    rhs = work.get("rhs") if work is not None else None
    if rhs is None or rhs.shape != (n, k):   # allocated once (setdefault built one every pass)
        rhs = np.empty((n, k))
        if work is not None:
            work["rhs"] = rhs
    np.negative(block.residual, out=rhs)
    solve_blocks_into(lhs, rhs, block.fixed, out)
