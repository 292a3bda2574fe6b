"""numba kernels of the IGA compressible-flow solver: pure functions over flat arrays and scalars.

Every kernel here has a plain-numpy twin of the same name in :mod:`.reference` and a test that
they agree (``tests/plugins/iga_fluid/test_twins.py``).

Data layout (written down once, used everywhere):

* Control points are numbered ``A = ix + nbx * iy`` (x fastest); ``nbx = nx + p`` in x.
* Element ``e = ex + nx * ey``; its local basis functions ``a = ax + (p + 1) * ay`` are the
  control points ``(ex + ax) + nbx * (ey + ay)`` (open knot vectors: element ``ex`` is the knot
  span ``ex + p``).
* State ``Y`` (n_ctrl, 4) = (p [Pa], u1, u2 [m/s], T [K]).
* Thermodynamic table per point (n, 7): columns ``RHO, E_INT, RHO_P, RHO_T, RHOE_P, RHOE_T, C``
  (:mod:`.gas` names them, beside the interface that fills them)
  (density ρ, specific internal energy e, ∂ρ/∂p, ∂ρ/∂T, ∂(ρe)/∂p, ∂(ρe)/∂T, sound speed),
  filled by the gas model (``gas.GasModel.thermo_into``). The internal-energy density's
  derivatives are given directly because they do not cancel (ideal gas: ρe = p/(γ − 1)).
* Basis tables per *table id* ``t`` (elements with identical basis share one id):
  ``tab_N (nt, nq, nloc)`` values, ``tab_dN (nt, nq, nloc, 2)`` physical gradients [1/m],
  ``tab_w (nt, nq)`` quadrature weight × Jacobian [m²], ``tab_G (nt, 2)`` diagonal of the
  parent-element metric G = (∂ξ/∂x)ᵀ(∂ξ/∂x) with ξ ∈ [−1, 1]² [1/m²].
"""

from __future__ import annotations

import math
import os
from collections import namedtuple

import numpy as np
from numba import njit, prange

# The residual kernel is parallel (numba's OpenMP layer by default). OpenMP threads that spin
# between parallel regions made a pass 12–20× slower on a loaded 2-core machine (measured,
# docs/benchmarks/fluid.md); sleeping threads cost nothing measurable. The user's own setting
# wins; it must be set before numba starts its threads (first parallel call), i.e. here.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

# the thermodynamic table's columns are the gas interface's (core/interfaces.py, beside GasModel)
from blastfsi.core.interfaces import (  # noqa: F401
    C_SOUND,
    E_INT,
    N_THERMO,
    RHO,
    RHO_P,
    RHO_T,
    RHOE_P,
    RHOE_T,
)

from .tau_kernels import a0_solve, euler_tau_apply

# option codes passed to the residual kernel
TAU_NONE, TAU_DIRECT, TAU_SCALAR = 0, 1, 2
DC_NONE, DC_YZB, DC_RESIDUAL = 0, 1, 2
CAP_NONE, CAP_KCAP, CAP_EXPLICIT = 0, 1, 2

# the residual's stripes of one colour go in this many chunks, each with its own scratch, which
# prange shares out over the threads (a constant: numba cannot cache a kernel that asks for the
# thread count; 8 covers the 2-core CI machines and small workstations)
RESIDUAL_CHUNKS = 8

#: the per-point kernels beside the residual (interpolation to the quadrature points, the gas
#: table, the conservative rate) run as a prange from this many points (the medium chamber has
#: 14 400; each point writes only its own row, so the bits do not depend on the thread count),
#: serially below it, where waking the threads costs more than it saves
POINTWISE_PARALLEL_MIN = 4096


# ----------------------------------------------------------------------------------------------
# B-spline basis
# ----------------------------------------------------------------------------------------------

@njit(cache=True, nogil=True)
def find_span(knots, p, n_basis, x):
    """Knot span index s with knots[s] <= x < knots[s+1], p <= s <= n_basis - 1 (binary search).

    x at (or beyond) the last knot returns the last non-empty span ``n_basis - 1``.
    """
    if x >= knots[n_basis]:
        return n_basis - 1
    if x <= knots[p]:
        return p
    lo = p
    hi = n_basis
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if x < knots[mid]:
            hi = mid
        else:
            lo = mid
    return lo


@njit(cache=True, nogil=True)
def basis_d1_into(knots, p, span, x, out_n, out_dn, work):
    """Values and first derivatives of the p + 1 B-splines non-zero on ``span`` at ``x``.

    ``out_n[a]``, ``out_dn[a]`` belong to basis function ``span - p + a``. ``work`` is a scratch
    array of shape (p + 1, p + 3): rows hold the non-zero values of degree 0..p (triangular Cox–de
    Boor recursion); columns p+1 and p+2 hold the "left" and "right" knot distances.
    """
    # left[j] = x - knots[span + 1 - j], right[j] = knots[span + j] - x, j = 1..p
    for j in range(1, p + 1):
        work[j, p + 1] = x - knots[span + 1 - j]
        work[j, p + 2] = knots[span + j] - x
    work[0, 0] = 1.0
    for k in range(1, p + 1):
        saved = 0.0
        for r in range(k):
            temp = work[k - 1, r] / (work[r + 1, p + 2] + work[k - r, p + 1])
            work[k, r] = saved + work[r + 1, p + 2] * temp
            saved = work[k - r, p + 1] * temp
        work[k, k] = saved
    for a in range(p + 1):
        out_n[a] = work[p, a]
        i = span - p + a
        d = 0.0
        if a >= 1:
            d += work[p - 1, a - 1] / (knots[i + p] - knots[i])
        if a <= p - 1:
            d -= work[p - 1, a] / (knots[i + p + 1] - knots[i + 1])
        out_dn[a] = p * d


@njit(cache=True, nogil=True)
def basis_2d_at_points_into(knots_x, knots_y, p, nbx, nby, weights, rational, points,
                            want_grad, out_idx, out_val, out_grad, out_inside):
    """Tensor-product (optionally rational) basis at points (m, 2) [m], local order a = ax+(p+1)ay.

    Fills ``out_idx`` (m, nloc) control-point indices, ``out_val`` (m, nloc), ``out_grad``
    (m, nloc, 2) [1/m] when ``want_grad`` and ``out_inside`` (m,). Points outside the closed
    rectangle of the knot vectors get zero rows and ``inside = False``. Knot coordinates are
    physical coordinates (the geometry map is the identity on the rectangle).
    """
    m = points.shape[0]
    n1 = p + 1
    work = np.empty((p + 1, p + 3))
    nx_ = np.empty(n1)
    dnx = np.empty(n1)
    ny_ = np.empty(n1)
    dny = np.empty(n1)
    x0 = knots_x[0]
    x1 = knots_x[knots_x.shape[0] - 1]
    y0 = knots_y[0]
    y1 = knots_y[knots_y.shape[0] - 1]
    for k in range(m):
        x = points[k, 0]
        y = points[k, 1]
        if not (x >= x0 and x <= x1 and y >= y0 and y <= y1):
            out_inside[k] = False
            for a in range(n1 * n1):
                out_idx[k, a] = 0
                out_val[k, a] = 0.0
                if want_grad:
                    out_grad[k, a, 0] = 0.0
                    out_grad[k, a, 1] = 0.0
            continue
        out_inside[k] = True
        sx = find_span(knots_x, p, nbx, x)
        sy = find_span(knots_y, p, nby, y)
        basis_d1_into(knots_x, p, sx, x, nx_, dnx, work)
        basis_d1_into(knots_y, p, sy, y, ny_, dny, work)
        wsum = 0.0
        wdx = 0.0
        wdy = 0.0
        for ay in range(n1):
            for ax in range(n1):
                a = ax + n1 * ay
                c = (sx - p + ax) + nbx * (sy - p + ay)
                out_idx[k, a] = c
                w = weights[c] if rational else 1.0
                v = nx_[ax] * ny_[ay] * w
                out_val[k, a] = v
                wsum += v
                if want_grad:
                    gx = dnx[ax] * ny_[ay] * w
                    gy = nx_[ax] * dny[ay] * w
                    out_grad[k, a, 0] = gx
                    out_grad[k, a, 1] = gy
                    wdx += gx
                    wdy += gy
        if rational:
            inv = 1.0 / wsum
            for a in range(n1 * n1):
                r = out_val[k, a] * inv
                out_val[k, a] = r
                if want_grad:
                    out_grad[k, a, 0] = (out_grad[k, a, 0] - r * wdx) * inv
                    out_grad[k, a, 1] = (out_grad[k, a, 1] - r * wdy) * inv


@njit(cache=True, nogil=True)
def interpolate_points_into(field, idx, val, out):
    """Field (n_ctrl, k) at points: out[m, :] = Σ_a val[m, a] field[idx[m, a], :]."""
    m, nloc = idx.shape
    k = field.shape[1]
    for i in range(m):
        for j in range(k):
            s = 0.0
            for a in range(nloc):
                s += val[i, a] * field[idx[i, a], j]
            out[i, j] = s


@njit(cache=True, nogil=True, parallel=True)
def interpolate_qp_into(field, elem_ctrl, elem_tab, tab_N, out):
    """Field (n_ctrl, k) at every quadrature point: out (nel * nq, k), row e * nq + q.
    Each element writes its own rows: a prange from ``POINTWISE_PARALLEL_MIN`` points."""
    nel = elem_ctrl.shape[0]
    if nel * tab_N.shape[1] < POINTWISE_PARALLEL_MIN:
        for e in range(nel):
            _interpolate_element_into(e, field, elem_ctrl, elem_tab, tab_N, out)
    else:
        for e in prange(nel):
            _interpolate_element_into(e, field, elem_ctrl, elem_tab, tab_N, out)


@njit(cache=True, nogil=True, inline="always")
def _interpolate_element_into(e, field, elem_ctrl, elem_tab, tab_N, out):
    nloc = elem_ctrl.shape[1]
    nq = tab_N.shape[1]
    k = field.shape[1]
    t = elem_tab[e]
    for q in range(nq):
        row = e * nq + q
        for j in range(k):
            out[row, j] = 0.0
        for a in range(nloc):
            nv = tab_N[t, q, a]
            c = elem_ctrl[e, a]
            for j in range(k):
                out[row, j] += nv * field[c, j]


# ----------------------------------------------------------------------------------------------
# gas
# ----------------------------------------------------------------------------------------------

@njit(cache=True, nogil=True, parallel=True)
def ideal_gas_thermo_into(p, T, gas_r, cv, gamma, out):
    """Ideal-gas thermodynamic table (n, 7) from pressure p (n,) [Pa] and temperature T (n,) [K]
    (per point: a prange from ``POINTWISE_PARALLEL_MIN`` points)."""
    n = p.shape[0]
    if n < POINTWISE_PARALLEL_MIN:
        for i in range(n):
            _ideal_gas_row_into(i, p, T, gas_r, cv, gamma, out)
    else:
        for i in prange(n):
            _ideal_gas_row_into(i, p, T, gas_r, cv, gamma, out)


@njit(cache=True, nogil=True, inline="always")
def _ideal_gas_row_into(i, p, T, gas_r, cv, gamma, out):
    rho = p[i] / (gas_r * T[i])
    out[i, RHO] = rho
    out[i, E_INT] = cv * T[i]
    out[i, RHO_P] = 1.0 / (gas_r * T[i])
    out[i, RHO_T] = -rho / T[i]
    out[i, RHOE_P] = cv / gas_r          # ρe = p c_v / R = p / (γ − 1)
    out[i, RHOE_T] = 0.0
    out[i, C_SOUND] = math.sqrt(gamma * gas_r * T[i]) if T[i] > 0.0 else 0.0


# ----------------------------------------------------------------------------------------------
# small dense linear algebra (4×4, on preallocated scratch)
# ----------------------------------------------------------------------------------------------

@njit(cache=True, nogil=True)
def euler_matrices_into(y, th, a0, a1, a2):
    """A0 = ∂U/∂Y and A_i = ∂F_i/∂Y (4×4) at one point, for any gas given by its table row ``th``.

    U = (ρ, ρu1, ρu2, ρE), ρE = ρe + ρk with k = |u|²/2, F_i = u_i U + p (0, δ_i1, δ_i2, u_i).
    With ∂ρ/∂Y = (ρ_p, 0, 0, ρ_T), ∂(ρE)/∂Y = ((ρe)_p + kρ_p, ρu1, ρu2, (ρe)_T + kρ_T); for an
    ideal gas these are the matrices of formulation-notes §a.2.
    """
    p = y[0]
    u1 = y[1]
    u2 = y[2]
    rho = th[RHO]
    rp = th[RHO_P]
    rt = th[RHO_T]
    etot = th[E_INT] + 0.5 * (u1 * u1 + u2 * u2)
    # A0
    a0[0, 0] = rp
    a0[0, 1] = 0.0
    a0[0, 2] = 0.0
    a0[0, 3] = rt
    a0[1, 0] = rp * u1
    a0[1, 1] = rho
    a0[1, 2] = 0.0
    a0[1, 3] = rt * u1
    a0[2, 0] = rp * u2
    a0[2, 1] = 0.0
    a0[2, 2] = rho
    a0[2, 3] = rt * u2
    kin = 0.5 * (u1 * u1 + u2 * u2)
    a0[3, 0] = th[RHOE_P] + kin * rp
    a0[3, 1] = rho * u1
    a0[3, 2] = rho * u2
    a0[3, 3] = th[RHOE_T] + kin * rt
    # A_i = u_i A0 + U ⊗ e_{1+i} + (0, δ_i1, δ_i2, u_i) ⊗ e_0 + p e_3 ⊗ e_{1+i}
    u_cons0 = rho
    u_cons1 = rho * u1
    u_cons2 = rho * u2
    u_cons3 = rho * etot
    for r in range(4):
        for c in range(4):
            a1[r, c] = u1 * a0[r, c]
            a2[r, c] = u2 * a0[r, c]
    a1[0, 1] += u_cons0
    a1[1, 1] += u_cons1
    a1[2, 1] += u_cons2
    a1[3, 1] += u_cons3 + p
    a1[1, 0] += 1.0
    a1[3, 0] += u1
    a2[0, 2] += u_cons0
    a2[1, 2] += u_cons1
    a2[2, 2] += u_cons2
    a2[3, 2] += u_cons3 + p
    a2[2, 0] += 1.0
    a2[3, 0] += u2


@njit(cache=True, nogil=True)
def inv4_into(a, out, work):
    """Inverse of a 4×4 matrix by Gauss–Jordan elimination with partial pivoting.

    ``work`` is (4, 8) scratch. Returns False if a pivot is exactly zero (singular).
    """
    for r in range(4):
        for c in range(4):
            work[r, c] = a[r, c]
            work[r, 4 + c] = 1.0 if r == c else 0.0
    for col in range(4):
        piv = col
        best = abs(work[col, col])
        for r in range(col + 1, 4):
            v = abs(work[r, col])
            if v > best:
                best = v
                piv = r
        if best == 0.0:
            return False
        if piv != col:
            for c in range(8):
                tmp = work[col, c]
                work[col, c] = work[piv, c]
                work[piv, c] = tmp
        inv = 1.0 / work[col, col]
        for c in range(8):
            work[col, c] *= inv
        for r in range(4):
            if r != col:
                f = work[r, col]
                if f != 0.0:
                    for c in range(8):
                        work[r, c] -= f * work[col, c]
    for r in range(4):
        for c in range(4):
            out[r, c] = work[r, 4 + c]
    return True


@njit(cache=True, nogil=True)
def matmul4_into(a, b, out):
    """out = a @ b for 4×4 matrices (out must not alias a or b)."""
    for r in range(4):
        for c in range(4):
            s = 0.0
            for k in range(4):
                s += a[r, k] * b[k, c]
            out[r, c] = s


@njit(cache=True, nogil=True)
def inv_sqrt_db_into(m, iters, out, yk, zk, yinv, zinv, work):
    """M^(−1/2) of a 4×4 matrix with real positive eigenvalues by Denman–Beavers iteration.

    Product form (one inverse per iteration), scaled by σ = tr(M)/4: P₀ = M/σ, Z₀ = I;
    Z ← ½ Z (I + P⁻¹), P ← ½ (I + (P + P⁻¹)/2); P → I and Z → (M/σ)^(−1/2), so
    M^(−1/2) = Z/√σ. This is the coupled iteration Y ← ½(Y + Z⁻¹), Z ← ½(Z + Y⁻¹) of
    formulation-notes §a.4 with P = Y Z. Stops after ``iters`` iterations or when P is within
    1e-13 of I. ``yk, zk, yinv, zinv`` (4, 4) and ``work`` (4, 8) are scratch.
    """
    sigma = 0.25 * (m[0, 0] + m[1, 1] + m[2, 2] + m[3, 3])
    pk = yk
    for r in range(4):
        for c in range(4):
            pk[r, c] = m[r, c] / sigma
            zk[r, c] = 1.0 if r == c else 0.0
    for _ in range(iters):
        inv4_into(pk, yinv, work)
        # Z ← ½ Z (I + P⁻¹)
        for r in range(4):
            for c in range(4):
                s = zk[r, c]
                for k in range(4):
                    s += zk[r, k] * yinv[k, c]
                zinv[r, c] = 0.5 * s
        dev = 0.0
        for r in range(4):
            for c in range(4):
                zk[r, c] = zinv[r, c]
                pnew = 0.25 * (pk[r, c] + yinv[r, c])
                if r == c:
                    pnew += 0.5
                pk[r, c] = pnew
                dev = max(dev, abs(pnew - (1.0 if r == c else 0.0)))
        if dev <= 1e-13:
            break
    s = 1.0 / math.sqrt(sigma)
    for r in range(4):
        for c in range(4):
            out[r, c] = zk[r, c] * s


@njit(cache=True, nogil=True)
def viscous_matrices_into(u1, u2, mu, kappa, kmat):
    """K_ij (2, 2, 4, 4) with K_ij Y_,j = F_i^diff (formulation-notes §a.2; λ = −2μ/3)."""
    lam = -2.0 * mu / 3.0
    chi = lam + 2.0 * mu
    for i in range(2):
        for j in range(2):
            for r in range(4):
                for c in range(4):
                    kmat[i, j, r, c] = 0.0
    # K11
    kmat[0, 0, 1, 1] = chi
    kmat[0, 0, 2, 2] = mu
    kmat[0, 0, 3, 1] = chi * u1
    kmat[0, 0, 3, 2] = mu * u2
    kmat[0, 0, 3, 3] = kappa
    # K12
    kmat[0, 1, 1, 2] = lam
    kmat[0, 1, 2, 1] = mu
    kmat[0, 1, 3, 1] = mu * u2
    kmat[0, 1, 3, 2] = lam * u1
    # K21
    kmat[1, 0, 1, 2] = mu
    kmat[1, 0, 2, 1] = lam
    kmat[1, 0, 3, 1] = lam * u2
    kmat[1, 0, 3, 2] = mu * u1
    # K22
    kmat[1, 1, 1, 1] = mu
    kmat[1, 1, 2, 2] = chi
    kmat[1, 1, 3, 1] = mu * u1
    kmat[1, 1, 3, 2] = chi * u2
    kmat[1, 1, 3, 3] = kappa


@njit(cache=True, nogil=True)
def viscous_flux_into(gy, u1, u2, mu, kappa, fd):
    """F_i^diff (2, 4) from ∇Y (4, 2) at velocity (u1, u2): Stokes stress (λ = −2μ/3), its work,
    heat conduction κ∇T; equal to Σ_j K_ij Y_,j of :func:`viscous_matrices_into`."""
    lam = -2.0 * mu / 3.0
    div = gy[1, 0] + gy[2, 1]
    t11 = 2.0 * mu * gy[1, 0] + lam * div
    t22 = 2.0 * mu * gy[2, 1] + lam * div
    t12 = mu * (gy[1, 1] + gy[2, 0])
    fd[0, 0] = 0.0
    fd[0, 1] = t11
    fd[0, 2] = t12
    fd[0, 3] = t11 * u1 + t12 * u2 + kappa * gy[3, 0]
    fd[1, 0] = 0.0
    fd[1, 1] = t12
    fd[1, 2] = t22
    fd[1, 3] = t12 * u1 + t22 * u2 + kappa * gy[3, 1]


# ----------------------------------------------------------------------------------------------
# the residual (hot loop)
# ----------------------------------------------------------------------------------------------

#: The basis tables of the residual kernel (module docstring: data layout).
SplineTables = namedtuple("SplineTables", ("elem_ctrl", "elem_tab", "tab_N", "tab_dN", "tab_w",
                                           "tab_G"))

#: The residual's scalar options. ``tau_kind`` TAU_*; ``tau_iters`` Denman–Beavers iterations
#: (viscous direct τ); ``dc_kind`` DC_*; ``yzb_scale`` multiplies the YZβ viscosity; ``c_dc`` is
#: C_DC of the residual-based DC; ``cap_kind`` CAP_* with ``cap_factor``; ``use_inertia``: the
#: inertia is the conservative rate U̇ given per quadrature point instead of A0 Ẏ.
ResidualOptions = namedtuple("ResidualOptions", ("mu", "kappa", "dt", "tau_kind", "tau_iters",
                                                 "dc_kind", "yzb_scale", "c_dc", "cap_kind",
                                                 "cap_factor", "use_inertia"))


def residual_options(mu=0.0, kappa=0.0, dt=1.0, tau_kind=TAU_DIRECT, tau_iters=10,
                     dc_kind=DC_YZB, yzb_scale=1.0, c_dc=2.5, cap_kind=CAP_NONE, cap_factor=1.0,
                     use_inertia=False) -> ResidualOptions:
    """A :data:`ResidualOptions` with the field types fixed (one compiled kernel for all)."""
    return ResidualOptions(float(mu), float(kappa), float(dt), int(tau_kind), int(tau_iters),
                           int(dc_kind), float(yzb_scale), float(c_dc), int(cap_kind),
                           float(cap_factor), bool(use_inertia))


#: Per-thread scratch of the residual kernel: the state at a quadrature point y (4,), gy (4, 2),
#: the strong residual ``res``, a0, a1, a2 (formed on the viscous direct τ's path only), the
#: viscous τ's vectors (v, tv (4,)), the SUPG vectors s1, s2 (4,), the point's gas row ``th``
#: (N_THERMO,), the residual SUPG sees ``rs`` (4,), the viscous τ's 4×4 matrices ``tau_mats``
#: (11, 4, 4), ``work`` (4, 8), ``kmat`` (2, 2, 4, 4), the DC's gu (4, 2), nu (4,), the viscous
#: flux fd (2, 4); the element's state ``yl`` and rate ``ydl`` (nloc, 4), gathered once per
#: element; and per quadrature point of the element what the loop over its basis functions sums
#: after the loop over its points: ``pq`` (nq, 12) the weighted Galerkin residual and the
#: weighted gradient terms in x and y, ``mq`` (nq, 12) the weighted lumped mass. The kernel
#: unpacks it once per chunk: helpers at each quadrature point that took these arrays as
#: arguments made the residual 1.4–1.7× slower (numba passes each array as a 7–9-word struct;
#: measured in docs/benchmarks/fluid.md), so the per-point physics stays in the loop.
_QpScratch = namedtuple("_QpScratch", ("y", "gy", "res", "a0", "a1", "a2", "v", "tv",
                                       "s1", "s2", "th", "rs", "tau_mats", "work",
                                       "kmat", "gu", "nu", "fd", "yl", "ydl", "pq", "mq"))


@njit(cache=True, nogil=True)
def _new_scratch(nloc, nq):
    return _QpScratch(np.empty(4), np.empty((4, 2)), np.empty(4), np.empty((4, 4)),
                      np.empty((4, 4)), np.empty((4, 4)), np.empty(4), np.empty(4),
                      np.empty(4), np.empty(4), np.empty(N_THERMO), np.empty(4),
                      np.empty((11, 4, 4)), np.empty((4, 8)), np.empty((2, 2, 4, 4)),
                      np.empty((4, 2)), np.empty(4), np.empty((2, 4)), np.empty((nloc, 4)),
                      np.empty((nloc, 4)),
                      np.empty((nq, 12)), np.empty((nq, 12)))


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def _dc_cap(u1, u2, csnd, g0, g1, opt):
    """Upper bound of the DC viscosity [m²/s] (CAP_*; notes §a.5 ii)."""
    if opt.cap_kind == CAP_KCAP:
        return opt.cap_factor * math.sqrt(u1 * u1 / g0 + u2 * u2 / g1
                                          + csnd * csnd * (1.0 / g0 + 1.0 / g1))
    if opt.cap_kind == CAP_EXPLICIT:
        return 4.0 * opt.cap_factor / (opt.dt * (g0 + g1))
    return math.inf


@njit(cache=True, nogil=True, parallel=True)
def fluid_residual_into(ystate, ydot, tables, thermo_q, yref, opt, inertia_q, dc_weight,
                        supg_weight, out_r, out_m, out_nu):
    """Galerkin + SUPG + DC residual (n_ctrl, 4) and the lumped ∫N_A A0 (n_ctrl, 4, 4).

    ``ystate`` is Y at α_f, ``ydot`` Ẏ at α_m (n_ctrl, 4); ``tables`` a :data:`SplineTables`;
    ``thermo_q`` the gas table at the quadrature points (nel*nq, 7) of ``ystate``. ``yref`` (4,)
    = (ρ, ρc, ρc, ρE) of the reference state (YZβ scaling). ``opt`` a :data:`ResidualOptions`:
    τ none, direct matrix τ (closed form, :mod:`.tau_kernels`; Denman–Beavers with
    ``tau_iters`` when viscous) or scalar; DC none, YZβ (β = 1, 2 average, × ``yzb_scale``) or
    residual-based with ``c_dc``; cap none, ν ≤ ``cap_factor`` k_cap with k_cap = sqrt(uᵀG⁻¹u
    + c² tr G⁻¹) (formulation-notes §a.5 ii), or the explicit-diffusion bound ν ≤
    ``cap_factor`` / (Δt (1/h_x² + 1/h_y²)) = 4 ``cap_factor`` / (Δt tr G).
    ``dc_weight`` (nel*nq, 4) multiplies the DC viscosity per quadrature point and conservation
    row (1: as computed; the couplings' ``capturing_in_bodies``). ``supg_weight`` (nel*nq, 4)
    multiplies each row of the strong residual SUPG sees, per quadrature point (1: as computed,
    bit for bit; all 0: no SUPG there; the couplings' ``supg_in_bodies``). ``out_nu``
    (nel*nq,) receives the DC viscosity [m²/s] (largest over equations).
    With ``opt.use_inertia`` the inertia A0 Ẏ is replaced by ``inertia_q`` (nel*nq, 4), the
    conservative rate U̇ at α_m (see :func:`conservative_rate_into`), in Galerkin, SUPG and DC.

    Parallel without races: elements go in stripes (element columns, or rows if there are
    more rows) and stripes p + 1 apart share no control point; one colour (stripe index mod
    p + 1) at a time, its stripes split over the threads. The order of the additions into
    each control point does not depend on the number of threads.

    Residual convention R = ∫N_A (A0 Ẏ + A_i Y_,i) + ∫N_A,i K_ij Y_,j + SUPG + DC (LHS Δ = −R).
    """
    elem_ctrl = tables.elem_ctrl
    nel, nloc = elem_ctrl.shape
    p1 = int(round(math.sqrt(nloc)))
    nx = elem_ctrl[0, p1] - elem_ctrl[0, 0] - p1 + 1           # nbx − p
    ny = nel // nx
    by_column = nx >= ny
    n_stripes = nx if by_column else ny
    out_r[:, :] = 0.0
    out_m[:, :, :] = 0.0
    n_chunks = min(RESIDUAL_CHUNKS, (n_stripes + p1 - 1) // p1)
    for colour in range(p1):
        for chunk in prange(n_chunks):
            _residual_stripes_into(colour, chunk, n_chunks, p1, nx, by_column, ystate, ydot,
                                   tables, thermo_q, yref, opt, inertia_q, dc_weight, supg_weight,
                                   out_r, out_m, out_nu)


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
def _residual_stripes_into(colour, chunk, n_chunks, p1, nx, by_column, ystate, ydot, tables,
                           thermo_q, yref, opt, inertia_q, dc_weight, supg_weight, out_r, out_m,
                           out_nu):
    """Add the elements of the stripes colour + p1 j, j in the chunk's block of the colour's
    stripes (serial). Blocks of consecutive j, their sizes within one of each other: numba's
    prange gives each thread consecutive chunks, so every thread gets an even share (dealt out
    round-robin, 40 stripes of p = 2 over 8 chunks gave one of 2 threads 24 stripes, a
    speed-up bound of 1.67). Stripes of one colour share no control point, so which chunk
    takes a stripe changes no addition order: the same bits on any thread count."""
    elem_ctrl, elem_tab, tab_N, tab_dN, tab_w, tab_G = tables
    nel, nloc = elem_ctrl.shape
    ny = nel // nx
    nq = tab_N.shape[1]
    (y, gy, res, a0, a1, a2, v, tv, s1, s2, th, rs, mats, work, kmat, gu, nu, fd, yl, ydl, pq,
     mq) = _new_scratch(nloc, nq)
    a0inv, au1, au2, mt, tmp, tau_u, ku, yk, zk, yinv, zinv = (
        mats[0], mats[1], mats[2], mats[3], mats[4], mats[5], mats[6], mats[7], mats[8], mats[9],
        mats[10])
    four_over_dt2 = 4.0 / (opt.dt * opt.dt)
    # the YZβ scaling's reciprocals, once per chunk (LLVM cannot hoist them: yref might alias
    # an output as far as it knows)
    sr0, sr1, sr2, sr3 = 1.0 / yref[0], 1.0 / yref[1], 1.0 / yref[2], 1.0 / yref[3]
    use_inertia = opt.use_inertia
    viscous = opt.mu != 0.0 or opt.kappa != 0.0
    n_stripes = nx if by_column else ny
    stripe_len = ny if by_column else nx
    n_colour = (n_stripes - colour + p1 - 1) // p1            # stripes of this colour
    for i_stripe in range(chunk * n_colour // n_chunks, (chunk + 1) * n_colour // n_chunks):
        stripe = colour + p1 * i_stripe
        for pos in range(stripe_len):
            e = stripe + nx * pos if by_column else pos + nx * stripe
            t = elem_tab[e]
            g0 = tab_G[t, 0]
            g1 = tab_G[t, 1]
            he = 2.0 / math.sqrt(max(g0, g1))     # the element size of the DC
            # the element's state, gathered once (not once per point)
            for a in range(nloc):
                c = elem_ctrl[e, a]
                for j in range(4):
                    yl[a, j] = ystate[c, j]
                    if not use_inertia:         # the conservative inertia needs no Ẏ
                        ydl[a, j] = ydot[c, j]
            for q in range(nq):
                # the state at the point, accumulated in registers (the small scratch arrays
                # may alias the inputs as far as LLVM knows, which stops it keeping sums there)
                y0 = y1 = y2 = y3 = 0.0
                d0 = d1 = d2 = d3 = 0.0
                x0 = x1 = x2 = x3 = 0.0
                z0 = z1 = z2 = z3 = 0.0
                for a in range(nloc):
                    nv = tab_N[t, q, a]
                    dx = tab_dN[t, q, a, 0]
                    dy = tab_dN[t, q, a, 1]
                    yc = yl[a, 0]
                    y0 += nv * yc
                    x0 += dx * yc
                    z0 += dy * yc
                    yc = yl[a, 1]
                    y1 += nv * yc
                    x1 += dx * yc
                    z1 += dy * yc
                    yc = yl[a, 2]
                    y2 += nv * yc
                    x2 += dx * yc
                    z2 += dy * yc
                    yc = yl[a, 3]
                    y3 += nv * yc
                    x3 += dx * yc
                    z3 += dy * yc
                    if not use_inertia:
                        d0 += nv * ydl[a, 0]
                        d1 += nv * ydl[a, 1]
                        d2 += nv * ydl[a, 2]
                        d3 += nv * ydl[a, 3]
                y[0], y[1], y[2], y[3] = y0, y1, y2, y3
                gy[0, 0], gy[1, 0], gy[2, 0], gy[3, 0] = x0, x1, x2, x3
                gy[0, 1], gy[1, 1], gy[2, 1], gy[3, 1] = z0, z1, z2, z3
                row = e * nq + q
                # the point's gas row read entry by entry, not taken as a view: a view per
                # point is an atomic reference-count increment and decrement on thermo_q, one
                # cache line that every thread writes
                rho = thermo_q[row, RHO]
                rp = thermo_q[row, RHO_P]
                rt = thermo_q[row, RHO_T]
                rhoe_p = thermo_q[row, RHOE_P]
                rhoe_t = thermo_q[row, RHOE_T]
                e_int = thermo_q[row, E_INT]
                csnd = thermo_q[row, C_SOUND]
                # A0 in scalars (its 12 entries that are not zero for every gas); A_i x =
                # u_i A0 x + x_{1+i} Ũ + x_0 (0, δ_i1, δ_i2, u_i), Ũ = U + p e_3
                # (euler_matrices_into), never formed
                u1 = y1
                u2 = y2
                kin = 0.5 * (u1 * u1 + u2 * u2)
                rep = rhoe_p + kin * rp
                ret = rhoe_t + kin * rt
                ut3 = rho * (e_int + kin) + y0
                # A0 (u1 ∇Y_x + u2 ∇Y_y (+ Ẏ)), then the A_i's other parts
                b0 = u1 * x0 + u2 * z0
                b1 = u1 * x1 + u2 * z1
                b2 = u1 * x2 + u2 * z2
                b3 = u1 * x3 + u2 * z3
                if not use_inertia:
                    b0 += d0
                    b1 += d1
                    b2 += d2
                    b3 += d3
                q0 = rp * b0 + rt * b3
                div = x1 + z2
                res[0] = q0 + div * rho
                res[1] = u1 * q0 + rho * b1 + div * rho * u1 + x0
                res[2] = u2 * q0 + rho * b2 + div * rho * u2 + z0
                res[3] = (rep * b0 + ret * b3 + rho * (u1 * b1 + u2 * b2) + div * ut3 + u1 * x0
                          + u2 * z0)
                if use_inertia:
                    for r in range(4):
                        res[r] += inertia_q[row, r]
                wq = tab_w[t, q]
                if viscous:
                    viscous_flux_into(gy, u1, u2, opt.mu, opt.kappa, fd)
                # SUPG: Σ_k N_A,k A_k τ_Y W Res, τ_Y = A0⁻¹ τ_U, W the point's row weights
                # (identity: Res itself)
                w0, w1, w2, w3 = (supg_weight[row, 0], supg_weight[row, 1],
                                  supg_weight[row, 2], supg_weight[row, 3])
                supg = opt.tau_kind != TAU_NONE and (w0 != 0.0 or w1 != 0.0 or w2 != 0.0
                                                     or w3 != 0.0)
                if supg and not (w0 == 1.0 and w1 == 1.0 and w2 == 1.0 and w3 == 1.0):
                    rs0, rs1, rs2, rs3 = w0 * res[0], w1 * res[1], w2 * res[2], w3 * res[3]
                else:
                    rs0, rs1, rs2, rs3 = res[0], res[1], res[2], res[3]
                v0 = v1 = v2 = v3 = 0.0
                if supg and opt.tau_kind == TAU_DIRECT and viscous:
                    rs[0], rs[1], rs[2], rs[3] = rs0, rs1, rs2, rs3
                    for j in range(N_THERMO):
                        th[j] = thermo_q[row, j]
                    euler_matrices_into(y, th, a0, a1, a2)
                    inv4_into(a0, a0inv, work)
                    matmul4_into(a1, a0inv, au1)
                    matmul4_into(a2, a0inv, au2)
                    matmul4_into(au1, au1, mt)
                    for r in range(4):
                        for k in range(4):
                            mt[r, k] *= g0
                    matmul4_into(au2, au2, tmp)
                    for r in range(4):
                        for k in range(4):
                            mt[r, k] += g1 * tmp[r, k]
                        mt[r, r] += four_over_dt2
                    viscous_matrices_into(u1, u2, opt.mu, opt.kappa, kmat)
                    for i in range(2):
                        gi = g0 if i == 0 else g1
                        for kk in range(2):
                            gk = g0 if kk == 0 else g1
                            matmul4_into(kmat[i, kk], a0inv, ku)
                            matmul4_into(ku, ku, tmp)
                            f = 3.0 * gi * gk
                            for r in range(4):
                                for k in range(4):
                                    mt[r, k] += f * tmp[r, k]
                    inv_sqrt_db_into(mt, opt.tau_iters, tau_u, yk, zk, yinv, zinv, work)
                    for r in range(4):
                        s = 0.0
                        for k in range(4):
                            s += tau_u[r, k] * rs[k]
                        tv[r] = s
                    for r in range(4):
                        s = 0.0
                        for k in range(4):
                            s += a0inv[r, k] * tv[k]
                        v[r] = s
                    v0, v1, v2, v3 = v[0], v[1], v[2], v[3]
                elif supg:
                    # Euler: τ_Y Res = M_Y^(−1/2) A0⁻¹ Res in closed form (.tau_kernels)
                    za0, za1, za2, za3 = a0_solve(u1, u2, rho, rp, rt, rhoe_p, rhoe_t,
                                                  rs0, rs1, rs2, rs3)
                    if opt.tau_kind == TAU_DIRECT:
                        v0, v1, v2, v3 = euler_tau_apply(y0, u1, u2, rho, e_int, rp, rt,
                                                         rhoe_p, rhoe_t, g0, g1,
                                                         four_over_dt2, za0, za1, za2, za3)
                    else:
                        ugu = g0 * u1 * u1 + g1 * u2 * u2
                        gmax = max(g0, g1)
                        sp = math.sqrt(ugu) + csnd * math.sqrt(gmax)
                        tau_s = 1.0 / math.sqrt(four_over_dt2 + sp * sp)
                        v0, v1, v2, v3 = tau_s * za0, tau_s * za1, tau_s * za2, tau_s * za3
                if supg:
                    q0 = rp * v0 + rt * v3
                    av1 = u1 * q0 + rho * v1
                    av2 = u2 * q0 + rho * v2
                    av3 = rep * v0 + ret * v3 + rho * (u1 * v1 + u2 * v2)
                    s1[0] = u1 * q0 + v1 * rho
                    s1[1] = u1 * av1 + v1 * rho * u1 + v0
                    s1[2] = u1 * av2 + v1 * rho * u2
                    s1[3] = u1 * av3 + v1 * ut3 + v0 * u1
                    s2[0] = u2 * q0 + v2 * rho
                    s2[1] = u2 * av1 + v2 * rho * u1
                    s2[2] = u2 * av2 + v2 * rho * u2 + v0
                    s2[3] = u2 * av3 + v2 * ut3 + v0 * u2
                # discontinuity capturing on ∇U = A0 ∇Y
                numax = 0.0
                if opt.dc_kind != DC_NONE:
                    for col in range(2):
                        g0_ = x0 if col == 0 else z0
                        g1_ = x1 if col == 0 else z1
                        g2_ = x2 if col == 0 else z2
                        g3_ = x3 if col == 0 else z3
                        q0 = rp * g0_ + rt * g3_
                        gu[0, col] = q0
                        gu[1, col] = u1 * q0 + rho * g1_
                        gu[2, col] = u2 * q0 + rho * g2_
                        gu[3, col] = rep * g0_ + ret * g3_ + rho * (u1 * g1_ + u2 * g2_)
                    kcap = _dc_cap(u1, u2, csnd, g0, g1, opt)
                    for r in range(4):
                        nu[r] = 0.0
                    if opt.dc_kind == DC_YZB:
                        grad_sq = 0.0
                        z_sq = 0.0
                        u_sq = 0.0
                        etot = e_int + kin
                        ucons0 = rho
                        ucons1 = rho * u1
                        ucons2 = rho * u2
                        ucons3 = rho * etot
                        for r in range(4):
                            sr = sr0 if r == 0 else (sr1 if r == 1 else (sr2 if r == 2 else sr3))
                            grad_sq += (gu[r, 0] * sr) ** 2 + (gu[r, 1] * sr) ** 2
                            z_sq += (res[r] * sr) ** 2
                        u_sq = ((ucons0 / yref[0]) ** 2 + (ucons1 / yref[1]) ** 2
                                + (ucons2 / yref[2]) ** 2 + (ucons3 / yref[3]) ** 2)
                        grho = math.sqrt(gu[0, 0] ** 2 + gu[0, 1] ** 2)
                        # ν = 0 where the density gradient is at round-off level (j undefined)
                        if grho * he > 1e-12 * yref[0] and grad_sq > 0.0:
                            jx = gu[0, 0] / grho
                            jy = gu[0, 1] / grho
                            hs = 0.0
                            for a in range(nloc):
                                hs += abs(jx * tab_dN[t, q, a, 0] + jy * tab_dN[t, q, a, 1])
                            hshoc = 2.0 / hs
                            zn = math.sqrt(z_sq)
                            nu1 = zn / math.sqrt(grad_sq) * (0.5 * hshoc)
                            nu2 = zn / math.sqrt(u_sq) * (0.5 * hshoc) ** 2
                            nuv = opt.yzb_scale * 0.5 * (nu1 + nu2)
                            if nuv > kcap:
                                nuv = kcap
                            for r in range(4):
                                nu[r] = nuv
                    else:
                        # per equation group: continuity (0), momentum (1, 2), energy (3)
                        for grp in range(3):
                            r0 = 0 if grp == 0 else (1 if grp == 1 else 3)
                            r1 = 0 if grp == 0 else (2 if grp == 1 else 3)
                            rn = 0.0
                            gn = 0.0
                            for r in range(r0, r1 + 1):
                                rn += res[r] * res[r]
                                gn += g0 * gu[r, 0] * gu[r, 0] + g1 * gu[r, 1] * gu[r, 1]
                            rn = math.sqrt(rn)
                            gn = math.sqrt(gn)
                            # relative jump per element below round-off: no DC
                            if gn * he * he > 1e-12 * yref[r0] * 2.0:
                                nuv = opt.c_dc * rn / gn
                                if nuv > kcap:
                                    nuv = kcap
                                for r in range(r0, r1 + 1):
                                    nu[r] = nuv
                    for r in range(4):
                        nu[r] *= dc_weight[row, r]
                        numax = max(numax, nu[r])
                out_nu[row] = numax
                # what the point adds to the element vectors, summed once its element's points
                # are done: Galerkin wq Res; the terms of the basis gradient, wq (F_diff + SUPG
                # + ν∇U) in x and in y; the lumped mass wq A0 (its 12 entries that are not zero
                # for every gas)
                capturing = numax > 0.0
                for r in range(4):
                    gx = fd[0, r] if viscous else 0.0
                    gz = fd[1, r] if viscous else 0.0
                    if supg:
                        gx += s1[r]
                        gz += s2[r]
                    if capturing:
                        gx += nu[r] * gu[r, 0]
                        gz += nu[r] * gu[r, 1]
                    pq[q, r] = wq * res[r]
                    pq[q, 4 + r] = wq * gx
                    pq[q, 8 + r] = wq * gz
                mq[q, 0], mq[q, 1], mq[q, 2] = wq * rp, wq * rt, wq * (rp * u1)
                mq[q, 3], mq[q, 4], mq[q, 5] = wq * rho, wq * (rt * u1), wq * (rp * u2)
                mq[q, 6], mq[q, 7], mq[q, 8] = wq * rho, wq * (rt * u2), wq * rep
                mq[q, 9], mq[q, 10], mq[q, 11] = wq * (rho * u1), wq * (rho * u2), wq * ret
            # the element vectors, per basis function a sum over the points (a small matrix
            # product of the basis table with the points' terms, in registers)
            for a in range(nloc):
                c = elem_ctrl[e, a]
                acc0 = acc1 = acc2 = acc3 = 0.0
                m0 = m1 = m2 = m3 = m4 = m5 = m6 = m7 = m8 = m9 = m10 = m11 = 0.0
                for q in range(nq):
                    n = tab_N[t, q, a]
                    dx = tab_dN[t, q, a, 0]
                    dy = tab_dN[t, q, a, 1]
                    acc0 += n * pq[q, 0] + dx * pq[q, 4] + dy * pq[q, 8]
                    acc1 += n * pq[q, 1] + dx * pq[q, 5] + dy * pq[q, 9]
                    acc2 += n * pq[q, 2] + dx * pq[q, 6] + dy * pq[q, 10]
                    acc3 += n * pq[q, 3] + dx * pq[q, 7] + dy * pq[q, 11]
                    m0 += n * mq[q, 0]
                    m1 += n * mq[q, 1]
                    m2 += n * mq[q, 2]
                    m3 += n * mq[q, 3]
                    m4 += n * mq[q, 4]
                    m5 += n * mq[q, 5]
                    m6 += n * mq[q, 6]
                    m7 += n * mq[q, 7]
                    m8 += n * mq[q, 8]
                    m9 += n * mq[q, 9]
                    m10 += n * mq[q, 10]
                    m11 += n * mq[q, 11]
                out_r[c, 0] += acc0
                out_r[c, 1] += acc1
                out_r[c, 2] += acc2
                out_r[c, 3] += acc3
                out_m[c, 0, 0] += m0
                out_m[c, 0, 3] += m1
                out_m[c, 1, 0] += m2
                out_m[c, 1, 1] += m3
                out_m[c, 1, 3] += m4
                out_m[c, 2, 0] += m5
                out_m[c, 2, 2] += m6
                out_m[c, 2, 3] += m7
                out_m[c, 3, 0] += m8
                out_m[c, 3, 1] += m9
                out_m[c, 3, 2] += m10
                out_m[c, 3, 3] += m11


@njit(cache=True, nogil=True)
def point_residual_into(ystate, ydot, idx, val, grad, weights, thermo_p, mu, kappa, free,
                        out_r, out_m):
    """Add the Galerkin residual and lumped ∫N_A A0 integrated on weighted points.

    ``idx, val, grad`` from :func:`basis_2d_at_points_into`; ``weights`` (m,) [m²];
    ``thermo_p`` (m, 7) at the interpolated Y; ``free`` (n_ctrl, 4) is 1.0 on free rows and 0.0 on
    fixed rows (fixed rows receive nothing).
    """
    m, nloc = idx.shape
    viscous = mu != 0.0 or kappa != 0.0
    y = np.empty(4)
    yd = np.empty(4)
    gy = np.empty((4, 2))
    a0 = np.empty((4, 4))
    a1 = np.empty((4, 4))
    a2 = np.empty((4, 4))
    res = np.empty(4)
    fd = np.empty((2, 4))
    for i in range(m):
        for j in range(4):
            y[j] = 0.0
            yd[j] = 0.0
            gy[j, 0] = 0.0
            gy[j, 1] = 0.0
        for a in range(nloc):
            c = idx[i, a]
            nv = val[i, a]
            for j in range(4):
                y[j] += nv * ystate[c, j]
                yd[j] += nv * ydot[c, j]
                gy[j, 0] += grad[i, a, 0] * ystate[c, j]
                gy[j, 1] += grad[i, a, 1] * ystate[c, j]
        euler_matrices_into(y, thermo_p[i], a0, a1, a2)
        for r in range(4):
            s = 0.0
            for k in range(4):
                s += a0[r, k] * yd[k] + a1[r, k] * gy[k, 0] + a2[r, k] * gy[k, 1]
            res[r] = s
        if viscous:
            viscous_flux_into(gy, y[1], y[2], mu, kappa, fd)
        w = weights[i]
        for a in range(nloc):
            c = idx[i, a]
            wn = w * val[i, a]
            for r in range(4):
                add = wn * res[r]
                if viscous:
                    add += w * (grad[i, a, 0] * fd[0, r] + grad[i, a, 1] * fd[1, r])
                out_r[c, r] += free[c, r] * add
                for k in range(4):
                    out_m[c, r, k] += wn * a0[r, k]


@njit(cache=True, nogil=True)
def farfield_flux_into(ystate, idx, val, normals, weights, thermo_b, yext, eps_frac, iters,
                       free, out_r):
    """Add the weak characteristic (far-field) boundary term ∫_Γ N_A A0 B⁻ (Y_ext − Y) dΓ.

    B = A0⁻¹ (n1 A1 + n2 A2) is the normal quasi-linear matrix (eigenvalues u_n, u_n, u_n ± c);
    B⁻ = ½(B − |B|_ε) its negative (incoming) part, |B|_ε = (B² + ε² I)^(1/2) with ε =
    ``eps_frac`` c (a smooth absolute value; zero-speed waves are pulled to Y_ext at rate ~ε/h).
    This is F*·n − F(U)·n for the upwind flux F* = A⁺U + A⁻U_ext, linearised (ΔU = A0 ΔY):
    outgoing waves leave untouched, incoming ones carry the exterior state. ``idx, val`` (m,
    nloc) basis at the boundary points, ``normals`` (m, 2) outward, ``weights`` (m,) [m],
    ``thermo_b`` (m, 7) at the interpolated boundary state, ``yext`` (4,).
    """
    m, nloc = idx.shape
    y = np.empty(4)
    a0 = np.empty((4, 4))
    a1 = np.empty((4, 4))
    a2 = np.empty((4, 4))
    a0inv = np.empty((4, 4))
    an = np.empty((4, 4))
    b = np.empty((4, 4))
    b2 = np.empty((4, 4))
    isq = np.empty((4, 4))
    babs = np.empty((4, 4))
    yk = np.empty((4, 4))
    zk = np.empty((4, 4))
    yinv = np.empty((4, 4))
    zinv = np.empty((4, 4))
    work = np.empty((4, 8))
    dy = np.empty(4)
    v = np.empty(4)
    flux = np.empty(4)
    for i in range(m):
        for j in range(4):
            y[j] = 0.0
        for a in range(nloc):
            c = idx[i, a]
            for j in range(4):
                y[j] += val[i, a] * ystate[c, j]
        th = thermo_b[i]
        euler_matrices_into(y, th, a0, a1, a2)
        inv4_into(a0, a0inv, work)
        n1 = normals[i, 0]
        n2 = normals[i, 1]
        for r in range(4):
            for k in range(4):
                an[r, k] = n1 * a1[r, k] + n2 * a2[r, k]
        matmul4_into(a0inv, an, b)
        matmul4_into(b, b, b2)
        eps = eps_frac * th[C_SOUND]
        for r in range(4):
            b2[r, r] += eps * eps
        inv_sqrt_db_into(b2, iters, isq, yk, zk, yinv, zinv, work)
        matmul4_into(b2, isq, babs)                 # (B² + ε²)^(1/2)
        for j in range(4):
            dy[j] = yext[j] - y[j]
        for r in range(4):
            s = 0.0
            for k in range(4):
                s += 0.5 * (b[r, k] - babs[r, k]) * dy[k]
            v[r] = s
        for r in range(4):
            s = 0.0
            for k in range(4):
                s += a0[r, k] * v[k]
            flux[r] = s
        w = weights[i]
        for a in range(nloc):
            c = idx[i, a]
            wn = w * val[i, a]
            for r in range(4):
                out_r[c, r] += free[c, r] * wn * flux[r]


@njit(cache=True, nogil=True, parallel=True)
def conservative_rate_into(yq, thermo, u_old, udot_old, dt, gamma, alpha, out_u, out_rate):
    """Conservative rate of U at quadrature points from the generalized-α relation on U.

    U = (ρ, ρu1, ρu2, ρE) of ``yq`` (m, 4) with table ``thermo`` goes to ``out_u``; with
    U_{n+1} − U_n = Δt((1 − γ) U̇_n + γ U̇_{n+1}): U̇_{n+1} = (U − U_n − Δt(1 − γ)U̇_n)/(γΔt),
    and ``out_rate`` = U̇_n + ``alpha`` (U̇_{n+1} − U̇_n) (α_m for the residual, 1 to commit).
    The sum over control points of the mass rows is then exactly ∫U̇ at α_m, so a converged
    step conserves ∫U (quasi-linear A0 Ẏ does not: ρ(p, T) is not linear in Y).
    """
    m = yq.shape[0]
    if m < POINTWISE_PARALLEL_MIN:
        for i in range(m):
            _conservative_rate_row_into(i, yq, thermo, u_old, udot_old, dt, gamma, alpha, out_u,
                                        out_rate)
    else:
        for i in prange(m):
            _conservative_rate_row_into(i, yq, thermo, u_old, udot_old, dt, gamma, alpha, out_u,
                                        out_rate)


@njit(cache=True, nogil=True, inline="always")
def _conservative_rate_row_into(i, yq, thermo, u_old, udot_old, dt, gamma, alpha, out_u,
                                out_rate):
    rho = thermo[i, RHO]
    u1 = yq[i, 1]
    u2 = yq[i, 2]
    out_u[i, 0] = rho
    out_u[i, 1] = rho * u1
    out_u[i, 2] = rho * u2
    out_u[i, 3] = rho * (thermo[i, E_INT] + 0.5 * (u1 * u1 + u2 * u2))
    for k in range(4):
        new = (out_u[i, k] - u_old[i, k] - dt * (1.0 - gamma) * udot_old[i, k]) / (gamma * dt)
        out_rate[i, k] = udot_old[i, k] + alpha * (new - udot_old[i, k])


# ----------------------------------------------------------------------------------------------
# checks and limits
# ----------------------------------------------------------------------------------------------

@njit(cache=True, nogil=True)
def max_wave_speed(ystate, thermo):
    """max over points of |u| + c (m/s); NaN if any entry is not finite."""
    best = 0.0
    for i in range(ystate.shape[0]):
        s = math.sqrt(ystate[i, 1] ** 2 + ystate[i, 2] ** 2) + thermo[i, C_SOUND]
        if not math.isfinite(s):
            return math.nan
        if s > best:
            best = s
    return best


@njit(cache=True, nogil=True)
def first_bad_point(ystate, thermo):
    """(index, code) of the first control point with a bad state, or (−1, 0).

    Codes: 1 non-finite value, 2 p <= 0, 3 T <= 0, 4 ρ <= 0 or non-finite.
    """
    for i in range(ystate.shape[0]):
        for j in range(4):
            if not math.isfinite(ystate[i, j]):
                return i, 1
        if ystate[i, 0] <= 0.0:
            return i, 2
        if ystate[i, 3] <= 0.0:
            return i, 3
        rho = thermo[i, RHO]
        if not (rho > 0.0) or not math.isfinite(rho):
            return i, 4
    return -1, 0
