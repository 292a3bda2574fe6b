"""A damaged correspondence family is judged against its intact one (semi-Lagrangian).

With ``damaged_family_ratio`` (default 0.01) a direction of the moment matrix is kept only where its
eigenvalue is at least that fraction of the smallest one of the point's intact family: a point
left with collinear intact bonds gets a gradient along their line only (the current moment of those
bonds, lifted off rank 1 by the deformation alone, would give a 2D gradient made of that
deformation: the Kalthoff–Winkler plate on circular families inverted such a point), and a
family that spans the plane on a few weak bonds falls back to the linear basis, whose weights
are bounded by the intact family's (fracture.md §C.4–C.5).

The checks are identities of the truncated pseudo-inverse, not values the code printed:
Σ_j V_j ξ_ij ⊗ φ_ij = M M⁺, the projector onto the directions kept (the identity for a full
linear gradient, linear consistency).
"""

import numpy as np
import pytest

H = 1e-3  # m, spacing of the test plate (any)
RATIO = 0.05  # damaged_family_ratio: the value measured in docs/verification/fracture.md §C.5


def _interior_point(s):
    X = s.local_positions
    return int(np.argmin(np.linalg.norm(X - X.mean(0), axis=1)))


def _cut_all_but(s, i, keep):
    """Break every bond of point i but those where ``keep`` (over its bonds) holds."""
    fam = s.fam
    b = slice(fam.offsets[i], fam.offsets[i + 1])
    s._damage[fam.pair_of[b][~keep]] = 1.0
    s.forces.damage_changed()
    return b


def _deform(s, scale, seed):
    """Random displacements of ``scale``·h: strains of that order."""
    u = scale * H * np.random.default_rng(seed).normal(size=s.local_positions.shape)
    for q in (s.block.q[0], s.block.qa[0]):
        q[...] = u
    return u


def _projector(s, i, b):
    """Σ_j V_j y_ij ⊗ φ_ij at point i, y the current bond (M M⁺: the kept directions)."""
    f, fam = s.forces, s.fam
    y = f._x[fam.neighbors[b]] - f._x[i]
    return np.einsum("ka,kb,k->ab", y, f._phi[b], f._vol_cur[fam.neighbors[b]])


def test_point_with_collinear_bonds_gets_a_gradient_along_its_line_only(pdh):
    s = pdh.rectangle_solid((0, 0), (10 * H, 10 * H), H, support="circular",
                          damaged_family_ratio=RATIO)
    fam, X = s.fam, s.local_positions
    i = _interior_point(s)
    xi = X[fam.neighbors[fam.offsets[i]:fam.offsets[i + 1]]] - X[i]
    along_x = np.abs(xi[:, 1]) < 1e-3 * H
    b = _cut_all_but(s, i, along_x)   # only the bonds along x are left
    u = _deform(s, 2e-2, 3)           # strains of a few %, lifting the bonds off their line
    # the current moment of the intact bonds (the linear basis, as the kernel's rank test)
    # is well above the absolute tolerance moment_rtol·δ²: judged there, the point would have
    # a 2D gradient
    y = (X[fam.neighbors[b]] + u[fam.neighbors[b]] - X[i] - u[i])[along_x] / s.delta
    w = s._omega_ref[b][along_x]  # the reference kernel weights: the same to a few %
    moment = np.einsum("k,ka,kb->ab", w * s.volumes[fam.neighbors[b]][along_x], y, y)
    assert np.linalg.eigvalsh(moment)[0] > s.config.moment_rtol * s.delta ** 2
    s.internal_force_into(0.0, 1e-9, np.empty((s.n, 2)))
    assert s.forces._rank_cur[i] == 1
    # a gradient along the bonds' current line: M M⁺ is the projector onto it
    p = _projector(s, i, b)
    np.testing.assert_allclose(p @ p, p, atol=1e-12)
    assert np.trace(p) == pytest.approx(1.0, abs=1e-12)
    # the line: the principal direction of the current bonds' moment, with the model's current
    # kernel weights and volumes (numpy's eigh, not the kernel's Jacobi)
    f = s.forces
    yc = f._x[fam.neighbors[b]] - f._x[i]
    wc = f._omega[b] * f._vol_cur[fam.neighbors[b]]
    direction = np.linalg.eigh(np.einsum("k,ka,kb->ab", wc, yc, yc))[1][:, -1]
    np.testing.assert_allclose(p, np.outer(direction, direction), atol=1e-12)
    # J is kept where there is no 2D gradient (jacobian_ratio_into's rule for rank < 2)
    s.forces._trial_jacobian()
    assert s.forces._jac_trial[i] == s.forces.jac[i]


def test_family_spanning_on_weak_bonds_falls_back_to_bounded_linear_weights(pdh):
    """The circular medium Kalthoff–Winkler run's failure (§C.4): a point whose intact bonds
    span the plane only through outer bonds of kernel weight ~0.01, so that its quadratic moment
    matrix passes the absolute tolerance ill-conditioned."""
    s = pdh.rectangle_solid((0, 0), (10 * H, 10 * H), H, support="circular",
                          damaged_family_ratio=RATIO)
    fam, X = s.fam, s.local_positions
    i = _interior_point(s)
    bb = slice(fam.offsets[i], fam.offsets[i + 1])
    xi = (X[fam.neighbors[bb]] - X[i]) / H
    # the bonds along x, the outer ones (0, ±2) (kernel weight 2(1 − 2/2.5)³ = 0.016 of the
    # cubic spline, reference.cubic_spline, against 0.42 at |ξ| = h) and (1, 2) (2(1 − √5/2.5)³
    # = 0.0024): the plane is spanned, the quadratic basis rests on the weakest bond
    keep = ((np.abs(xi[:, 1]) < 1e-3) | (np.isclose(xi[:, 0], 0) & np.isclose(np.abs(xi[:, 1]), 2))
            | (np.isclose(xi[:, 0], 1) & np.isclose(xi[:, 1], 2)))
    assert keep.sum() == 7
    b = _cut_all_but(s, i, keep)
    _deform(s, 1e-3, 4)
    f = s.forces
    floor = np.full((s.n, 2), s.config.moment_rtol * s.delta ** 2)
    assert np.all(f._tol[i] > floor[i])   # the point is judged on its intact family
    s.internal_force_into(0.0, 1e-9, np.empty((s.n, 2)))
    # judged on the absolute tolerance alone, the family would keep the quadratic basis
    from blastfsi.plugins.pd_solid import kernels as K

    phi_abs, rank_abs = np.empty_like(f._phi), np.empty_like(f._rank_cur)
    K.rk_gradient_weights_into(f._x, f._vol_cur, fam.offsets, fam.neighbors, f._omega, s.delta,
                               s.config.rk_order, floor, phi_abs, rank_abs)
    assert rank_abs[i] == 5
    assert f._rank_cur[i] == 2     # judged on its intact family: the linear basis
    np.testing.assert_allclose(_projector(s, i, b), np.eye(2), atol=1e-10)  # linear consistency
    # its weights: kept eigenvalues ≥ tol[i, 1], so |φ_b| ≤ ω_b |ξ_b/δ| /(δ tol[i, 1])
    y = (f._x[fam.neighbors[b]] - f._x[i]) / s.delta
    bound = f._omega[b] * np.linalg.norm(y, axis=1) / (s.delta * f._tol[i, 1])
    assert np.all(np.linalg.norm(f._phi[b], axis=1) <= bound * (1 + 1e-12))


def test_intact_families_keep_the_absolute_tolerance_weights(pdh):
    """On an intact, strained body the relative test is not applied: the weights equal, bit for
    bit, those of the absolute tolerance alone (an intact but strongly deformed family, as in the
    chamber's bar under strong coupling, is the model's as before)."""
    from blastfsi.plugins.pd_solid import kernels as K

    s = pdh.rectangle_solid((0, 0), (8 * H, 6 * H), H, damaged_family_ratio=RATIO)
    _deform(s, 1e-2, 5)
    s.internal_force_into(0.0, 1e-9, np.empty((s.n, 2)))
    f, fam = s.forces, s.fam
    phi, rank = np.empty_like(f._phi), np.empty_like(f._rank_cur)
    floor = np.full((s.n, 2), s.config.moment_rtol * s.delta ** 2)
    K.rk_gradient_weights_into(f._x, f._vol_cur, fam.offsets, fam.neighbors, f._omega, s.delta,
                               s.config.rk_order, floor, phi, rank)
    assert np.array_equal(phi, f._phi) and np.array_equal(rank, f._rank_cur)
    # intact families keep the floor; the judged tolerances, RATIO of numpy's
    # smallest eigenvalues (Jacobi vs LAPACK: rounding), wait for damage
    assert np.array_equal(f._tol, floor)
    np.testing.assert_allclose(f._tol_judged, np.maximum(floor, RATIO * _low(s)),
                               rtol=1e-10)


def _low(s):
    """The smallest eigenvalues of each intact reference moment matrix, by numpy."""
    from blastfsi.plugins.pd_solid import reference as R

    out = np.empty((s.n, 2))
    fam = s.fam
    R.moment_eigen_min_into(s.local_positions, s.volumes, fam.offsets, fam.neighbors,
                            s._omega_ref, s.delta, s.config.rk_order, out)
    return out


# the rectangular family at m = 2.5 on a unit grid: |ξk| ≤ 2, 24 bonds
_UNIT_XI = np.array([(a, b) for a in range(-2, 3) for b in range(-2, 3) if (a, b) != (0, 0)],
                    dtype=float)


def _unit_family_ratio(sel, k: int) -> float:
    """λ_min of the first ``k`` basis terms' moment matrix (x, y, x², xy, y²; plain numpy) over
    the bonds ``sel`` of the unit family, over the whole family's."""
    from blastfsi.plugins.pd_solid.reference import cubic_spline

    w = cubic_spline(_UNIT_XI[:, 0] / 2.5) * cubic_spline(_UNIT_XI[:, 1] / 2.5)

    def low(bonds):
        a, c = _UNIT_XI[bonds, 0] / 2.5, _UNIT_XI[bonds, 1] / 2.5
        q = np.stack([a, c, a * a, a * c, c * c])[:k]
        return np.linalg.eigvalsh((q * w[bonds]) @ q.T)[0]

    return low(sel) / low(slice(None))


@pytest.mark.parametrize("ratio, rank", [(0.01, 5), (0.05, 2)])
def test_crack_face_that_lost_its_bonds_along_the_face(pdh, ratio, rank):
    """The family that separates the ratios 0.01 and 0.05 (fracture.md §C.6): a point on the
    face of a straight crack through the body, whose bonds along the face are broken too, keeps
    the bonds into the body only (ξx > 0). Its quadratic λ_min is 0.0135 of the bulk family's
    (plain numpy below), its linear one 0.23: 0.01 keeps its quadratic basis, 0.05 drops it to
    the linear one; the failures measured (the cylinder's, §C.5) lie below 1e-3 in the linear
    basis, where both ratios judge them alike."""
    face = _UNIT_XI[:, 0] > 0
    assert 0.01 < _unit_family_ratio(face, 5) < 0.05   # 0.0135
    assert _unit_family_ratio(face, 2) > 0.05          # 0.234

    # an interior point (its intact family the bulk's, against which it is judged) that a
    # crack has cut to that family
    s = pdh.rectangle_solid((0, 0), (12 * H, 12 * H), H, damaged_family_ratio=ratio)
    fam, X = s.fam, s.local_positions
    i = _interior_point(s)
    bb = slice(fam.offsets[i], fam.offsets[i + 1])
    b = _cut_all_but(s, i, X[fam.neighbors[bb], 0] > X[i, 0] + 1e-3 * H)
    _deform(s, 1e-3, 5)
    s.internal_force_into(0.0, 1e-9, np.empty((s.n, 2)))
    assert s.forces._rank_cur[i] == rank
    np.testing.assert_allclose(_projector(s, i, b), np.eye(2), atol=1e-10)  # linear consistency


@pytest.mark.parametrize("kw, rank", [({}, 2), ({"damaged_family_ratio": 0.0}, 5)])
def test_default_ratio_judges_a_cut_corner(pdh, kw, rank):
    """The default ratio (0.01, fracture.md §C.8) acts without being asked for: an interior point
    cut to a corner's family (bonds with ξx > 0 and ξy ≥ 0 only: a body's corner that lost its
    edges' bonds) has a quadratic λ_min of 0.0046
    of the bulk family's (plain numpy below; §C.6's corner row) and a linear one of 0.075, so
    the default drops it to the linear basis (rank 2); ratio 0, the old default, keeps the
    quadratic basis (rank 5, above moment_rtol·δ²)."""
    corner = (_UNIT_XI[:, 0] > 0) & (_UNIT_XI[:, 1] >= 0)
    assert _unit_family_ratio(corner, 5) < 0.01       # 0.0046
    assert _unit_family_ratio(corner, 2) > 0.01       # 0.075

    s = pdh.rectangle_solid((0, 0), (12 * H, 12 * H), H, **kw)
    fam, X = s.fam, s.local_positions
    i = _interior_point(s)
    xb = X[fam.neighbors[fam.offsets[i]:fam.offsets[i + 1]]] - X[i]
    b = _cut_all_but(s, i, (xb[:, 0] > 1e-3 * H) & (xb[:, 1] > -1e-3 * H))
    _deform(s, 1e-3, 5)
    s.internal_force_into(0.0, 1e-9, np.empty((s.n, 2)))
    assert s.forces._rank_cur[i] == rank
    np.testing.assert_allclose(_projector(s, i, b), np.eye(2), atol=1e-10)  # linear consistency
