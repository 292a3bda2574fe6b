"""The plugin conformance suite: contract tests every plugin of a kind must pass.

Use it from a plugin's own tests by subclassing the suite of its kind and saying how to build
one instance::

    from blastfsi.core.testing import MaterialConformance

    class TestMyMaterial(MaterialConformance):
        def make(self):
            return MyMaterial(density=1000.0, youngs_modulus=1e9, poisson_ratio=0.3)

pytest then collects every ``test_*`` method. blastfsi runs the same suites over every registered
component that offers an ``example`` config (``tests/core/test_conformance.py``), so a plugin
installed by entry point is covered without writing a test. The checks are physics-free
contracts: shapes, conservation that any discretisation must satisfy, objectivity, restart.
"""

from __future__ import annotations

import numpy as np

from .interfaces import BUDGET_QUANTITIES, BackgroundSolver, DamageModel, ForegroundSolid, Material
from .registry import check_implements


def _rotation_3(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class MaterialConformance:
    """Contract of :class:`~blastfsi.core.interfaces.Material` (2D plane strain)."""

    dim = 2

    def make(self) -> Material:
        raise NotImplementedError("define make() returning the material under test")

    def _step(self, mat, grad, dt, old):
        n = grad.shape[0]
        new = {k: v.copy() for k, v in old.items()}
        out = np.zeros((n, 3, 3))
        mat.update_stress_into(grad, dt, old, new, out)
        return new, out

    def test_interface(self):
        mat = self.make()
        check_implements(mat, Material, type(mat).__name__)
        assert mat.density > 0 and mat.youngs_modulus > 0 and -1 < mat.poisson_ratio < 0.5
        assert mat.wave_speed() > 0

    def test_history_layout(self):
        mat = self.make()
        hist = mat.initial_history(5)
        assert set(hist) == set(mat.history_layout())
        for name, shape in mat.history_layout().items():
            assert hist[name].shape == (5, *shape), name

    def test_zero_rate_keeps_zero_stress(self):
        mat = self.make()
        _, sigma = self._step(mat, np.zeros((3, self.dim, self.dim)), 1e-6, mat.initial_history(3))
        assert np.all(sigma == 0.0)

    def test_small_strain_is_hookean(self):
        # Hooke's law in plane strain, with the material's own E and ν (an independent formula).
        mat = self.make()
        e, nu = mat.youngs_modulus, mat.poisson_ratio
        lam, mu = e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))
        rate = np.array([[[1.0, 0.3], [0.3, -0.5]]])
        strain = 1e-7 * rate / rate.max()  # far below any yield strain of a structural metal
        dt = 1e-6
        _, sigma = self._step(mat, strain / dt, dt, mat.initial_history(1))
        eps = np.zeros((3, 3))
        eps[:2, :2] = strain[0]
        expected = lam * np.trace(eps) * np.eye(3) + 2 * mu * eps
        np.testing.assert_allclose(sigma[0], expected, rtol=1e-6, atol=1e-9 * e * 1e-7)

    def test_rigid_spin_leaves_unstressed_point_unstressed(self):
        mat = self.make()
        spin = np.array([[[0.0, -1.0], [1.0, 0.0]]]) * (np.pi / 2)  # 90° over unit time
        hist = mat.initial_history(1)
        dt = 1e-3
        for _ in range(1000):
            new, sigma = self._step(mat, spin, dt, hist)
            hist = new
        assert np.abs(sigma).max() < 1e-8 * mat.youngs_modulus


class DamageConformance:
    """Contract of :class:`~blastfsi.core.interfaces.DamageModel`."""

    def make(self) -> DamageModel:
        raise NotImplementedError("define make() returning the damage model under test")

    def history(self, n: int) -> dict:
        """History the model reads (override for models that need more than ``eqps``)."""
        return {"eqps": np.linspace(0.0, 2.0, n)}

    def test_interface(self):
        model = self.make()
        check_implements(model, DamageModel, type(model).__name__)

    def test_range_and_irreversibility(self):
        model = self.make()
        rng = np.random.default_rng(1)
        n = 64
        cauchy = rng.normal(scale=1e10, size=(n, 3, 3))
        cauchy = 0.5 * (cauchy + cauchy.transpose(0, 2, 1))
        old = rng.random(n)
        new = np.zeros(n)
        model.update_damage_into(cauchy, self.history(n), old, new)
        assert np.all((new >= old) & (new <= 1.0))

    def test_unloaded_point_stays_intact(self):
        model = self.make()
        n = 4
        new = np.ones(n)
        hist = {k: np.zeros_like(v) for k, v in self.history(n).items()}
        model.update_damage_into(np.zeros((n, 3, 3)), hist, np.zeros(n), new)
        assert np.all(new == 0.0)


class SolidConformance:
    """Contract of :class:`~blastfsi.core.interfaces.ForegroundSolid`."""

    def make(self) -> ForegroundSolid:
        raise NotImplementedError("define make() returning a small solid under test")

    def _force(self, solid, disp=None, vel=None, dt=1e-8):
        if disp is not None:
            solid.block.qa[0][...] = disp
        if vel is not None:
            solid.block.qa[1][...] = vel
        out = np.zeros(solid.block.shape)
        solid.internal_force_into(0.0, dt, out)
        return out

    def test_interface_and_shapes(self):
        s = self.make()
        check_implements(s, ForegroundSolid, type(s).__name__)
        n, d = s.block.shape
        assert s.block.order == 2 and d == s.dim
        assert s.reference_positions.shape == (n, d)
        assert s.volumes.shape == (n,) and np.all(s.volumes > 0)
        assert s.masses.shape == (n,) and np.all(s.masses > 0)
        assert s.spacing > 0 and s.youngs_modulus > 0
        assert s.damage().shape == (n,)
        lim = s.stable_dt()
        assert 0 < lim.dt < np.inf and lim.reason

    def test_rest_state_has_no_force(self):
        s = self.make()
        force = self._force(s, np.zeros(s.block.shape), np.zeros(s.block.shape))
        scale = s.youngs_modulus * s.spacing
        assert np.abs(force).max() <= 1e-10 * scale

    def test_rigid_translation_has_no_force(self):
        s = self.make()
        shift = np.tile([3e-4 * s.spacing, -2e-4 * s.spacing][: s.dim], (s.block.shape[0], 1))
        force = self._force(s, shift, shift / 1e-8)
        assert np.abs(force).max() <= 1e-8 * s.youngs_modulus * s.spacing

    def test_forces_sum_to_zero(self):
        s = self.make()
        rng = np.random.default_rng(2)
        disp = 1e-3 * s.spacing * rng.normal(size=s.block.shape)
        vel = disp / 1e-6
        force = self._force(s, disp, vel)
        scale = np.abs(force).sum()
        assert scale > 0
        assert np.abs(force.sum(axis=0)).max() <= 1e-10 * scale

    def test_rest_state_stores_no_energy(self):
        s = self.make()
        energy = s.strain_energy()      # NaN (the default) leaves the body out of the budget
        assert isinstance(energy, float)
        assert np.isnan(energy) or abs(energy) <= 1e-12 * s.youngs_modulus * s.volumes.sum()

    def test_state_roundtrip(self):
        s = self.make()
        rng = np.random.default_rng(3)
        s.block.q[1][...] = rng.normal(size=s.block.shape)
        state = {k: np.array(v, copy=True) for k, v in s.state_dict().items()}
        other = self.make()
        other.load_state_dict(state)
        for key, value in other.state_dict().items():
            assert np.array_equal(np.asarray(value), np.asarray(state[key]), equal_nan=True), key


class BackgroundConformance:
    """Contract of :class:`~blastfsi.core.interfaces.BackgroundSolver`."""

    def make(self) -> BackgroundSolver:
        raise NotImplementedError("define make() returning a small background solver under test")

    def _points(self, solver, n=50, seed=4):
        lo, hi = solver.bounds()
        rng = np.random.default_rng(seed)
        return lo + (hi - lo) * rng.random((n, len(lo)))

    def test_interface(self):
        s = self.make()
        check_implements(s, BackgroundSolver, type(s).__name__)
        assert s.block.order == 1
        assert len(s.velocity_components) == s.dim == len(s.momentum_rows)
        assert s.energy_row is None or (0 <= s.energy_row < s.block.shape[1]
                                        and s.energy_row not in s.momentum_rows)
        lim = s.stable_dt()
        assert 0 < lim.dt < np.inf and lim.reason

    def test_basis_partition_of_unity(self):
        s = self.make()
        pts = self._points(s)
        idx, val, grads, inside = s.basis_at(pts, gradients=True)
        assert inside.all()
        np.testing.assert_allclose(val.sum(axis=1), 1.0, atol=1e-13)
        np.testing.assert_allclose(grads.sum(axis=1), 0.0, atol=1e-9)
        assert idx.min() >= 0 and idx.max() < s.block.shape[0]

    def test_points_outside_are_flagged(self):
        s = self.make()
        lo, hi = s.bounds()
        pts = np.array([lo - 1.0, hi + 1.0])
        _, val, _, inside = s.basis_at(pts)
        assert not inside.any() and np.all(val == 0.0)

    def test_state_roundtrip(self):
        s = self.make()
        state = {k: np.array(v, copy=True) for k, v in s.state_dict().items()}
        other = self.make()
        other.load_state_dict(state)
        for key, value in other.state_dict().items():
            assert np.array_equal(np.asarray(value), np.asarray(state[key]), equal_nan=True), key

    def test_constrain_zeroes_the_fixed_rows(self):
        s = self.make()
        residual = np.ones(s.block.shape)
        s.constrain(residual)
        assert np.all(residual[s.block.fixed] == 0.0) and np.all(residual[~s.block.fixed] == 1.0)

    def test_boundary_rates_after_an_evaluation(self):
        s = self.make()
        for i in range(len(s.block.q)):
            s.block.qa[i][...] = s.block.q[i]
        s.residual_into(0.0, 1e-9)
        rates = s.boundary_rates()
        if rates is None:               # optional: the system's budget then has no boundary
            return
        assert rates.defect.shape == (len(BUDGET_QUANTITIES),)
        for side, rate in rates.sides.items():
            assert rate.shape == (len(BUDGET_QUANTITIES),) and np.all(np.isfinite(rate)), side


def omega_max(solid: ForegroundSolid, iters: int = 150, seed: int = 0) -> float:
    """Largest natural frequency ω_max [rad/s] of a solid at rest, d = 0.

    Power iteration on M⁻¹ ∂(−f)/∂d with central finite-difference Jacobian–vector products of
    the solid's own force; independent of any stable-dt formula, so tests check those against it.
    """
    rng = np.random.default_rng(seed)
    w = rng.normal(size=solid.block.shape)
    w /= np.linalg.norm(w)
    out = np.zeros_like(w)
    eps = 1e-6 * solid.spacing
    lam = 0.0
    for _ in range(iters):
        solid.block.qa[0][...] = eps * w
        solid.internal_force_into(0.0, 1e-8, out)
        fp = out.copy()
        solid.block.qa[0][...] = -eps * w
        solid.internal_force_into(0.0, 1e-8, out)
        aw = -(fp - out) / (2 * eps) / solid.masses[:, None]
        lam = float(np.vdot(w, aw))
        w = aw / np.linalg.norm(aw)
    solid.block.qa[0][...] = 0.0
    return float(np.sqrt(lam))


class CouplingConformance:
    """Contract of :class:`~blastfsi.core.interfaces.CouplingOperator`.

    Subclasses give ``make()`` (the coupling), ``make_background()`` (a small background whose
    initial state is uniform and at rest) and ``make_solid()`` (a small solid at rest inside it).
    """

    def make(self):
        raise NotImplementedError("define make() returning the coupling under test")

    def make_background(self) -> BackgroundSolver:
        raise NotImplementedError("define make_background() (uniform gas at rest)")

    def make_solid(self) -> ForegroundSolid:
        raise NotImplementedError("define make_solid() (a body at rest inside the background)")

    def _system(self):
        background, solid = self.make_background(), self.make_solid()
        return self.make().build_system(background, [solid]), background, solid

    def test_builds_a_system_with_the_background_block(self):
        from .interfaces import CouplingOperator, System

        coupling = self.make()
        check_implements(coupling, CouplingOperator, type(coupling).__name__)
        system, background, _ = self._system()
        check_implements(system, System, type(system).__name__)
        assert background.block in system.blocks
        limits = system.stable_dt()
        assert limits and all(lim.dt > 0 for lim in limits)

    def test_rest_state_has_zero_residual(self):
        system, background, solid = self._system()
        for block in system.blocks:
            for src, dst in zip(block.q, block.qa):
                dst[...] = src
        system.begin_step(0.0, 1e-8)
        system.evaluate(0.0, 1e-8)
        background.residual_into(0.0, 1e-8)
        fluid_alone = background.block.residual.copy()
        system.evaluate(0.0, 1e-8)
        scale = np.abs(fluid_alone).max() + 1.0
        assert np.abs(background.block.residual - fluid_alone).max() <= 1e-10 * scale
        for block in system.blocks:
            if block is not background.block:
                assert np.abs(block.residual).max() <= 1e-10 * solid.youngs_modulus * solid.spacing

    def test_state_roundtrip(self):
        system, _, _ = self._system()
        state = {k: np.array(v, copy=True) for k, v in system.state_dict().items()}
        other, _, _ = self._system()
        other.load_state_dict(state)
        for key, value in other.state_dict().items():
            assert np.array_equal(np.asarray(value), np.asarray(state[key]), equal_nan=True), key
