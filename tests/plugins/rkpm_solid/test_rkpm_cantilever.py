"""Cantilever under a parabolic end shear against the exact 2D elasticity solution
(Timoshenko & Goodier; plane strain through E' = E/(1 − ν²), ν' = ν/(1 − ν)), and its
convergence rate (linear basis: O(h²) in displacement, at least O(h) in energy)."""

import numpy as np
import pytest
import scipy.sparse
import sympy

from blastfsi.plugins.materials.config import ElasticConfig
from blastfsi.plugins.materials.model import HypoelasticMaterial
from blastfsi.plugins.rkpm_solid.statics import solve_linear_static

# the classical meshfree benchmark (e.g. G.R. Liu, Meshfree Methods, §6): L = 48, D = 12,
# P = 1000, E = 3e7, ν = 0.3 (consistent units); here plane strain
E, NU, P, LB, D = 3e7, 0.3, 1000.0, 48.0, 12.0
I_SEC = D**3 / 12


def _exact_symbolic():
    x, y = sympy.symbols("x y")
    ep, nup = E / (1 - NU**2), NU / (1 - NU)
    ux = -P * y / (6 * ep * I_SEC) * ((6 * LB - 3 * x) * x + (2 + nup) * (y**2 - D**2 / 4))
    uy = P / (6 * ep * I_SEC) * (3 * nup * y**2 * (LB - x) + (4 + 5 * nup) * D**2 * x / 4
                                 + (3 * LB - x) * x**2)
    return x, y, ux, uy


X_, Y_, UX, UY = _exact_symbolic()
EXACT_U = sympy.lambdify((X_, Y_), [UX, UY], "numpy")


def exact_u(p):
    ux, uy = EXACT_U(p[:, 0], p[:, 1])
    return np.column_stack([np.broadcast_to(ux, p[:, 0].shape), np.broadcast_to(uy, p[:, 0].shape)])


def test_exact_solution_is_an_elasticity_solution():
    """Independent check of the formulas: plane-strain Hooke of the exact displacement gives
    σxx = −P(L − x)y/I, σyy = 0, σxy = P(D²/4 − y²)/(2I) (equilibrium, free top/bottom,
    parabolic end shear of resultant P)."""
    lam = E * NU / ((1 + NU) * (1 - 2 * NU))
    mu = E / (2 * (1 + NU))
    exx, eyy = sympy.diff(UX, X_), sympy.diff(UY, Y_)
    gxy = sympy.diff(UX, Y_) + sympy.diff(UY, X_)
    sxx = (lam + 2 * mu) * exx + lam * eyy
    syy = lam * exx + (lam + 2 * mu) * eyy
    sxy = mu * gxy
    for got, want in ((sxx, -P * (LB - X_) * Y_ / I_SEC), (syy, 0),
                      (sxy, P / (2 * I_SEC) * (D**2 / 4 - Y_**2))):
        diff = sympy.lambdify((X_, Y_), sympy.expand(got - want))
        pts = np.array([[0.0, -6.0], [13.0, 2.5], [48.0, 6.0], [30.0, -1.0]])
        assert np.max(np.abs([diff(px, py) for px, py in pts])) < 1e-9 * P / D
    resultant = sympy.integrate(P / (2 * I_SEC) * (D**2 / 4 - Y_**2), (Y_, -D / 2, D / 2))
    assert float(resultant) == pytest.approx(P, rel=1e-12)


def cantilever_errors(make_solid, n, integration):
    """(relative L2 displacement error at the nodes, relative energy-norm error, tip error)."""
    mat = HypoelasticMaterial(ElasticConfig(1.0, E, NU))
    s = make_solid(lower=(0.0, -D / 2), upper=(LB, D / 2), h=D / n, material=mat,
                   integration=integration)

    def traction(p, nrm):
        out = np.zeros_like(p)
        right = nrm[:, 0] > 0.5
        out[right, 1] = P / (2 * I_SEC) * (D**2 / 4 - p[right, 1] ** 2)
        return out

    ys = np.unique(np.round(s.node_cells.centroids()[:, 1], 12))
    clamp = np.column_stack([np.zeros_like(ys), ys])  # x = 0 at each node row
    d = solve_linear_static(s, traction, clamp, exact_u(clamp))
    X = s.reference_positions
    u, ue = s.interpolate(d), exact_u(X)
    e_l2 = np.sqrt(np.sum(s.volumes[:, None] * (u - ue) ** 2) / np.sum(s.volumes[:, None] * ue**2))
    # energy norm on the smoothing cells: ε_h = B d against the exact strain at the centroids
    rows = np.repeat(np.arange(s.n_cells), np.diff(s._g_off))
    bx = scipy.sparse.csr_matrix((s._grad[:, 0], (rows, s._g_nbr)), shape=(s.n_cells, s.n))
    by = scipy.sparse.csr_matrix((s._grad[:, 1], (rows, s._g_nbr)), shape=(s.n_cells, s.n))
    eh = np.column_stack([bx @ d[:, 0], by @ d[:, 1], by @ d[:, 0] + bx @ d[:, 1]])
    c = s.cells.centroids()
    strain = sympy.lambdify((X_, Y_), [sympy.diff(UX, X_), sympy.diff(UY, Y_),
                                       sympy.diff(UX, Y_) + sympy.diff(UY, X_)])
    ee = np.column_stack([np.broadcast_to(v, c[:, 0].shape) for v in strain(c[:, 0], c[:, 1])])
    lam, mu = mat.lam, mat.mu
    C = np.array([[lam + 2 * mu, lam, 0], [lam, lam + 2 * mu, 0], [0, 0, mu]])

    def energy(e):
        return np.sum(s.area * np.einsum("ci,ij,cj->c", e, C, e))

    e_en = np.sqrt(energy(eh - ee) / energy(ee))
    tip = s.shape_matrix(np.array([[LB, 0.0]])) @ d
    tip_exact = exact_u(np.array([[LB, 0.0]]))[0, 1]
    return e_l2, e_en, abs(tip[0, 1] - tip_exact) / abs(tip_exact)


@pytest.mark.parametrize("integration", ["scni", "scni_subcells"])
def test_cantilever_converges(make_solid, integration):
    errs = [cantilever_errors(make_solid, n, integration) for n in (4, 8)]
    (l2a, ena, tipa), (l2b, enb, tipb) = errs
    rate_l2, rate_en = np.log2(l2a / l2b), np.log2(ena / enb)
    # expected: O(h²) displacement, O(h) energy for the linear basis (measured 2.0/1.95 scni,
    # 1.63/1.76 sub-cells from 4 to 8 rows; 1.99/1.67 and 1.90/1.49 from 8 to 16)
    assert rate_l2 > 1.5, (rate_l2, errs)
    assert rate_en > 0.9, (rate_en, errs)
    assert l2b < 2e-2 and tipb < 2e-2, errs  # measured 1.6e-2 / 3.9e-3 at 8 rows
