"""RK gradient consistency (notes §c.2, §7 item 7): exact gradients of quadratic and linear fields,
exact deformation gradients under affine maps — on jittered clouds drawn by hypothesis."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.plugins.pd_solid import kernels as K
from blastfsi.plugins.pd_solid.families import build_families

H = 0.01        # spacing [m], arbitrary: the weights are scale-free
LOWER, UPPER = (0.0, 0.0), (0.14, 0.12)   # 14 × 12 nodes: an interior exists beyond δ = 2.5h
# 1e-10 relative is the acceptance bound (task); rounding alone gives ~1e-13 here
TOL = 1e-10

coef = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
SETTINGS = settings(max_examples=25, deadline=None)


def _weights(cloud, order, support="rectangular"):
    X, vol = cloud.positions, cloud.volumes
    fam = build_families(X, 2.5 * H, support)
    nd = fam.n_directed
    om0, om = np.empty(nd), np.empty(nd)
    K.kernel_weights_into(X, fam.offsets, fam.neighbors, fam.pair_of, np.zeros(fam.n_pairs),
                          fam.delta, support == "rectangular", om0, om)
    phi, rank = np.empty((nd, 2)), np.empty(len(X), np.int64)
    K.rk_gradient_weights_into(X, vol, fam.offsets, fam.neighbors, om, fam.delta, order,
                               np.full((len(X), 2), 1e-6 * fam.delta ** 2), phi, rank)
    return fam, phi, rank


def _grad(values, cloud, fam, phi):
    g = np.empty((len(values), 2, 2))
    K.nodal_gradient_into(values, cloud.volumes, fam.offsets, fam.neighbors, phi, g)
    return g


def _interior(X, margin):
    return np.all((X > np.array(LOWER) + margin) & (X < np.array(UPPER) - margin), axis=1)


@SETTINGS
@given(seed=st.integers(0, 2**31 - 1), jitter=st.floats(0.0, 0.3),
       c=st.lists(coef, min_size=12, max_size=12),
       support=st.sampled_from(["rectangular", "circular"]))
def test_quadratic_fields_exact_in_the_interior(pdh, seed, jitter, c, support):
    cloud = pdh.jittered_cloud(LOWER, UPPER, H, jitter, seed)
    fam, phi, rank = _weights(cloud, 2, support)
    X = cloud.positions / H   # polynomial in units of h so every term matters
    a, b = np.array(c[:6]), np.array(c[6:])

    def p(coefs):
        x, y = X[:, 0], X[:, 1]
        return (coefs[0] + coefs[1] * x + coefs[2] * y + coefs[3] * x * x + coefs[4] * x * y
                + coefs[5] * y * y)

    def dp(coefs):
        x, y = X[:, 0], X[:, 1]
        return np.column_stack([coefs[1] + 2 * coefs[3] * x + coefs[4] * y,
                                coefs[2] + coefs[4] * x + 2 * coefs[5] * y]) / H

    g = _grad(np.column_stack([p(a), p(b)]), cloud, fam, phi)
    exact = np.stack([dp(a), dp(b)], axis=1)
    inner = _interior(cloud.positions, fam.delta + 0.3 * H)
    assert inner.sum() > 10
    # a corner family of a jittered cloud can be rank-deficient for the quadratic basis (the
    # truncated inverse then drops a direction); the interior never is
    assert rank[inner].min() == 5
    scale = max(np.abs(exact).max(), 1.0 / H)
    err = np.abs(g - exact)[inner].max() / scale
    assert err <= TOL, f"quadratic gradient error {err:.2e} in the interior"


@SETTINGS
@given(seed=st.integers(0, 2**31 - 1), jitter=st.floats(0.0, 0.3),
       c=st.lists(coef, min_size=6, max_size=6), order=st.sampled_from([1, 2]))
def test_linear_fields_exact_everywhere(pdh, seed, jitter, c, order):
    cloud = pdh.jittered_cloud(LOWER, UPPER, H, jitter, seed)
    fam, phi, rank = _weights(cloud, order)
    assert rank.min() == (5 if order == 2 else 2)
    X = cloud.positions
    A = np.array(c[:4]).reshape(2, 2)
    vals = X @ A.T + np.array(c[4:])
    g = _grad(vals, cloud, fam, phi)
    scale = max(np.abs(A).max(), 1e-3)
    err = np.abs(g - A[None]).max() / scale
    assert err <= TOL, f"linear gradient error {err:.2e} (boundary layer included)"


@SETTINGS
@given(seed=st.integers(0, 2**31 - 1), jitter=st.floats(0.0, 0.3),
       a=st.lists(st.floats(-0.4, 0.4), min_size=4, max_size=4),
       variant=st.sampled_from(["sl_current", "sl_reference", "total_lagrangian"]))
def test_affine_maps_give_exact_bond_kinematics(pdh, seed, jitter, a, variant):
    """y = A X + c: F_i = F_ij = A (TL); v = B x + c: L_i = L_ij = B (SL), in the deformed cloud.

    With the kernel on current bonds (the default), a stretch that pushes bonds past δ can leave
    a corner family too small for the quadratic basis (it falls back to the linear one, still
    exact here); that variant is drawn with |A − I| ≤ 0.1 (entries), the reference-frame kernel
    and TL with |A − I| ≤ 0.4.
    """
    cloud = pdh.jittered_cloud(LOWER, UPPER, H, jitter, seed)
    scale = 0.25 if variant == "sl_current" else 1.0
    A = np.eye(2) + scale * np.array(a).reshape(2, 2)
    if np.linalg.det(A) < 0.3:
        A = np.eye(2) + 0.1 * np.array(a).reshape(2, 2)
    update = "total_lagrangian" if variant == "total_lagrangian" else "semi_lagrangian"
    frame = "reference" if variant == "sl_reference" else "current"
    s = pdh.rectangle_solid(LOWER, UPPER, H, cloud=cloud, update=update, kernel_frame=frame)
    X = s.reference_positions
    # from d_n = 0 the step's increment is Δd = d_α/α_f; y_α = A X + c
    disp = X @ (A - np.eye(2)).T + np.array([0.3 * H, -0.2 * H])
    s.block.qa[0][...] = disp
    out = np.zeros_like(disp)
    s.internal_force_into(0.0, 1e-8, out)
    # exact: ∂Δd/∂x_α = (A − I) A⁻¹ / α_f for every point and bond
    G = (A - np.eye(2)) @ np.linalg.inv(A) / s.alpha_f
    if update == "total_lagrangian":
        for arr in (s.forces._f_node, s.forces._f_pair):
            err = np.abs(arr - A[None]).max()
            assert err <= TOL, f"F error {err:.2e}"
        arrays = (s.forces._grad_pair,)
    else:
        # a corner family can lose bonds past δ under the current-bond kernel; the linear
        # fallback still gives exact gradients of affine fields
        assert s.forces._rank_cur.min() >= 2
        arrays = (s.forces._g_node, s.forces._grad_pair)
    for arr in arrays:
        err = np.abs(arr - G[None]).max() / max(np.abs(G).max(), 1e-3)
        assert err <= TOL, f"increment gradient error {err:.2e}"
