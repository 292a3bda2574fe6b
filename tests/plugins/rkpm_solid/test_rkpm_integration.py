"""Smoothing cells and SCNI: areas, boundary, linear consistency of the smoothed gradients, the
integration constraint, and the Galerkin patch test on jittered nodes."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from blastfsi.plugins.rkpm_solid import cells as cellmod

INTEGRATIONS = ["scni", "scni_subcells"]
BASES = ["linear", "quadratic"]


def _gradients(s):
    rows = np.repeat(np.arange(s.n_cells), np.diff(s._g_off))
    return rows, s._g_nbr, s._grad


@pytest.mark.parametrize("integration", INTEGRATIONS)
def test_cells_tile_the_body(make_solid, integration):
    s = make_solid(integration=integration, jitter=0.35)
    # body 1.0 × 0.6 m: area 0.6 m², perimeter 3.2 m
    assert s.area.sum() == pytest.approx(0.6, rel=1e-13)
    assert s.volumes.sum() == pytest.approx(0.6, rel=1e-13)
    _, w, nrm = s.quadrature.boundary_points()
    assert w.sum() == pytest.approx(3.2, rel=1e-13)
    assert np.allclose(np.linalg.norm(nrm, axis=1), 1.0)
    # every node lies inside its own (unjittered) cell
    ctr = s.node_cells.centroids()
    assert np.all(np.abs(s.reference_positions - ctr) < 0.5 * s.spacing)


def test_subdivide_keeps_area_and_orientation():
    c = cellmod.grid_cells(np.array([[0.0, 0.0], [1.0, 0.0]]), 1.0, 2.0)
    sub = cellmod.subdivide(c)
    assert sub.n == 8 and np.all(sub.areas() == pytest.approx(0.5))  # (1 × 2)/4
    assert list(sub.owner) == [0, 0, 0, 0, 1, 1, 1, 1]


@pytest.mark.parametrize("integration", INTEGRATIONS)
@pytest.mark.parametrize("basis", BASES)
def test_smoothed_gradient_is_linearly_consistent(make_solid, integration, basis):
    """Σ_I b̃_I(c) ⊗ x_I = I and Σ_I b̃_I(c) = 0 in every cell (exact for any node layout)."""
    s = make_solid(integration=integration, basis=basis, jitter=0.35, seed=4)
    rows, nbr, grad = _gradients(s)
    X = s.reference_positions
    for a in range(2):
        sum0 = np.bincount(rows, grad[:, a], minlength=s.n_cells)
        assert np.max(np.abs(sum0)) < 1e-11 / s.spacing
        for b in range(2):
            m = np.bincount(rows, grad[:, a] * X[nbr, b], minlength=s.n_cells)
            assert np.max(np.abs(m - (a == b))) < 1e-11


@pytest.mark.parametrize("integration", INTEGRATIONS)
def test_integration_constraint(make_solid, integration):
    """Σ_c A_c b̃_I(c) = ∮_Γ Ψ_I n dΓ for every node: the divergence-consistency that the patch
    test rests on (interior edges cancel)."""
    s = make_solid(integration=integration, jitter=0.35, seed=5)
    rows, nbr, grad = _gradients(s)
    lhs = np.zeros((s.n, 2))
    for a in range(2):
        np.add.at(lhs[:, a], nbr, s.area[rows] * grad[:, a])
    rhs = np.column_stack([
        s.boundary_force(lambda p, n: np.column_stack([n[:, 0], 0 * n[:, 0]]))[:, 0],
        s.boundary_force(lambda p, n: np.column_stack([0 * n[:, 0], n[:, 1]]))[:, 1],
    ])
    assert np.max(np.abs(lhs - rhs)) < 1e-13


@pytest.mark.parametrize("integration", INTEGRATIONS)
@pytest.mark.parametrize("basis", BASES)
def test_patch_test_on_jittered_nodes(make_solid, linfield, integration, basis):
    """Galerkin patch test: the constant stress of a linear field applied as boundary traction
    (same edge quadrature), three dofs held to the exact values to remove rigid motion; the
    solution reproduces the linear field to round-off."""
    s = make_solid(integration=integration, basis=basis, jitter=0.35, seed=3)
    X = s.reference_positions
    g, G = linfield(X)
    m = s.material
    eps = 0.5 * (G + G.T)
    sig = m.lam * np.trace(eps) * np.eye(2) + 2 * m.mu * eps
    f = s.boundary_force(lambda p, n: n @ sig.T).ravel()
    K = s.linear_stiffness()
    fixed = np.array([0, 1, 2 * (s.n - 1) + 1])  # ux, uy of node 0 and uy of the last node
    free = np.setdiff1d(np.arange(2 * s.n), fixed)
    d = np.zeros(2 * s.n)
    d[fixed] = g.ravel()[fixed]
    d[free] = spla.spsolve(K[free][:, free].tocsc(), f[free] - K[free][:, fixed] @ d[fixed])
    err = np.max(np.abs(d - g.ravel())) / np.max(np.abs(g))
    assert err < 1e-11, err  # measured ≤ 1.2e-13 (docs/verification/rkpm.md)
    # the displacement field itself, Σ Ψ_I(x_J) d_I, is the linear field at the nodes
    u = s.interpolate(d.reshape(-1, 2))
    assert np.max(np.abs(u - g)) < 1e-11 * np.max(np.abs(g))


@pytest.mark.parametrize("integration", INTEGRATIONS)
@pytest.mark.parametrize("unknowns", ["nodal", "coefficients"])
def test_internal_force_of_linear_field_matches_traction(make_solid, linfield, integration,
                                                        unknowns):
    """The nonlinear force path (kinematics, material, Piola, assembly) on a small linear
    deformation balances the boundary traction of Hooke's stress up to finite-strain terms:
    the relative residual is O(|G|) and drops tenfold when the field is scaled by 1/10."""
    s = make_solid(integration=integration, jitter=0.3, seed=6, unknowns=unknowns)
    m = s.material
    res = []
    for scale in (1.0, 0.1):
        g, G = linfield(s.reference_positions)
        G = scale * G
        s.block.qa[0][...] = scale * g
        s.block.qa[1][...] = 0.0
        out = np.empty((s.n, 2))
        s.internal_force_into(0.0, 1e-6, out)
        eps = 0.5 * (G + G.T)
        sig = m.lam * np.trace(eps) * np.eye(2) + 2 * m.mu * eps
        f = s.to_unknowns(s.boundary_force(lambda p, n, sig=sig: n @ sig.T))
        res.append(np.max(np.abs(out + f)) / np.max(np.abs(f)))
    # |G| ≈ 2.5e-3: measured relative residuals 2.7e-3 and 2.7e-4
    assert res[0] < 2 * 2.5e-3
    assert res[0] / res[1] == pytest.approx(10.0, rel=0.05)
