"""numba kernels of the hypoelastic / J2 materials and the damage laws.

Pure functions over flat arrays and scalars (never ``self`` or attrs objects); every kernel has a
plain-numpy twin in :mod:`.reference` and a test that they agree.

Data layout (``n`` material points: PD bonds or RKPM nodes):

* ``vel_grad`` (n, d, d), d = 2 (plane strain) or 3; embedded into 3×3 with zero third row and
  column in 2D, so D_33 = 0 and σ_33 is kept.
* history arrays: ``stress`` (n, 3, 3) unrotated Cauchy stress σ̂ [Pa], ``stretch`` (n, 3, 3) left
  stretch V, ``rotation`` (n, 3, 3) rotation R, ``eqps`` (n,) equivalent plastic strain ε̄p.
* ``work`` (8, 3, 3) scratch owned by the caller (allocated once, reused every call).

Kinematics (Flanagan–Taylor / Green–Naghdi, formulation-notes §d.1), per point:
D = sym L, W = skew L, z_i = ε_ikj (D V)_jk, w_i = −½ ε_ijk W_jk, ω = w + (tr V I − V)⁻¹ z,
Ω = [ω]×, Q = exp(Δt Ω) = I + (sin θ/|ω|) Ω + ((1 − cos θ)/|ω|²) Ω² with θ = Δt|ω| (the PLUS
sign: the public codes flip it and lose orthogonality), R⁺ = Q R, V⁺ = V + Δt (L V − V Ω),
d = R⁺ᵀ D R⁺, σ = R⁺ σ̂⁺ R⁺ᵀ.
"""

from __future__ import annotations

import math

from numba import njit

# slots of the (8, 3, 3) scratch array
_L, _D, _OM, _Q, _DH, _S, _T1, _T2 = range(8)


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


@njit(cache=True, nogil=True)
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


@njit(cache=True, nogil=True)
def _is_plane(m, k):
    """m[k] (3×3) has the plane-strain form: no in-plane/out-of-plane coupling entries."""
    return m[k, 0, 2] == 0.0 and m[k, 1, 2] == 0.0 and m[k, 2, 0] == 0.0 and m[k, 2, 1] == 0.0


@njit(cache=True, nogil=True)
def _plane_point(vel_grad, k, dt, lam, mu, stress_old, stretch_old, rotation_old,
                 stress_new, stretch_new, rotation_new):
    """The steps of ``_rotation_step`` + ``_elastic_trial`` for a plane-strain point.

    With L₃ⱼ = Lⱼ₃ = 0 and a planar history (V₃₃ = R₃₃ = 1, no 3-coupling entries) the general
    3×3 algebra only ever adds exact zeros to these products, so this keeps its operation order
    and gives the same numbers with a quarter of the work; the planar form is preserved.
    """
    l00 = vel_grad[k, 0, 0]
    l01 = vel_grad[k, 0, 1]
    l10 = vel_grad[k, 1, 0]
    l11 = vel_grad[k, 1, 1]
    v = stretch_old[k]
    r = rotation_old[k]
    d01 = 0.5 * (l01 + l10)
    w3 = 0.5 * (l10 - l01)
    z3 = (d01 * v[0, 0] + l11 * v[1, 0]) - (l00 * v[0, 1] + d01 * v[1, 1])
    tr = v[0, 0] + v[1, 1] + v[2, 2]
    m00 = tr - v[0, 0]
    m01 = -v[0, 1]
    m10 = -v[1, 0]
    m11 = tr - v[1, 1]
    m22 = tr - v[2, 2]
    det = m00 * (m11 * m22) + m01 * (-(m10 * m22))
    o3 = w3 + (m00 * m11 - m01 * m10) * z3 / det
    s1, s2 = _rodrigues_factors(math.sqrt(o3 * o3), dt)
    q00 = s2 * (-o3 * o3) + 1.0
    q01 = s1 * (-o3)
    q10 = s1 * o3
    q11 = s2 * (o3 * (-o3)) + 1.0
    rn = rotation_new[k]
    rn[0, 0] = q00 * r[0, 0] + q01 * r[1, 0]
    rn[0, 1] = q00 * r[0, 1] + q01 * r[1, 1]
    rn[1, 0] = q10 * r[0, 0] + q11 * r[1, 0]
    rn[1, 1] = q10 * r[0, 1] + q11 * r[1, 1]
    vn = stretch_new[k]
    vn[0, 0] = v[0, 0] + dt * ((l00 * v[0, 0] + l01 * v[1, 0]) - v[0, 1] * o3)
    vn[0, 1] = v[0, 1] + dt * ((l00 * v[0, 1] + l01 * v[1, 1]) - v[0, 0] * (-o3))
    vn[1, 0] = v[1, 0] + dt * ((l10 * v[0, 0] + l11 * v[1, 0]) - v[1, 1] * o3)
    vn[1, 1] = v[1, 1] + dt * ((l10 * v[0, 1] + l11 * v[1, 1]) - v[1, 0] * (-o3))
    for m in (rn, vn):
        m[0, 2] = 0.0
        m[1, 2] = 0.0
        m[2, 0] = 0.0
        m[2, 1] = 0.0
        m[2, 2] = 1.0
    # d = R⁺ᵀ D R⁺ (in plane; d₃₃ = 0)
    t00 = l00 * rn[0, 0] + d01 * rn[1, 0]
    t01 = l00 * rn[0, 1] + d01 * rn[1, 1]
    t10 = d01 * rn[0, 0] + l11 * rn[1, 0]
    t11 = d01 * rn[0, 1] + l11 * rn[1, 1]
    h00 = rn[0, 0] * t00 + rn[1, 0] * t10
    h01 = rn[0, 0] * t01 + rn[1, 0] * t11
    h10 = rn[0, 1] * t00 + rn[1, 1] * t10
    h11 = rn[0, 1] * t01 + rn[1, 1] * t11
    trd = h00 + h11
    so = stress_old[k]
    sn = stress_new[k]
    sn[0, 0] = so[0, 0] + dt * 2.0 * mu * h00 + dt * lam * trd
    sn[0, 1] = so[0, 1] + dt * 2.0 * mu * h01
    sn[1, 0] = so[1, 0] + dt * 2.0 * mu * h10
    sn[1, 1] = so[1, 1] + dt * 2.0 * mu * h11 + dt * lam * trd
    sn[2, 2] = so[2, 2] + dt * lam * trd
    sn[0, 2] = 0.0
    sn[1, 2] = 0.0
    sn[2, 0] = 0.0
    sn[2, 1] = 0.0


@njit(cache=True, nogil=True)
def _plane_rotate_out(r, s_hat, out, k):
    """out[k] = R σ̂ Rᵀ for a planar R and σ̂ (same operation order as ``_rotate_out``)."""
    t00 = r[0, 0] * s_hat[0, 0] + r[0, 1] * s_hat[1, 0]
    t01 = r[0, 0] * s_hat[0, 1] + r[0, 1] * s_hat[1, 1]
    t10 = r[1, 0] * s_hat[0, 0] + r[1, 1] * s_hat[1, 0]
    t11 = r[1, 0] * s_hat[0, 1] + r[1, 1] * s_hat[1, 1]
    out[k, 0, 0] = t00 * r[0, 0] + t01 * r[0, 1]
    out[k, 0, 1] = t00 * r[1, 0] + t01 * r[1, 1]
    out[k, 1, 0] = t10 * r[0, 0] + t11 * r[0, 1]
    out[k, 1, 1] = t10 * r[1, 0] + t11 * r[1, 1]
    out[k, 2, 2] = s_hat[2, 2]
    out[k, 0, 2] = 0.0
    out[k, 1, 2] = 0.0
    out[k, 2, 0] = 0.0
    out[k, 2, 1] = 0.0


@njit(cache=True, nogil=True)
def _plane_history(k, stress_old, stretch_old, rotation_old):
    return (_is_plane(stress_old, k) and _is_plane(stretch_old, k)
            and _is_plane(rotation_old, k) and stretch_old[k, 2, 2] == 1.0
            and rotation_old[k, 2, 2] == 1.0)


@njit(cache=True, nogil=True)
def hypoelastic_update_into(vel_grad, dt, lam, mu, stress_old, stretch_old, rotation_old,
                            stress_new, stretch_new, rotation_new, cauchy_out, work):
    """Hypoelastic linear elasticity (Lamé λ, μ [Pa]) in the unrotated frame, n points."""
    n = vel_grad.shape[0]
    d = vel_grad.shape[1]
    L = work[_L]
    for k in range(n):
        if d == 2 and _plane_history(k, stress_old, stretch_old, rotation_old):
            _plane_point(vel_grad, k, dt, lam, mu, stress_old, stretch_old, rotation_old,
                         stress_new, stretch_new, rotation_new)
            _plane_rotate_out(rotation_new[k], stress_new[k], cauchy_out, k)
            continue
        _embed(vel_grad, k, d, L)
        _rotation_step(L, dt, stretch_old[k], rotation_old[k], stretch_new[k], rotation_new[k],
                       work)
        _elastic_trial(stress_old[k], work[_DH], dt, lam, mu, stress_new[k])
        _rotate_out(rotation_new[k], stress_new[k], cauchy_out, k, work[_T1])


@njit(cache=True, nogil=True)
def yield_stress(eqps, sy0, hard, ssat, rate):
    """σ_y(ε̄p) = σ_y0 + (σ_sat − σ_y0)(1 − e^{−δ ε̄p}) + H ε̄p (linear: σ_sat = σ_y0)."""
    return sy0 + (ssat - sy0) * (1.0 - math.exp(-rate * eqps)) + hard * eqps


@njit(cache=True, nogil=True)
def _yield_slope(eqps, sy0, hard, ssat, rate):
    return (ssat - sy0) * rate * math.exp(-rate * eqps) + hard


@njit(cache=True, nogil=True)
def radial_return(s, eqps_old, lam, mu, sy0, hard, ssat, rate, tol, max_iter):
    """Return-map the trial unrotated stress ``s`` (3×3, in place); the new ε̄p."""
    p = (s[0, 0] + s[1, 1] + s[2, 2]) / 3.0
    j2 = 0.0
    for i in range(3):
        for j in range(3):
            dev = s[i, j] - (p if i == j else 0.0)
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
                s[i, j] = p + scale * (s[i, j] - p)
            else:
                s[i, j] = scale * s[i, j]
    return eqps_old + dgam


@njit(cache=True, nogil=True)
def j2_update_into(vel_grad, dt, lam, mu, sy0, hard, ssat, rate, tol, max_iter,
                   stress_old, stretch_old, rotation_old, eqps_old,
                   stress_new, stretch_new, rotation_new, eqps_new, cauchy_out, work):
    """Hypoelastic J2 plasticity with radial return (formulation-notes §d.2), n points."""
    n = vel_grad.shape[0]
    d = vel_grad.shape[1]
    L = work[_L]
    for k in range(n):
        if d == 2 and _plane_history(k, stress_old, stretch_old, rotation_old):
            _plane_point(vel_grad, k, dt, lam, mu, stress_old, stretch_old, rotation_old,
                         stress_new, stretch_new, rotation_new)
            eqps_new[k] = radial_return(stress_new[k], eqps_old[k], lam, mu, sy0, hard, ssat,
                                        rate, tol, max_iter)
            _plane_rotate_out(rotation_new[k], stress_new[k], cauchy_out, k)
            continue
        _embed(vel_grad, k, d, L)
        _rotation_step(L, dt, stretch_old[k], rotation_old[k], stretch_new[k], rotation_new[k],
                       work)
        _elastic_trial(stress_old[k], work[_DH], dt, lam, mu, stress_new[k])
        eqps_new[k] = radial_return(stress_new[k], eqps_old[k], lam, mu, sy0, hard, ssat, rate,
                                    tol, max_iter)
        _rotate_out(rotation_new[k], stress_new[k], cauchy_out, k, work[_T1])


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
