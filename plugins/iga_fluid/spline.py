"""The spline space of the background: open knot vectors, tensor-product (rational) basis, tables.

One job: everything about the basis. The geometry map is the identity on the rectangle (knot
values are physical coordinates), so physical gradients are parametric gradients and the
parent-element metric of element e is G = diag(4/h_x², 4/h_y²) with h the knot-span widths
(ξ ∈ [−1, 1] per span; formulation-notes §a.4, §7.3).

Basis tables: elements with identical basis functions on their span (every interior span of a
uniform knot vector, per direction) share one table; with NURBS weights every element has its
own. See the layout notes in :mod:`.kernels`.
"""

from __future__ import annotations

import numpy as np

from blastfsi.core.errors import SceneError


def open_uniform_knots(a: float, b: float, n_elements: int, p: int) -> np.ndarray:
    """Open (p+1-fold end knots) uniform knot vector on [a, b] with ``n_elements`` spans."""
    inner = np.linspace(a, b, n_elements + 1)
    return np.concatenate([np.full(p, a), inner, np.full(p, b)])


def greville(knots: np.ndarray, p: int) -> np.ndarray:
    """Greville abscissae (control-point locations) of the degree-p basis on ``knots``."""
    n = len(knots) - p - 1
    return np.array([knots[i + 1:i + p + 1].mean() for i in range(n)])


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """n-point Gauss–Legendre points and weights on [−1, 1]."""
    return np.polynomial.legendre.leggauss(n)


class SplineSpace:
    """Tensor-product B-spline (or NURBS) space of degree p on a rectangle.

    Control points are numbered ``A = ix + nbx * iy``. ``weights`` (n_ctrl,) makes the basis
    rational R_A = N_A w_A / Σ_B N_B w_B.
    """

    def __init__(self, lower, upper, elements, degree: int, weights=None):
        from . import kernels  # compiled on first use

        self._k = kernels
        self.p = int(degree)
        self.nx, self.ny = (int(n) for n in elements)
        self.lower = np.asarray(lower, float)
        self.upper = np.asarray(upper, float)
        self.knots_x = open_uniform_knots(self.lower[0], self.upper[0], self.nx, self.p)
        self.knots_y = open_uniform_knots(self.lower[1], self.upper[1], self.ny, self.p)
        self.nbx = self.nx + self.p
        self.nby = self.ny + self.p
        self.n_ctrl = self.nbx * self.nby
        self.n_local = (self.p + 1) ** 2
        self.rational = weights is not None
        self.weights = (np.asarray(weights, float).copy() if weights is not None
                        else np.ones(self.n_ctrl))
        if self.weights.shape != (self.n_ctrl,):
            raise SceneError("background.weights", f"needs {self.n_ctrl} values",
                             value=self.weights.size)
        gx = greville(self.knots_x, self.p)
        gy = greville(self.knots_y, self.p)
        self.control_points = np.stack([np.tile(gx, self.nby), np.repeat(gy, self.nbx)], axis=1)
        self.h = np.array([(self.upper[0] - self.lower[0]) / self.nx,
                           (self.upper[1] - self.lower[1]) / self.ny])

    # -- evaluation ---------------------------------------------------------------------------

    def basis_at(self, points, gradients: bool = False):
        """(indices (m, nloc), values (m, nloc), grads (m, nloc, 2) or None, inside (m,))."""
        pts = np.ascontiguousarray(np.asarray(points, float).reshape(-1, 2))
        m = pts.shape[0]
        idx = np.empty((m, self.n_local), dtype=np.int64)
        val = np.empty((m, self.n_local))
        grad = np.empty((m, self.n_local, 2)) if gradients else np.empty((1, 1, 2))
        inside = np.empty(m, dtype=np.bool_)
        self._k.basis_2d_at_points_into(self.knots_x, self.knots_y, self.p, self.nbx, self.nby,
                                        self.weights, self.rational, pts, gradients, idx, val,
                                        grad, inside)
        return idx, val, (grad if gradients else None), inside

    # -- element tables -----------------------------------------------------------------------

    def element_ctrl(self) -> np.ndarray:
        """(nel, nloc) control points of each element, local a = ax + (p+1) ay."""
        n1 = self.p + 1
        ex, ey = np.meshgrid(np.arange(self.nx), np.arange(self.ny), indexing="xy")
        ex, ey = ex.ravel(), ey.ravel()                      # e = ex + nx ey
        ax, ay = np.meshgrid(np.arange(n1), np.arange(n1), indexing="xy")
        ax, ay = ax.ravel(), ay.ravel()                      # a = ax + n1 ay
        return ((ex[:, None] + ax[None, :]) + self.nbx * (ey[:, None] + ay[None, :])).astype(
            np.int64)

    def _span_classes(self, knots, n_el, xi):
        """Class id per span: spans whose shifted basis values agree share an id."""
        vals = np.empty((n_el, xi.size, self.p + 1))
        work = np.empty((self.p + 1, self.p + 3))
        nv = np.empty(self.p + 1)
        dv = np.empty(self.p + 1)
        for e in range(n_el):
            a, b = knots[e + self.p], knots[e + self.p + 1]
            for q, s in enumerate(xi):
                x = 0.5 * (a + b) + 0.5 * (b - a) * s
                self._k.basis_d1_into(knots, self.p, e + self.p, x, nv, dv, work)
                vals[e, q] = nv
        ids = np.empty(n_el, dtype=np.int64)
        reps: list[int] = []
        for e in range(n_el):
            for c, r in enumerate(reps):
                if np.allclose(vals[e], vals[r], rtol=0, atol=1e-13):
                    ids[e] = c
                    break
            else:
                ids[e] = len(reps)
                reps.append(e)
        return ids, len(reps)

    def quadrature_points(self, n: int) -> np.ndarray:
        """(nel * n², 2) Gauss points of every element, row e * n² + qx + n qy."""
        xi, _ = gauss_legendre(n)
        ex, ey = np.meshgrid(np.arange(self.nx), np.arange(self.ny), indexing="xy")
        cx = self.lower[0] + (ex.ravel() + 0.5) * self.h[0]
        cy = self.lower[1] + (ey.ravel() + 0.5) * self.h[1]
        qx, qy = np.meshgrid(xi, xi, indexing="xy")
        px = cx[:, None] + 0.5 * self.h[0] * qx.ravel()[None, :]
        py = cy[:, None] + 0.5 * self.h[1] * qy.ravel()[None, :]
        return np.stack([px.ravel(), py.ravel()], axis=1)

    def quadrature_weights(self, n: int) -> np.ndarray:
        """(n²,) Gauss weights × Jacobian of one element (uniform spans) [m²]."""
        _, w = gauss_legendre(n)
        return (np.outer(w, w).ravel() * 0.25 * self.h[0] * self.h[1])

    def tables(self, n: int):
        """Basis tables at n×n Gauss points: (elem_tab, tab_N, tab_dN, tab_w, tab_G)."""
        xi, _ = gauss_legendre(n)
        nel = self.nx * self.ny
        nq = n * n
        if self.rational:
            elem_tab = np.arange(nel, dtype=np.int64)
            reps = np.arange(nel)
        else:
            cx, ncx = self._span_classes(self.knots_x, self.nx, xi)
            cy, ncy = self._span_classes(self.knots_y, self.ny, xi)
            ex, ey = np.meshgrid(np.arange(self.nx), np.arange(self.ny), indexing="xy")
            pair = cx[ex.ravel()] + ncx * cy[ey.ravel()]
            _, first, elem_tab = np.unique(pair, return_index=True, return_inverse=True)
            elem_tab = elem_tab.astype(np.int64).ravel()
            reps = first
        qp = self.quadrature_points(n).reshape(nel, nq, 2)[reps].reshape(-1, 2)
        # nudge points onto their own element (Gauss points are interior: no ambiguity)
        idx, val, grad, _ = self.basis_at(qp, gradients=True)
        nt = len(reps)
        ctrl = self.element_ctrl()[reps]
        tab_N = np.empty((nt, nq, self.n_local))
        tab_dN = np.empty((nt, nq, self.n_local, 2))
        idx = idx.reshape(nt, nq, -1)
        val = val.reshape(nt, nq, -1)
        grad = grad.reshape(nt, nq, -1, 2)
        for t in range(nt):
            if not np.array_equal(idx[t], np.broadcast_to(ctrl[t], idx[t].shape)):
                raise RuntimeError("basis table: local numbering mismatch")  # pragma: no cover
            tab_N[t] = val[t]
            tab_dN[t] = grad[t]
        tab_w = np.broadcast_to(self.quadrature_weights(n), (nt, nq)).copy()
        tab_G = np.broadcast_to(4.0 / self.h ** 2, (nt, 2)).copy()
        return elem_tab, tab_N, tab_dN, tab_w, tab_G


def l2_project(space: SplineSpace, func, n_quad: int | None = None) -> np.ndarray:
    """Consistent L² projection of a scalar function f(x (m, 2)) -> (m,) onto the space.

    Solves M c = b with M_AB = ∫N_A N_B, b_A = ∫N_A f (sparse, scipy). Used to verify the
    approximation order of the space (rate p + 1 in L²); the solver's initial state uses the
    positivity-preserving *lumped* projection of :mod:`.initial` instead.
    """
    import scipy.sparse as sps
    import scipy.sparse.linalg as spla

    n = n_quad or space.p + 2
    pts = space.quadrature_points(n)
    w = np.tile(space.quadrature_weights(n), space.nx * space.ny)
    idx, val, _, _ = space.basis_at(pts)
    wn = w[:, None] * val
    rows = np.repeat(idx, idx.shape[1], axis=1).ravel()
    cols = np.tile(idx, (1, idx.shape[1])).ravel()
    vals = (wn[:, :, None] * val[:, None, :]).ravel()
    mass = sps.csr_matrix((vals, (rows, cols)), shape=(space.n_ctrl, space.n_ctrl))
    rhs = np.bincount(idx.ravel(), weights=(wn * func(pts)[:, None]).ravel(),
                      minlength=space.n_ctrl)
    return spla.spsolve(mass.tocsc(), rhs)


def l2_error(space: SplineSpace, coeffs: np.ndarray, func, n_quad: int | None = None) -> float:
    """‖Σ_A c_A N_A − f‖_L² by Gauss quadrature with ``n_quad`` (default p + 3) points."""
    n = n_quad or space.p + 3
    pts = space.quadrature_points(n)
    w = np.tile(space.quadrature_weights(n), space.nx * space.ny)
    idx, val, _, _ = space.basis_at(pts)
    approx = np.sum(val * coeffs[idx], axis=1)
    return float(np.sqrt(np.sum(w * (approx - func(pts)) ** 2)))
