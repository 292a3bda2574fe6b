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

Each operation is a function of scalars returning a tuple (the residual kernel calls these: LLVM
inlines them, and nothing goes through memory), with an ``*_into`` form over arrays for the
tests and the twins. FMA contraction (``fastmath={"contract"}``, no reassociation) throughout,
as in the residual kernel.
"""

from __future__ import annotations

import math

from numba import njit

# thermodynamic table columns (as in .kernels, which imports this module)
_RHO, _E_INT, _RHO_P, _RHO_T, _RHOE_P, _RHOE_T = 0, 1, 2, 3, 4, 5

_FLAGS = {"contract"}


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FLAGS)
def _density_energy_solve(rp, rt, rep, ret, r0, r3):
    """(x0, x3) with ρ_p x0 + ρ_T x3 = r0 and (ρe)_p x0 + (ρe)_T x3 = r3 (the p, T block of A0
    once the velocity rows are eliminated)."""
    det = rp * ret - rt * rep
    return (r0 * ret - rt * r3) / det, (rp * r3 - rep * r0) / det


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FLAGS)
def a0_solve(u1, u2, rho, rp, rt, rep, ret, r0, r1, r2, r3):
    """A0⁻¹ r for A0 = ∂U/∂Y at velocity (u1, u2) with the gas row's ρ, ρ_p, ρ_T, (ρe)_p,
    (ρe)_T; a 4-tuple.

    Rows 1, 2 of A0 x = r give the velocities after row 0; row 3 less the kinetic part of row 0
    and the velocity terms leaves (ρe)_p x0 + (ρe)_T x3, solved with row 0 as a 2×2 system.
    """
    x1 = (r1 - u1 * r0) / rho
    x2 = (r2 - u2 * r0) / rho
    r3 = r3 - 0.5 * (u1 * u1 + u2 * u2) * r0 - rho * (u1 * x1 + u2 * x2)
    x0, x3 = _density_energy_solve(rp, rt, rep, ret, r0, r3)
    return x0, x1, x2, x3


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FLAGS)
def a0_solve_into(y, th, r, out):
    """out = A0⁻¹ r for A0 = ∂U/∂Y at state ``y`` (4,) with gas table row ``th``
    (:func:`a0_solve`)."""
    out[0], out[1], out[2], out[3] = a0_solve(y[1], y[2], th[_RHO], th[_RHO_P], th[_RHO_T],
                                              th[_RHOE_P], th[_RHOE_T], r[0], r[1], r[2], r[3])


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FLAGS)
def sym3_inv_sqrt_apply_into(s, t, out):
    """out = S^(−1/2) t for a symmetric positive definite 3×3 ``s`` (upper triangle read).

    Eigenvalues λ₁ ≥ λ₂ ≥ λ₃ by the trigonometric formula, then the interpolating polynomial of
    f = x^(−1/2) in Newton form: f(S) = f(λ₁) + f[λ₁,λ₂](S − λ₁) + f[λ₁,λ₂,λ₃](S − λ₁)(S − λ₂),
    with f[a,b] = −1/(√a√b(√a+√b)) and f[a,b,c] = (√a+√b+√c)/(√a√b√c(√a+√b)(√a+√c)(√b+√c)):
    exact for any multiplicities, and an eigenvalue error from a near-double root enters
    multiplied by the (small) split, so the result stays at round-off.
    """
    out[0], out[1], out[2] = sym3_inv_sqrt_apply(s[0, 0], s[0, 1], s[0, 2], s[1, 1], s[1, 2],
                                                 s[2, 2], t[0], t[1], t[2])


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FLAGS)
def sym3_inv_sqrt_apply(s00, s01, s02, s11, s12, s22, t0, t1, t2):
    """:func:`sym3_inv_sqrt_apply_into` on scalars: S^(−1/2) t as a 3-tuple."""
    q = (s00 + s11 + s22) / 3.0
    b00 = s00 - q
    b11 = s11 - q
    b22 = s22 - q
    off = s01 * s01 + s02 * s02 + s12 * s12
    p2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * off) / 6.0
    if p2 <= (1e-30 * q) * q:                   # S = q I to round-off
        f = 1.0 / math.sqrt(q)
        return f * t0, f * t1, f * t2
    pp = math.sqrt(p2)
    det = (b00 * (b11 * b22 - s12 * s12) - s01 * (s01 * b22 - s12 * s02)
           + s02 * (s01 * s12 - b11 * s02))
    r = 0.5 * det / (pp * p2)
    r = min(max(r, -1.0), 1.0)
    phi = math.acos(r) / 3.0
    l1 = q + 2.0 * pp * math.cos(phi)
    l3 = q + 2.0 * pp * math.cos(phi + 2.0 * math.pi / 3.0)
    l2 = 3.0 * q - l1 - l3
    return _newton_inv_sqrt_apply(s00, s01, s02, s11, s12, s22, l1, l2, l3, t0, t1, t2)


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FLAGS)
def _newton_inv_sqrt_apply(s00, s01, s02, s11, s12, s22, l1, l2, l3, t0, t1, t2):
    """S^(−1/2) t from S's eigenvalues λ₁ ≥ λ₂ ≥ λ₃ (the Newton form of the interpolating
    polynomial of x^(−1/2), :func:`sym3_inv_sqrt_apply_into`); a 3-tuple."""
    a = math.sqrt(l1)
    b = math.sqrt(l2)
    c = math.sqrt(l3)
    f1 = 1.0 / a
    f12 = -1.0 / (a * b * (a + b))
    f123 = (a + b + c) / (a * b * c * (a + b) * (a + c) * (b + c))
    # v = (S − λ₁) t, w = (S − λ₂) v
    v0 = (s00 - l1) * t0 + s01 * t1 + s02 * t2
    v1 = s01 * t0 + (s11 - l1) * t1 + s12 * t2
    v2 = s02 * t0 + s12 * t1 + (s22 - l1) * t2
    w0 = (s00 - l2) * v0 + s01 * v1 + s02 * v2
    w1 = s01 * v0 + (s11 - l2) * v1 + s12 * v2
    w2 = s02 * v0 + s12 * v1 + (s22 - l2) * v2
    return (f1 * t0 + f12 * v0 + f123 * w0, f1 * t1 + f12 * v1 + f123 * w1,
            f1 * t2 + f12 * v2 + f123 * w2)


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FLAGS)
def euler_tau_apply(p, u1, u2, rho, e_int, rp, rt, rep, ret, g0, g1, four_over_dt2, z0, z1, z2,
                    z3):
    """M_Y^(−1/2) z as a 4-tuple (:func:`euler_tau_apply_into`) at pressure p, velocity
    (u1, u2), with the gas row's ρ, e, ρ_p, ρ_T, (ρe)_p, (ρe)_T."""
    # a = A0⁻¹(U + p e_3) = (ρc², 0, 0, β): row 0 and the reduced row 3 of a0_solve
    rc2, beta = _density_energy_solve(rp, rt, rep, ret, rho, rho * e_int + p)
    kappa = beta / rc2
    c2 = rc2 / rho
    c = math.sqrt(c2)
    d = rho * c
    s = four_over_dt2 + g0 * u1 * u1 + g1 * u2 * u2
    s00 = s + c2 * (g0 + g1)
    s01 = 2.0 * c * g0 * u1
    s02 = 2.0 * c * g1 * u2
    s11 = s + c2 * g0
    s22 = s + c2 * g1
    t0 = z0 / d
    if g0 == g1:
        # square element: S = μ I + c²g e₀e₀ᵀ + b(e₀vᵀ + ve₀ᵀ), v ⊥ e₀, has the eigenvalues μ and
        # μ + h ± R (h = c²g/2, R² = h² + |b|²), no trigonometric formula; λ₃ from λ₁λ₃ =
        # μ(μ + c²g) − |b|², written as a sum of positive terms (no cancellation)
        uu = u1 * u1 + u2 * u2
        h = 0.5 * c2 * g0
        mu = s + c2 * g0
        l1 = mu + h + math.sqrt(h * h + s01 * s01 + s02 * s02)
        dev = uu - 0.5 * c2
        det = (four_over_dt2 * (four_over_dt2 + 2.0 * g0 * uu + 3.0 * c2 * g0)
               + g0 * g0 * (dev * dev + 1.75 * c2 * c2))
        o0, o1, o2 = _newton_inv_sqrt_apply(s00, s01, s02, s11, 0.0, s22, l1, mu, det / l1,
                                            t0, z1, z2)
    else:
        o0, o1, o2 = sym3_inv_sqrt_apply(s00, s01, s02, s11, 0.0, s22, t0, z1, z2)
    out0 = d * o0
    return out0, o1, o2, (z3 - kappa * z0) / math.sqrt(s) + kappa * out0


@njit(cache=True, nogil=True, error_model="numpy", fastmath=_FLAGS)
def euler_tau_apply_into(y, th, g0, g1, four_over_dt2, z, out):
    """out = M_Y^(−1/2) z, M_Y = g0 B_1² + g1 B_2² + ``four_over_dt2`` I (Euler, any gas).

    ``g0, g1``: the diagonal of the element metric G [1/m²]. In (p̃ = p/(ρc), u₁, u₂,
    w = T − κp), κ = β/(ρc²), M_Y is diag(S, s) with
    S = s I + c² diag(g0 + g1, g0, g1) + 2c (g0 u₁ (e₀e₁ᵀ + e₁e₀ᵀ) + g1 u₂ (e₀e₂ᵀ + e₂e₀ᵀ)).
    """
    out[0], out[1], out[2], out[3] = euler_tau_apply(
        y[0], y[1], y[2], th[_RHO], th[_E_INT], th[_RHO_P], th[_RHO_T], th[_RHOE_P],
        th[_RHOE_T], g0, g1, four_over_dt2, z[0], z[1], z[2], z[3])
