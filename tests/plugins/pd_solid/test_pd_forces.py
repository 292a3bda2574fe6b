"""Internal forces: balance of linear and angular momentum, energy consistency of the force state
(TL force = −∂Ψ/∂y by finite differences), rigid rotation, and the core conformance suite."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.testing import SolidConformance
from blastfsi.plugins.pd_solid import kernels as K
from blastfsi.plugins.pd_solid import reference as R
from blastfsi.plugins.pd_solid.families import build_families

H = 1e-3                     # 1 mm spacing
LOWER, UPPER = (0.0, 0.0), (0.012, 0.008)
VARIANTS = {
    "sl": {},
    "sl_reference_kernel": {"kernel_frame": "reference"},
    "sl_circular_linear": {"support": "circular", "rk_order": 1},
    "tl": {"update": "total_lagrangian"},
    "pmb": {"model": "bond_based"},
}


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), variant=st.sampled_from(sorted(VARIANTS)),
       amp=st.floats(1e-4, 0.05))
def test_forces_balance_momentum_and_moment(pdh, seed, variant, amp):
    """Σ f = 0 and Σ x × f = 0 for random displacements, velocities and bond stresses."""
    rng = np.random.default_rng(seed)
    cloud = pdh.jittered_cloud(LOWER, UPPER, H, 0.3, seed)
    s = pdh.rectangle_solid(LOWER, UPPER, H, cloud=cloud, **VARIANTS[variant])
    if s.config.model != "bond_based":   # an arbitrary symmetric history stress, up to 1 GPa
        sig = rng.normal(scale=1e9, size=(s.fam.n_pairs, 3, 3))
        s.forces._hist_old["stress"][...] = 0.5 * (sig + np.transpose(sig, (0, 2, 1)))
    disp = amp * H * rng.normal(size=s.block.shape)
    s.block.qa[0][...] = disp
    s.block.qa[1][...] = disp / 1e-6
    f = np.zeros_like(disp)
    s.internal_force_into(0.0, 1e-7, f)
    x = s.reference_positions + disp
    scale = np.abs(f).sum()
    assert scale > 0
    # exact identities in exact arithmetic; 1e-12 of Σ|f| leaves room for summation rounding
    assert np.abs(f.sum(axis=0)).max() <= 1e-12 * scale
    moment = np.sum(x[:, 0] * f[:, 1] - x[:, 1] * f[:, 0])
    assert abs(moment) <= 1e-12 * scale * np.abs(x).max()


def _neo_hooke(F, lam, mu):
    """2D plane-strain neo-Hookean W(F) and P = ∂W/∂F (textbook form, not from the code)."""
    J = np.linalg.det(F)
    lnJ = np.log(J)
    W = 0.5 * mu * (np.einsum("pab,pab->p", F, F) - 2.0) - mu * lnJ + 0.5 * lam * lnJ ** 2
    Finv_T = np.transpose(np.linalg.inv(F), (0, 2, 1))
    P = mu * F + (lam * lnJ - mu)[:, None, None] * Finv_T
    return W, P


def _jittered_family(rng, n1, vol_spread, damaged_fraction, damage, mod):
    """A jittered n1 × n1 cloud of spacing H with its families, some bonds damaged, and the
    reference kernel weights, shape masses and RK weights from ``mod`` (kernels or twins):
    (X, vol, fam, bond damage, ω, m, φ)."""
    g = (np.arange(n1) + 0.5) * H
    X = np.array([(a, b) for a in g for b in g]) + rng.uniform(-0.3, 0.3, (n1 * n1, 2)) * H
    vol = H * H * (rng.uniform(1 - vol_spread, 1 + vol_spread, len(X)) if vol_spread
                   else np.ones(len(X)))
    fam = build_families(X, 2.5 * H, "rectangular")
    nd, n = fam.n_directed, len(X)
    dmg = np.where(rng.random(fam.n_pairs) < damaged_fraction, damage, 0.0)
    om0, om = np.empty(nd), np.empty(nd)
    mod.kernel_weights_into(X, fam.offsets, fam.neighbors, fam.pair_of, dmg, fam.delta, True,
                            om0, om)
    m = np.empty(n)
    mod.shape_mass_into(om0, vol, fam.offsets, fam.neighbors, m)
    phi, rank = np.empty((nd, 2)), np.empty(n, np.int64)
    mod.rk_gradient_weights_into(X, vol, fam.offsets, fam.neighbors, om, fam.delta, 2,
                                 np.full((n, 2), 1e-6 * fam.delta ** 2), phi, rank)
    return X, vol, fam, dmg, om, m, phi


def test_total_lagrangian_force_is_minus_energy_gradient():
    """Notes §c.4 [DERIVED]: f = −∂Ψ/∂y, Ψ = Σ_i V_i Σ_j (ω_ij/m_i) W(F_ij) V_j.

    Ψ is evaluated with the numpy twins, its gradient by central differences; the force comes from
    the numba kernel. A wrong ½(1/m_i + 1/m_k) factor or a missing projector fails this.
    """
    rng = np.random.default_rng(7)
    X, vol, fam, dmg, om, m, phi = _jittered_family(rng, 6, 0.1, 0.1, 0.5, R)  # some damaged
    n, npair = len(X), fam.n_pairs
    lam, mu = 1.0e9, 0.5e9  # Pa, arbitrary
    own = fam.owners()
    first = own < fam.neighbors
    pdir = np.empty(npair, np.int64)
    pdir[fam.pair_of[first]] = np.nonzero(first)[0]
    i, j = fam.pairs[:, 0], fam.pairs[:, 1]
    cp = vol[i] * vol[j] * om[pdir] * (1 / m[i] + 1 / m[j])

    def bond_F(y):
        fn = np.empty((n, 2, 2))
        R.nodal_gradient_into(y, vol, fam.offsets, fam.neighbors, phi, fn)
        fp = np.empty((npair, 2, 2))
        R.bond_gradient_into(y, X, fam.pairs, fn, fp)
        return fp

    def energy(y):
        W, _ = _neo_hooke(bond_F(y), lam, mu)
        return float(np.sum(cp * W))

    y = X @ np.array([[1.05, 0.02], [-0.03, 0.97]]).T + 2e-3 * H * rng.normal(size=X.shape)
    _, P = _neo_hooke(bond_F(y), lam, mu)
    f = np.empty((n, 2))
    K.bond_force_into(P, X, vol, fam.offsets, fam.neighbors, fam.pair_of, fam.reverse, om, m,
                      phi, fam.pairs, fam.pair_directions(), np.empty((fam.n_pairs, 6)),
                      np.empty((n, 2, 2)), f)
    eps = 1e-7 * H
    for k in rng.choice(n, 8, replace=False):
        for c in range(2):
            yp, ym = y.copy(), y.copy()
            yp[k, c] += eps
            ym[k, c] -= eps
            fd = -(energy(yp) - energy(ym)) / (2 * eps)
            # central differences: truncation O(eps²) plus rounding ~1e-16·Ψ/eps
            assert f[k, c] == pytest.approx(fd, rel=1e-5, abs=1e-6 * np.abs(f).max())


@pytest.mark.parametrize("variant", ["sl", "tl"])
def test_rigid_rotation_leaves_no_stress(pdh, variant):
    """A body rotated rigidly by 90° in 1000 steps keeps every bond stress below 1e-8·E.

    The end-of-step states are exact rotations; the α-level state is the integrator's linear
    interpolation between them. The step's rate is taken on the midpoint configuration
    (Hughes–Winget), where a rigid rotation's increment gradient is exactly skew."""
    from blastfsi.core.integrator import generalized_alpha_levels
    from blastfsi.plugins.materials.config import ElasticConfig
    from blastfsi.plugins.materials.model import HypoelasticMaterial

    mat = HypoelasticMaterial(ElasticConfig(**pdh.STEEL))
    s = pdh.rectangle_solid(LOWER, UPPER, H, material=mat, **VARIANTS[variant])
    X = s.reference_positions
    c = X.mean(axis=0)
    steps, dt = 1000, 1e-7
    omega = (np.pi / 2) / (steps * dt)
    af = generalized_alpha_levels(0.5, 3).alpha_f
    f = np.zeros_like(X)
    def rotated(th):
        Rm = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        return c + (X - c) @ Rm.T - X

    for k in range(steps):
        d0, d1 = rotated(omega * dt * k), rotated(omega * dt * (k + 1))
        # the integrator's α-level: d_α = d_n + α_f (d_{n+1} − d_n) (a chord, not a rotation)
        s.block.qa[0][...] = d0 + af * (d1 - d0)
        s.block.qa[1][...] = (d1 - d0) / dt
        s.internal_force_into(k * dt, dt, f)
        s.block.q[0][...] = d1    # the end-of-step state the solid commits
        s.accept_step((k + 1) * dt, dt)
    E = pdh.STEEL["youngs_modulus"]
    assert np.abs(s.forces._cauchy_old).max() <= 1e-8 * E
    assert np.abs(s.forces._hist_old["stress"]).max() <= 1e-8 * E
    assert np.abs(f).max() <= 1e-8 * E * H


def _conformance_solid(levels, **kw):

    from blastfsi.core.config import from_mapping
    from blastfsi.plugins.materials.config import ElasticConfig
    from blastfsi.plugins.materials.model import HypoelasticMaterial
    from blastfsi.plugins.pd_solid.config import PDSolidConfig
    from blastfsi.plugins.pd_solid.model import PDSolid

    cfg = from_mapping(PDSolidConfig, {"geometry": {"shape": "rectangle", "lower": [0, 0],
                                                    "upper": [0.01, 0.006], "spacing": H}, **kw})
    return PDSolid(cfg, HypoelasticMaterial(ElasticConfig(7800.0, 200e9, 0.3)), None, levels)


class TestConformanceSemiLagrangian(SolidConformance):
    def make(self, levels):
        return _conformance_solid(levels)


class TestConformanceTotalLagrangian(SolidConformance):
    def make(self, levels):
        return _conformance_solid(levels, update="total_lagrangian")


class TestConformanceBondBased(SolidConformance):
    def make(self, levels):
        return _conformance_solid(levels, model="bond_based", critical_stretch=0.01)


@pytest.mark.parametrize(("kw", "name"), [
    ({}, "SemiLagrangianForces"), ({"update": "total_lagrangian"}, "TotalLagrangianForces"),
    ({"model": "bond_based"}, "PMBForces")])
def test_the_force_model_is_chosen_once_from_model_and_update(kw, name):
    # config.model / config.update pick one force model at build (pd_solid/forces/__init__.py)
    assert type(_conformance_solid(GeneralizedAlpha().levels, **kw).forces).__name__ == name


def test_broken_bonds_carry_no_force_whatever_their_stress():
    """A broken bond's stress is never used (ω = 0): NaN there, as two debris points that meet
    produce (brittle fine strong run, step 1703), leaves every force as it is, bit for bit; a
    zero-length intact bond gives a finite force."""
    rng = np.random.default_rng(11)
    X, vol, fam, dmg, om, m, phi = _jittered_family(rng, 5, 0.0, 0.3, 1.0, K)  # 30 % broken
    n, npair = len(X), fam.n_pairs
    stress = rng.normal(scale=1e8, size=(npair, 2, 2))

    def force(s, x):
        out, work = np.empty((n, 2)), np.empty((n, 2, 2))
        K.bond_force_into(s, x, vol, fam.offsets, fam.neighbors, fam.pair_of, fam.reverse, om,
                          m, phi, fam.pairs, fam.pair_directions(), np.empty((npair, 6)), work,
                          out)
        return out

    reference = force(stress, X)
    broken = dmg == 1.0
    assert broken.any() and np.isfinite(reference).all()
    poisoned = stress.copy()
    poisoned[broken] = np.nan
    np.testing.assert_array_equal(force(poisoned, X), reference)
    # an intact bond whose two points meet: no direction, no ξ/|ξ|² term, but a finite force
    i, j = fam.pairs[np.flatnonzero(~broken)[0]]
    met = X.copy()
    met[j] = met[i]
    assert np.isfinite(force(stress, met)).all()
