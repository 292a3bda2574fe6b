"""numba kernels of the hypoelastic / J2 materials and the damage laws.

Pure functions over flat arrays and scalars (never ``self`` or attrs objects); every kernel has a
plain-numpy twin in :mod:`.reference` and a test that they agree.

Data layout (``n`` material points: PD bonds or RKPM nodes):

* ``vel_grad`` (n, d, d), d = 2 (plane strain) or 3; embedded into 3×3 with zero third row and
  column in 2D, so D_33 = 0 and σ_33 is kept.
* history arrays: ``stress`` (n, 3, 3) unrotated Cauchy stress σ̂ [Pa], ``stretch`` (n, 3, 3) left
  stretch V, ``rotation`` (n, 3, 3) rotation R, ``eqps`` (n,) equivalent plastic strain ε̄p.
* ``work`` (c, 8, 3, 3) scratch owned by the caller (allocated once, reused every call; see
  :func:`new_work`): one (8, 3, 3) slot per chunk of the parallel loop, c ≥ 1.

The stress updates are per point and independent: at ``PARALLEL_MIN`` points or more they run
as c fixed chunks in a ``prange`` (below it, serially in the caller's thread: a parallel region
costs ~10 µs on a quiet machine, a scheduler time slice when another process holds a core). The
arithmetic of a point does not depend on its chunk, so the results are bitwise the same for any
thread count and any c.

Kinematics (Flanagan–Taylor / Green–Naghdi, formulation-notes §d.1), per point:
D = sym L, W = skew L, z_i = ε_ikj (D V)_jk, w_i = −½ ε_ijk W_jk, ω = w + (tr V I − V)⁻¹ z,
Ω = [ω]×, Q = exp(Δt Ω) = I + (sin θ/|ω|) Ω + ((1 − cos θ)/|ω|²) Ω² with θ = Δt|ω| (the PLUS
sign: the public codes flip it and lose orthogonality), R⁺ = Q R, V⁺ = V + Δt (L V − V Ω),
d = R⁺ᵀ D R⁺, σ = R⁺ σ̂⁺ R⁺ᵀ.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

# slots of the (8, 3, 3) scratch array
_L, _D, _OM, _Q, _DH, _S, _T1, _T2 = range(8)
#: chunks of the parallel stress updates (the leading axis of ``work``)
WORK_CHUNKS = 64
#: below this many points the stress updates run serially (measured: docs/benchmarks/pd_solid.md)
PARALLEL_MIN = 2048


def new_work(chunks: int = WORK_CHUNKS) -> np.ndarray:
    """Scratch for the stress updates: (chunks, 8, 3, 3)."""
    return np.zeros((chunks, 8, 3, 3))


@njit(cache=True, nogil=True)
def _embed(vel_grad, k, d, out):
    for i in range(3):
        for j in range(3):
            out[i, j] = 0.0
    for i in range(d):
        for j in range(d):
            out[i, j] = vel_grad[k, i, j]


@njit(cache=True, nogil=True)
def _matmul(a, b, out):
    for i in range(3):
        for j in range(3):
            s = 0.0
            for m in range(3):
                s += a[i, m] * b[m, j]
            out[i, j] = s


@njit(cache=True, nogil=True, inline="always")
def _rodrigues_factors(nrm, dt):
    """(sin θ/|ω|, (1 − cos θ)/|ω|²) of Q = exp(ΔtΩ) = I + s₁Ω + s₂Ω², θ = Δt|ω|."""
    theta = dt * nrm
    if theta < 1e-8:
        # series: sin θ/|ω| = Δt(1 − θ²/6), (1 − cos θ)/|ω|² = Δt²(½ − θ²/24); θ² < 1e-16
        return dt, 0.5 * dt * dt
    sh = math.sin(0.5 * theta)
    return math.sin(theta) / nrm, 2.0 * sh * sh / (nrm * nrm)  # 1 − cos θ = 2 sin²(θ/2)


@njit(cache=True, nogil=True)
def _rotation_step(L, dt, v_old, r_old, v_new, r_new, work):
    """One Flanagan–Taylor step at one point; writes V⁺, R⁺ and d = R⁺ᵀ D R⁺ into work[_DH]."""
    D = work[_D]
    om = work[_OM]
    Q = work[_Q]
    t1 = work[_T1]
    t2 = work[_T2]
    for i in range(3):
        for j in range(3):
            D[i, j] = 0.5 * (L[i, j] + L[j, i])
    # w = axial vector of W = skew L
    w1 = 0.5 * (L[2, 1] - L[1, 2])
    w2 = 0.5 * (L[0, 2] - L[2, 0])
    w3 = 0.5 * (L[1, 0] - L[0, 1])
    # z_i = eps_ikj (D V)_jk
    _matmul(D, v_old, t1)
    z1 = t1[2, 1] - t1[1, 2]
    z2 = t1[0, 2] - t1[2, 0]
    z3 = t1[1, 0] - t1[0, 1]
    # M = tr V I - V; solve M y = z by the adjugate (M is SPD-like for V near I)
    tr = v_old[0, 0] + v_old[1, 1] + v_old[2, 2]
    m00 = tr - v_old[0, 0]
    m01 = -v_old[0, 1]
    m02 = -v_old[0, 2]
    m10 = -v_old[1, 0]
    m11 = tr - v_old[1, 1]
    m12 = -v_old[1, 2]
    m20 = -v_old[2, 0]
    m21 = -v_old[2, 1]
    m22 = tr - v_old[2, 2]
    c00 = m11 * m22 - m12 * m21
    c01 = m02 * m21 - m01 * m22
    c02 = m01 * m12 - m02 * m11
    c10 = m12 * m20 - m10 * m22
    c11 = m00 * m22 - m02 * m20
    c12 = m02 * m10 - m00 * m12
    c20 = m10 * m21 - m11 * m20
    c21 = m01 * m20 - m00 * m21
    c22 = m00 * m11 - m01 * m10
    det = m00 * c00 + m01 * c10 + m02 * c20
    o1 = w1 + (c00 * z1 + c01 * z2 + c02 * z3) / det
    o2 = w2 + (c10 * z1 + c11 * z2 + c12 * z3) / det
    o3 = w3 + (c20 * z1 + c21 * z2 + c22 * z3) / det
    om[0, 0] = 0.0
    om[0, 1] = -o3
    om[0, 2] = o2
    om[1, 0] = o3
    om[1, 1] = 0.0
    om[1, 2] = -o1
    om[2, 0] = -o2
    om[2, 1] = o1
    om[2, 2] = 0.0
    s1, s2 = _rodrigues_factors(math.sqrt(o1 * o1 + o2 * o2 + o3 * o3), dt)
    _matmul(om, om, t1)
    for i in range(3):
        for j in range(3):
            Q[i, j] = s1 * om[i, j] + s2 * t1[i, j]
        Q[i, i] += 1.0
    _matmul(Q, r_old, r_new)
    # V⁺ = V + Δt (L V − V Ω)
    _matmul(L, v_old, t1)
    _matmul(v_old, om, t2)
    for i in range(3):
        for j in range(3):
            v_new[i, j] = v_old[i, j] + dt * (t1[i, j] - t2[i, j])
    # d = R⁺ᵀ D R⁺
    dh = work[_DH]
    _matmul(D, r_new, t1)
    for i in range(3):
        for j in range(3):
            s = 0.0
            for m in range(3):
                s += r_new[m, i] * t1[m, j]
            dh[i, j] = s


@njit(cache=True, nogil=True)
def _rotate_out(r, s_hat, out, k, t1):
    """out[k] = R σ̂ Rᵀ."""
    _matmul(r, s_hat, t1)
    for i in range(3):
        for j in range(3):
            s = 0.0
            for m in range(3):
                s += t1[i, m] * r[j, m]
            out[k, i, j] = s


@njit(cache=True, nogil=True)
def _elastic_trial(s_old, dh, dt, lam, mu, s_new):
    tr = dh[0, 0] + dh[1, 1] + dh[2, 2]
    for i in range(3):
        for j in range(3):
            s_new[i, j] = s_old[i, j] + dt * 2.0 * mu * dh[i, j]
        s_new[i, i] += dt * lam * tr


@njit(cache=True, nogil=True, inline="always")
def _is_plane(m, k):
    """m[k] (3×3) has the plane-strain form: no in-plane/out-of-plane coupling entries."""
    # non-short-circuit &: one branch for the whole test, not one per entry
    return (m[k, 0, 2] == 0.0) & (m[k, 1, 2] == 0.0) & (m[k, 2, 0] == 0.0) & (m[k, 2, 1] == 0.0)


@njit(cache=True, nogil=True, inline="always")
def _plane_point(vel_grad, k, dt, lam, mu, stress_old, stretch_old, rotation_old,
                 stress_new, stretch_new, rotation_new):
    """The steps of ``_rotation_step`` + ``_elastic_trial`` for a plane-strain point.

    With L₃ⱼ = Lⱼ₃ = 0 and a planar history (V₃₃ = R₃₃ = 1, no 3-coupling entries) the general
    3×3 algebra only ever adds exact zeros to these products, so this keeps its operation order
    and gives the same numbers with a quarter of the work; the planar form is preserved. Entries
    are indexed in place, not through per-point views (whose reference counts, shared by all
    threads, serialise a parallel loop).
    """
    l00 = vel_grad[k, 0, 0]
    l01 = vel_grad[k, 0, 1]
    l10 = vel_grad[k, 1, 0]
    l11 = vel_grad[k, 1, 1]
    v00 = stretch_old[k, 0, 0]
    v01 = stretch_old[k, 0, 1]
    v10 = stretch_old[k, 1, 0]
    v11 = stretch_old[k, 1, 1]
    d01 = 0.5 * (l01 + l10)
    w3 = 0.5 * (l10 - l01)
    z3 = (d01 * v00 + l11 * v10) - (l00 * v01 + d01 * v11)
    tr = v00 + v11 + stretch_old[k, 2, 2]
    m00 = tr - v00
    m01 = -v01
    m10 = -v10
    m11 = tr - v11
    m22 = tr - stretch_old[k, 2, 2]
    det = m00 * (m11 * m22) + m01 * (-(m10 * m22))
    o3 = w3 + (m00 * m11 - m01 * m10) * z3 / det
    # |ω| = √(o3²) = |o3| exactly (IEEE: no overflow here, and an underflowing o3² only
    # reaches the θ < 1e-8 series, which does not use |ω|)
    s1, s2 = _rodrigues_factors(abs(o3), dt)
    q00 = s2 * (-o3 * o3) + 1.0
    q01 = s1 * (-o3)
    q10 = s1 * o3
    q11 = s2 * (o3 * (-o3)) + 1.0
    r00 = rotation_old[k, 0, 0]
    r01 = rotation_old[k, 0, 1]
    r10 = rotation_old[k, 1, 0]
    r11 = rotation_old[k, 1, 1]
    n00 = q00 * r00 + q01 * r10
    n01 = q00 * r01 + q01 * r11
    n10 = q10 * r00 + q11 * r10
    n11 = q10 * r01 + q11 * r11
    rotation_new[k, 0, 0] = n00
    rotation_new[k, 0, 1] = n01
    rotation_new[k, 1, 0] = n10
    rotation_new[k, 1, 1] = n11
    stretch_new[k, 0, 0] = v00 + dt * ((l00 * v00 + l01 * v10) - v01 * o3)
    stretch_new[k, 0, 1] = v01 + dt * ((l00 * v01 + l01 * v11) - v00 * (-o3))
    stretch_new[k, 1, 0] = v10 + dt * ((l10 * v00 + l11 * v10) - v11 * o3)
    stretch_new[k, 1, 1] = v11 + dt * ((l10 * v01 + l11 * v11) - v10 * (-o3))
    _set_plane_rest(rotation_new, k, 1.0)
    _set_plane_rest(stretch_new, k, 1.0)
    # d = R⁺ᵀ D R⁺ (in plane; d₃₃ = 0)
    t00 = l00 * n00 + d01 * n10
    t01 = l00 * n01 + d01 * n11
    t10 = d01 * n00 + l11 * n10
    t11 = d01 * n01 + l11 * n11
    h00 = n00 * t00 + n10 * t10
    h01 = n00 * t01 + n10 * t11
    h10 = n01 * t00 + n11 * t10
    h11 = n01 * t01 + n11 * t11
    trd = h00 + h11
    stress_new[k, 0, 0] = stress_old[k, 0, 0] + dt * 2.0 * mu * h00 + dt * lam * trd
    stress_new[k, 0, 1] = stress_old[k, 0, 1] + dt * 2.0 * mu * h01
    stress_new[k, 1, 0] = stress_old[k, 1, 0] + dt * 2.0 * mu * h10
    stress_new[k, 1, 1] = stress_old[k, 1, 1] + dt * 2.0 * mu * h11 + dt * lam * trd
    _set_plane_rest(stress_new, k, stress_old[k, 2, 2] + dt * lam * trd)


@njit(cache=True, nogil=True, inline="always")
def _set_plane_rest(m, k, m22):
    """Zero the out-of-plane coupling entries of m[k] and set m[k, 2, 2]."""
    m[k, 0, 2] = 0.0
    m[k, 1, 2] = 0.0
    m[k, 2, 0] = 0.0
    m[k, 2, 1] = 0.0
    m[k, 2, 2] = m22


@njit(cache=True, nogil=True, inline="always")
def _plane_rotate_out(r, s_hat, out, k):
    """out[k] = R σ̂ Rᵀ for planar R[k] and σ̂[k] (same operation order as ``_rotate_out``)."""
    r00 = r[k, 0, 0]
    r01 = r[k, 0, 1]
    r10 = r[k, 1, 0]
    r11 = r[k, 1, 1]
    t00 = r00 * s_hat[k, 0, 0] + r01 * s_hat[k, 1, 0]
    t01 = r00 * s_hat[k, 0, 1] + r01 * s_hat[k, 1, 1]
    t10 = r10 * s_hat[k, 0, 0] + r11 * s_hat[k, 1, 0]
    t11 = r10 * s_hat[k, 0, 1] + r11 * s_hat[k, 1, 1]
    out[k, 0, 0] = t00 * r00 + t01 * r01
    out[k, 0, 1] = t00 * r10 + t01 * r11
    out[k, 1, 0] = t10 * r00 + t11 * r01
    out[k, 1, 1] = t10 * r10 + t11 * r11
    _set_plane_rest(out, k, s_hat[k, 2, 2])


@njit(cache=True, nogil=True, inline="always")
def _plane_history(k, stress_old, stretch_old, rotation_old):
    return (_is_plane(stress_old, k) & _is_plane(stretch_old, k) & _is_plane(rotation_old, k)
            & (stretch_old[k, 2, 2] == 1.0) & (rotation_old[k, 2, 2] == 1.0))


@njit(cache=True, nogil=True)
def _hypoelastic_rows(lo, hi, vel_grad, dt, lam, mu, stress_old, stretch_old, rotation_old,
                      stress_new, stretch_new, rotation_new, cauchy_out, work, planar):
    """Points lo..hi−1 of ``hypoelastic_update_into``; ``work`` (8, 3, 3)."""
    d = vel_grad.shape[1]
    for k in range(lo, hi):
        if d == 2 and (planar or _plane_history(k, stress_old, stretch_old, rotation_old)):
            _plane_point(vel_grad, k, dt, lam, mu, stress_old, stretch_old, rotation_old,
                         stress_new, stretch_new, rotation_new)
            _plane_rotate_out(rotation_new, stress_new, cauchy_out, k)
            continue
        L = work[_L]
        _embed(vel_grad, k, d, L)
        _rotation_step(L, dt, stretch_old[k], rotation_old[k], stretch_new[k], rotation_new[k],
                       work)
        _elastic_trial(stress_old[k], work[_DH], dt, lam, mu, stress_new[k])
        _rotate_out(rotation_new[k], stress_new[k], cauchy_out, k, work[_T1])


@njit(cache=True, nogil=True, parallel=True)
def hypoelastic_update_into(vel_grad, dt, lam, mu, stress_old, stretch_old, rotation_old,
                            stress_new, stretch_new, rotation_new, cauchy_out, work,
                            planar=False):
    """Hypoelastic linear elasticity (Lamé λ, μ [Pa]) in the unrotated frame, n points.

    ``planar`` True: the caller vouches that every point's history has the plane-strain form
    (``_plane_history``), so 2D points skip the per-point test (see ``j2_update_into``).
    """
    n = vel_grad.shape[0]
    nchunk = work.shape[0]
    if n < PARALLEL_MIN or nchunk == 1:
        _hypoelastic_rows(0, n, vel_grad, dt, lam, mu, stress_old, stretch_old, rotation_old,
                          stress_new, stretch_new, rotation_new, cauchy_out, work[0], planar)
        return
    for c in prange(nchunk):
        _hypoelastic_rows(c * n // nchunk, (c + 1) * n // nchunk, vel_grad, dt, lam, mu,
                          stress_old, stretch_old, rotation_old, stress_new, stretch_new,
                          rotation_new, cauchy_out, work[c], planar)


@njit(cache=True, nogil=True, inline="always")
def yield_stress(eqps, sy0, hard, ssat, rate):
    """σ_y(ε̄p) = σ_y0 + (σ_sat − σ_y0)(1 − e^{−δ ε̄p}) + H ε̄p (linear: σ_sat = σ_y0)."""
    if ssat == sy0 or rate == 0.0:  # linear: the saturation term is an exact zero, skip exp
        return sy0 + hard * eqps
    return sy0 + (ssat - sy0) * (1.0 - math.exp(-rate * eqps)) + hard * eqps


@njit(cache=True, nogil=True, inline="always")
def _yield_slope(eqps, sy0, hard, ssat, rate):
    if ssat == sy0 or rate == 0.0:
        return hard
    return (ssat - sy0) * rate * math.exp(-rate * eqps) + hard


@njit(cache=True, nogil=True, inline="always")
def radial_return(s, k, eqps_old, mu, sy0, hard, ssat, rate, tol, max_iter):
    """Return-map the trial unrotated stress s[k] (3×3, in place); the new ε̄p."""
    p = (s[k, 0, 0] + s[k, 1, 1] + s[k, 2, 2]) / 3.0
    j2 = 0.0
    for i in range(3):
        for j in range(3):
            dev = s[k, i, j] - (p if i == j else 0.0)
            j2 += dev * dev
    q = math.sqrt(1.5 * j2)
    f = q - yield_stress(eqps_old, sy0, hard, ssat, rate)
    if f <= 0.0:
        return eqps_old
    g3 = 3.0 * mu
    dgam = 0.0
    for _ in range(max_iter):
        res = q - g3 * dgam - yield_stress(eqps_old + dgam, sy0, hard, ssat, rate)
        if abs(res) <= tol * sy0:
            break
        dgam += res / (g3 + _yield_slope(eqps_old + dgam, sy0, hard, ssat, rate))
    scale = 1.0 - g3 * dgam / q
    for i in range(3):
        for j in range(3):
            if i == j:
                s[k, i, j] = p + scale * (s[k, i, j] - p)
            else:
                s[k, i, j] = scale * s[k, i, j]
    return eqps_old + dgam


@njit(cache=True, nogil=True)
def _j2_rows(lo, hi, vel_grad, dt, lam, mu, sy0, hard, ssat, rate, tol, max_iter,
             stress_old, stretch_old, rotation_old, eqps_old,
             stress_new, stretch_new, rotation_new, eqps_new, cauchy_out, work, planar):
    """Points lo..hi−1 of ``j2_update_into``; ``work`` (8, 3, 3)."""
    d = vel_grad.shape[1]
    for k in range(lo, hi):
        plane = d == 2 and (planar or _plane_history(k, stress_old, stretch_old, rotation_old))
        if plane:
            _plane_point(vel_grad, k, dt, lam, mu, stress_old, stretch_old, rotation_old,
                         stress_new, stretch_new, rotation_new)
        else:
            L = work[_L]
            _embed(vel_grad, k, d, L)
            _rotation_step(L, dt, stretch_old[k], rotation_old[k], stretch_new[k],
                           rotation_new[k], work)
            _elastic_trial(stress_old[k], work[_DH], dt, lam, mu, stress_new[k])
        eqps_new[k] = radial_return(stress_new, k, eqps_old[k], mu, sy0, hard, ssat, rate, tol,
                                    max_iter)
        if plane:
            _plane_rotate_out(rotation_new, stress_new, cauchy_out, k)
        else:
            _rotate_out(rotation_new[k], stress_new[k], cauchy_out, k, work[_T1])


@njit(cache=True, nogil=True, parallel=True)
def j2_update_into(vel_grad, dt, lam, mu, sy0, hard, ssat, rate, tol, max_iter,
                   stress_old, stretch_old, rotation_old, eqps_old,
                   stress_new, stretch_new, rotation_new, eqps_new, cauchy_out, work,
                   planar=False):
    """Hypoelastic J2 plasticity with radial return (formulation-notes §d.2), n points.

    ``planar`` True: the caller vouches that every point's history has the plane-strain form
    (a 2D solid's history starts so and the plane path keeps it so), and 2D points skip the
    per-point test of 14 entries (docs/benchmarks/pd_solid.md, session 11). The numbers are
    those of the tested path wherever the vouch holds.
    """
    n = vel_grad.shape[0]
    nchunk = work.shape[0]
    if n < PARALLEL_MIN or nchunk == 1:
        _j2_rows(0, n, vel_grad, dt, lam, mu, sy0, hard, ssat, rate, tol, max_iter,
                 stress_old, stretch_old, rotation_old, eqps_old, stress_new, stretch_new,
                 rotation_new, eqps_new, cauchy_out, work[0], planar)
        return
    for c in prange(nchunk):
        _j2_rows(c * n // nchunk, (c + 1) * n // nchunk, vel_grad, dt, lam, mu, sy0, hard,
                 ssat, rate, tol, max_iter, stress_old, stretch_old, rotation_old, eqps_old,
                 stress_new, stretch_new, rotation_new, eqps_new, cauchy_out, work[c], planar)


@njit(cache=True, nogil=True)
def ramp(r, r_th, r_cr):
    """0 for r ≤ r_th, 1 for r ≥ r_cr, linear in between."""
    if r <= r_th:
        return 0.0
    if r >= r_cr:
        return 1.0
    return (r - r_th) / (r_cr - r_th)


@njit(cache=True, nogil=True)
def ductile_damage_into(eqps, eps_th, eps_cr, damage_old, damage_new):
    """d⁺ = max(d, ramp(ε̄p; ε_th, ε_cr)) (formulation-notes §d.3)."""
    for k in range(eqps.shape[0]):
        damage_new[k] = max(damage_old[k], ramp(eqps[k], eps_th, eps_cr))


@njit(cache=True, nogil=True)
def principal_extremes(s):
    """(largest, smallest) eigenvalue of the symmetric 3×3 ``s``.

    Plane states (σ13 = σ23 = 0) use the in-plane closed form against σ33; general states the
    trigonometric (Smith 1961) closed form.
    """
    if s[0, 2] == 0.0 and s[1, 2] == 0.0 and s[2, 0] == 0.0 and s[2, 1] == 0.0:
        c = 0.5 * (s[0, 0] + s[1, 1])
        r = math.sqrt(0.25 * (s[0, 0] - s[1, 1]) ** 2 + 0.5 * (s[0, 1] ** 2 + s[1, 0] ** 2))
        return max(c + r, s[2, 2]), min(c - r, s[2, 2])
    a01 = 0.5 * (s[0, 1] + s[1, 0])
    a02 = 0.5 * (s[0, 2] + s[2, 0])
    a12 = 0.5 * (s[1, 2] + s[2, 1])
    m = (s[0, 0] + s[1, 1] + s[2, 2]) / 3.0
    b00 = s[0, 0] - m
    b11 = s[1, 1] - m
    b22 = s[2, 2] - m
    p2 = (b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (a01 * a01 + a02 * a02 + a12 * a12)) / 6.0
    if p2 == 0.0:
        return m, m
    p = math.sqrt(p2)
    detb = (b00 * (b11 * b22 - a12 * a12) - a01 * (a01 * b22 - a12 * a02)
            + a02 * (a01 * a12 - b11 * a02))
    r = 0.5 * detb / (p * p2)
    r = min(1.0, max(-1.0, r))
    phi = math.acos(r) / 3.0
    e1 = m + 2.0 * p * math.cos(phi)
    e3 = m + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    return e1, e3


@njit(cache=True, nogil=True)
def brittle_damage_into(cauchy, sigma_t, r_th, r_cr, use_compression, sigma_c, damage_old,
                        damage_new):
    """d⁺ = max(d, ramp(σ_max/σ_t), ramp(−σ_min/σ_c)) (formulation-notes §d.4).

    ``sigma_c`` is the compressive strength as a positive magnitude; the compressive ramp is
    applied only when ``use_compression``.
    """
    for k in range(cauchy.shape[0]):
        smax, smin = principal_extremes(cauchy[k])
        dk = ramp(smax / sigma_t, r_th, r_cr)
        if use_compression:
            dk = max(dk, ramp(-smin / sigma_c, r_th, r_cr))
        damage_new[k] = max(damage_old[k], dk)
