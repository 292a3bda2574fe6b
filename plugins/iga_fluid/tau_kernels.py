"""Closed forms of the two 4×4 operations per quadrature point that the SUPG term needs.

The Euler matrices in (p, u, T) have a structure that holds for every gas table (columns of
:mod:`.kernels`): A0 is block-triangular up to the velocity rows, and the quasi-linear matrices
B_i = A0⁻¹A_i = u_i I + a e_{1+i}ᵀ + ρ⁻¹ e_{1+i} e_0ᵀ with a = A0⁻¹(U + p e_3) = (ρc², 0, 0, β)
(β: the temperature's response to compression, (γ − 1)T for an ideal gas). Hence

* ``A0⁻¹ r`` is two divisions and a 2×2 solve (:func:`a0_solve_into`), and
* the direct SUPG matrix M_Y = g₁B_1² + g₂B_2² + (4/Δt²) I splits: with w = T − (β/ρc²) p (an
  entropy-like variable, advected only) and p̃ = p/(ρc) it is block-diagonal, the entropy block
  is the scalar s = 4/Δt² + g₁u₁² + g₂u₂², and the acoustic (p̃, u₁, u₂) block is the symmetric
  3×3 S of :func:`euler_tau_apply_into`. M_Y^(−1/2) z then needs only the three eigenvalues of
  S (trigonometric formula) and Newton's divided-difference form of x^(−1/2) on them, which
  has no cancellation even when eigenvalues coincide.

τ_Y Res = A0⁻¹ τ_U Res with τ_U = M_U^(−1/2), M_U = A0 M_Y A0⁻¹, so τ_Y Res = M_Y^(−1/2) A0⁻¹ Res:
no 4×4 inverse, no matrix square root iteration (formulation-notes §a.4). Valid for the Euler
part only; with viscous K_ij the kernel keeps the Denman–Beavers iteration.
Twins: :mod:`.reference` (``np.linalg.solve`` and a Schur square root).
"""

from __future__ import annotations

import math

from numba import njit

# thermodynamic table columns (as in .kernels, which imports this module)
_RHO, _E_INT, _RHO_P, _RHO_T, _RHOE_P, _RHOE_T = 0, 1, 2, 3, 4, 5


@njit(cache=True, nogil=True, error_model="numpy")
def _density_energy_solve(th, r0, r3):
    """(x0, x3) with ρ_p x0 + ρ_T x3 = r0 and (ρe)_p x0 + (ρe)_T x3 = r3 (the p, T block of A0
    once the velocity rows are eliminated)."""
    det = th[_RHO_P] * th[_RHOE_T] - th[_RHO_T] * th[_RHOE_P]
    return ((r0 * th[_RHOE_T] - th[_RHO_T] * r3) / det,
            (th[_RHO_P] * r3 - th[_RHOE_P] * r0) / det)


@njit(cache=True, nogil=True, error_model="numpy")
def a0_solve_into(y, th, r, out):
    """out = A0⁻¹ r for A0 = ∂U/∂Y at state ``y`` (4,) with gas table row ``th``.

    Rows 1, 2 of A0 x = r give the velocities after row 0; row 3 less the kinetic part of row 0
    and the velocity terms leaves (ρe)_p x0 + (ρe)_T x3, solved with row 0 as a 2×2 system.
    """
    u1 = y[1]
    u2 = y[2]
    rho = th[_RHO]
    x1 = (r[1] - u1 * r[0]) / rho
    x2 = (r[2] - u2 * r[0]) / rho
    r3 = r[3] - 0.5 * (u1 * u1 + u2 * u2) * r[0] - rho * (u1 * x1 + u2 * x2)
    out[0], out[3] = _density_energy_solve(th, r[0], r3)
    out[1] = x1
    out[2] = x2


@njit(cache=True, nogil=True, error_model="numpy")
def sym3_inv_sqrt_apply_into(s, t, out):
    """out = S^(−1/2) t for a symmetric positive definite 3×3 ``s`` (upper triangle read).

    Eigenvalues λ₁ ≥ λ₂ ≥ λ₃ by the trigonometric formula, then the interpolating polynomial of
    f = x^(−1/2) in Newton form: f(S) = f(λ₁) + f[λ₁,λ₂](S − λ₁) + f[λ₁,λ₂,λ₃](S − λ₁)(S − λ₂),
    with f[a,b] = −1/(√a√b(√a+√b)) and f[a,b,c] = (√a+√b+√c)/(√a√b√c(√a+√b)(√a+√c)(√b+√c)):
    exact for any multiplicities, and an eigenvalue error from a near-double root enters
    multiplied by the (small) split, so the result stays at round-off.
    """
    _sym3_inv_sqrt_apply_at(s, t, 0, out, 0)


@njit(cache=True, nogil=True, error_model="numpy")
def _sym3_inv_sqrt_apply_at(s, t, ti, out, oi):
    """:func:`sym3_inv_sqrt_apply_into` on t[ti:ti + 3] into out[oi:oi + 3], by offsets: slices
    are views, and a view per quadrature point costs reference counting."""
    s00 = s[0, 0]
    s01 = s[0, 1]
    s02 = s[0, 2]
    s11 = s[1, 1]
    s12 = s[1, 2]
    s22 = s[2, 2]
    q = (s00 + s11 + s22) / 3.0
    b00 = s00 - q
    b11 = s11 - q
    b22 = s22 - q
    off = s01 * s01 + s02 * s02 + s12 * s12
    p2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0
    if p2 <= (1e-30 * q) * q:                   # S = q I to round-off
        f = 1.0 / math.sqrt(q)
        for i in range(3):
            out[oi + i] = f * t[ti + i]
        return
    pp = math.sqrt(p2)
    det = (b00 * (b11 * b22 - s12 * s12) - s01 * (s01 * b22 - s12 * s02)
           + s02 * (s01 * s12 - b11 * s02))
    r = 0.5 * det / (pp * p2)
    r = min(max(r, -1.0), 1.0)
    phi = math.acos(r) / 3.0
    l1 = q + 2.0 * pp * math.cos(phi)
    l3 = q + 2.0 * pp * math.cos(phi + 2.0 * math.pi / 3.0)
    l2 = 3.0 * q - l1 - l3
    a = math.sqrt(l1)
    b = math.sqrt(l2)
    c = math.sqrt(l3)
    f1 = 1.0 / a
    f12 = -1.0 / (a * b * (a + b))
    f123 = (a + b + c) / (a * b * c * (a + b) * (a + c) * (b + c))
    # v = (S − λ₁) t, w = (S − λ₂) v
    t0 = t[ti]
    t1 = t[ti + 1]
    t2 = t[ti + 2]
    v0 = (s00 - l1) * t0 + s01 * t1 + s02 * t2
    v1 = s01 * t0 + (s11 - l1) * t1 + s12 * t2
    v2 = s02 * t0 + s12 * t1 + (s22 - l1) * t2
    w0 = (s00 - l2) * v0 + s01 * v1 + s02 * v2
    w1 = s01 * v0 + (s11 - l2) * v1 + s12 * v2
    w2 = s02 * v0 + s12 * v1 + (s22 - l2) * v2
    out[oi] = f1 * t0 + f12 * v0 + f123 * w0
    out[oi + 1] = f1 * t1 + f12 * v1 + f123 * w1
    out[oi + 2] = f1 * t2 + f12 * v2 + f123 * w2


@njit(cache=True, nogil=True, error_model="numpy")
def euler_tau_apply_into(y, th, g0, g1, four_over_dt2, z, s3, t3, out):
    """out = M_Y^(−1/2) z, M_Y = g0 B_1² + g1 B_2² + ``four_over_dt2`` I (Euler, any gas).

    ``g0, g1``: the diagonal of the element metric G [1/m²]; ``s3`` (3, 3) and ``t3`` (6,) are
    scratch. In (p̃ = p/(ρc), u₁, u₂, w = T − κp), κ = β/(ρc²), M_Y is diag(S, s) with
    S = s I + c² diag(g0 + g1, g0, g1) + 2c (g0 u₁ (e₀e₁ᵀ + e₁e₀ᵀ) + g1 u₂ (e₀e₂ᵀ + e₂e₀ᵀ)).
    """
    u1 = y[1]
    u2 = y[2]
    rho = th[_RHO]
    # a = A0⁻¹(U + p e_3) = (ρc², 0, 0, β): row 0 and the reduced row 3 of a0_solve_into
    rc2, beta = _density_energy_solve(th, rho, rho * th[_E_INT] + y[0])
    kappa = beta / rc2
    c2 = rc2 / rho
    c = math.sqrt(c2)
    d = rho * c
    s = four_over_dt2 + g0 * u1 * u1 + g1 * u2 * u2
    s3[0, 0] = s + c2 * (g0 + g1)
    s3[0, 1] = 2.0 * c * g0 * u1
    s3[0, 2] = 2.0 * c * g1 * u2
    s3[1, 1] = s + c2 * g0
    s3[1, 2] = 0.0
    s3[2, 2] = s + c2 * g1
    t3[0] = z[0] / d
    t3[1] = z[1]
    t3[2] = z[2]
    _sym3_inv_sqrt_apply_at(s3, t3, 0, t3, 3)
    out[0] = d * t3[3]
    out[1] = t3[4]
    out[2] = t3[5]
    out[3] = (z[3] - kappa * z[0]) / math.sqrt(s) + kappa * out[0]
