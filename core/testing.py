"""The plugin conformance suite: contract tests every plugin of a kind must pass.

It ships with blastfsi (``blastfsi.core.testing``; pytest is needed only to run it). A plugin
author needs one import and one test, as with scikit-learn's ``parametrize_with_checks``::

    from blastfsi.core.testing import parametrize_with_checks

    @parametrize_with_checks([("solid", "rigid"), ("gas", "stiffened")])
    def test_blastfsi_conformance(check):
        check()

Each named component is built from its ``example`` config through the registry (the installed
entry point, or ``plugin=`` for a source checkout), with built-in partners where its kind needs
them (an elastic material for a solid; a uniform IGA fluid and a PD body for a coupling), and
every check of its kind's suite becomes one test. To test an instance built by hand instead,
subclass the suite of its kind and say how to build one::

    from blastfsi.core.testing import MaterialConformance

    class TestMyMaterial(MaterialConformance):
        def make(self):
            return MyMaterial(density=1000.0, youngs_modulus=1e9, poisson_ratio=0.3)

blastfsi runs the same suites over every registered component that offers an ``example``
(``tests/core/test_conformance.py``), so a plugin installed by entry point is covered without a
test of its own. The checks are physics-free contracts (shapes, conservation that any
discretisation must satisfy, objectivity, restart) and, for gas models, thermodynamic
consistency: the table's derivatives are the complex-step derivatives of ``density`` and
``internal_energy``, so both must accept complex ``p`` and ``T`` (plain numpy arithmetic does).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable

import numpy as np

from .integrator import GeneralizedAlpha
from .interfaces import (
    BackgroundSolver,
    DamageModel,
    ForegroundSolid,
    Material,
    System,
    TimeIntegrator,
    budget_quantities,
)
from .levels import StepLevels
from .linalg import solve_lumped_into
from .registry import check_implements
from .simulation import build_background


def _rotation_3(theta: float) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _state_copy(component) -> dict:
    return {k: np.array(v, copy=True) for k, v in component.state_dict().items()}


def _refuses(load, state: dict, key: str, what: str) -> None:
    """``load(state)`` raises CheckpointError whose message names ``key`` and ``what``."""
    from .errors import CheckpointError

    try:
        load(state)
    except CheckpointError as err:
        assert repr(key) in str(err) and what in str(err), f"{what} of {key!r}: {err}"
        return
    raise AssertionError(f"load_state_dict accepted a state with a wrong {what} for {key!r} "
                         "(check it with blastfsi.core.state.load_state_into)")


def check_state_is_checked(load, state: dict, keys, missing: bool = True) -> None:
    """For every key: a missing entry (with ``missing``), a wrong shape and a wrong dtype are
    each a CheckpointError that names the key (:mod:`blastfsi.core.state`)."""
    for key in keys:
        value = np.asarray(state[key])
        if missing:
            _refuses(load, {k: v for k, v in state.items() if k != key}, key, "lacks")
        _refuses(load, state | {key: np.zeros((*value.shape, 2), value.dtype)}, key, "shape")
        other = np.float32 if value.dtype == np.float64 else np.float64
        _refuses(load, state | {key: value.astype(other)}, key, "dtype")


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
    """Contract of :class:`~blastfsi.core.interfaces.ForegroundSolid`.

    ``make(levels)`` builds the solid for an integrator's :class:`StepLevels`: the checks build
    it for the default generalized-α, and for :class:`CentralDifference`, a second integrator
    that advances it through the same interface (the solid must not assume generalized-α).
    """

    #: the levels of the integrator most checks build the solid for (the scene defaults)
    levels = GeneralizedAlpha().levels

    def make(self, levels: StepLevels) -> ForegroundSolid:
        raise NotImplementedError("define make(levels) returning a small solid under test, "
                                  "built for the integrator levels given")

    def _force(self, solid, disp=None, vel=None, dt=1e-8):
        if disp is not None:
            solid.block.qa[0][...] = disp
        if vel is not None:
            solid.block.qa[1][...] = vel
        out = np.zeros(solid.block.shape)
        solid.internal_force_into(0.0, dt, out)
        return out

    def test_interface_and_shapes(self):
        s = self.make(self.levels)
        check_implements(s, ForegroundSolid, type(s).__name__)
        assert s.levels == self.levels, "the solid must keep the levels it was built for"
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
        s = self.make(self.levels)
        force = self._force(s, np.zeros(s.block.shape), np.zeros(s.block.shape))
        scale = s.youngs_modulus * s.spacing
        assert np.abs(force).max() <= 1e-10 * scale

    def test_rigid_translation_has_no_force(self):
        s = self.make(self.levels)
        shift = np.tile(np.array([3e-4, -2e-4, 1e-4][: s.dim]) * s.spacing,
                        (s.block.shape[0], 1))
        force = self._force(s, shift, shift / 1e-8)
        assert np.abs(force).max() <= 1e-8 * s.youngs_modulus * s.spacing

    def test_forces_sum_to_zero(self):
        s = self.make(self.levels)
        rng = np.random.default_rng(2)
        disp = 1e-3 * s.spacing * rng.normal(size=s.block.shape)
        vel = disp / 1e-6
        force = self._force(s, disp, vel)
        scale = np.abs(force).sum()
        assert scale > 0
        assert np.abs(force.sum(axis=0)).max() <= 1e-10 * scale

    def test_rest_state_stores_no_energy(self):
        s = self.make(self.levels)
        energy = s.strain_energy()      # NaN (the default) leaves the body out of the budget
        assert isinstance(energy, float)
        assert np.isnan(energy) or abs(energy) <= 1e-12 * s.youngs_modulus * s.volumes.sum()

    def test_state_roundtrip(self):
        s = self.make(self.levels)
        rng = np.random.default_rng(3)
        s.block.q[1][...] = rng.normal(size=s.block.shape)
        state = {k: np.array(v, copy=True) for k, v in s.state_dict().items()}
        other = self.make(self.levels)
        other.load_state_dict(state)
        for key, value in other.state_dict().items():
            assert np.array_equal(np.asarray(value), np.asarray(state[key]), equal_nan=True), key

    def test_state_checks_keys_shapes_and_dtypes(self):
        levels = GeneralizedAlpha().levels
        state = _state_copy(self.make(levels))
        check_state_is_checked(self.make(levels).load_state_dict, state, state)

    def _free_vibration(self, integrator: TimeIntegrator, dt: float, steps: int) -> np.ndarray:
        """Displacement (n, d) after ``steps`` steps of ``dt`` from rest with a smooth initial
        velocity of strain rate ~1e-6 c/L (small strain: the linear regime of any material)."""
        from .system import UncoupledSystem

        s = self.make(integrator.levels)
        x = s.reference_positions
        lo, hi = x.min(axis=0), x.max(axis=0)
        xi = (x - lo) / (hi - lo)
        wave = np.sqrt(s.youngs_modulus * s.volumes.sum() / s.masses.sum())   # √(E/ρ) [m/s]
        s.block.q[1][...] = 1e-6 * wave * np.sin(np.pi * xi)
        system = UncoupledSystem(integrator.levels, solids=[s])
        for k in range(steps):
            integrator.step(system, k * dt, dt)
        return s.block.q[0].copy()

    def test_second_integrator_agrees_to_second_order(self):
        # The same body under central difference and under generalized-α, both second order:
        # their difference must fall like Δt² (halving Δt: a quarter). A solid that evaluates
        # its force at a generalized-α level of its own instead of its levels' lags under
        # central difference and agrees only to first order (a half; one such solid fails in
        # tests/core/test_second_integrator.py).
        cd, ga = CentralDifference(), GeneralizedAlpha()
        dt = 0.25 * min(self.make(cd.levels).stable_dt().dt, self.make(ga.levels).stable_dt().dt)
        errors = []
        for k in (1, 2):
            d_cd = self._free_vibration(cd, dt / k, 40 * k)
            d_ga = self._free_vibration(ga, dt / k, 40 * k)
            scale = np.abs(d_ga).max()
            assert scale > 0
            errors.append(np.abs(d_cd - d_ga).max() / scale)
        assert errors[0] < 0.05, errors       # both resolve the motion (40 steps of Δt)
        # order ≥ 1.5 (0.25 for order 2), or agreement to round-off (a motion both integrate
        # exactly, such as a rigid body's)
        assert errors[1] < max(0.35 * errors[0], 1e-12), errors

    def test_rigid_translation_is_exact_under_central_difference(self):
        # a uniform velocity strains nothing: central difference moves every point by v t
        # exactly (to the round-off of summing the steps)
        s = self.make(CentralDifference.levels)
        if np.any(self._force(s, np.zeros(s.block.shape), np.zeros(s.block.shape)) != 0.0):
            return              # a body force: the translation is not free
        from .system import UncoupledSystem

        v = np.array([2.0, -1.0, 0.5][: s.dim]) * 1e-3 * s.spacing / s.stable_dt().dt
        s.block.q[1][...] = v
        system, dt = UncoupledSystem(s.levels, solids=[s]), 0.5 * s.stable_dt().dt
        for k in range(20):
            CentralDifference().step(system, k * dt, dt)
        expected = np.broadcast_to(v * 20 * dt, s.block.shape)
        np.testing.assert_allclose(s.block.q[0], expected, rtol=1e-12, atol=0)
        np.testing.assert_allclose(s.block.q[1], np.broadcast_to(v, s.block.shape), rtol=1e-12)


class CentralDifference(TimeIntegrator):
    """Explicit central difference (velocity Verlet) for systems of order-2 blocks: a second,
    test-only integrator, written against the :class:`System` interface alone.

    d_{n+1} = d_n + Δt v_n + ½Δt² a_n, v_{n+½} = v_n + ½Δt a_n; one evaluation at the end of the
    step (α_m = α_f = 1) gives a_{n+1} = −R/M with the state at t_{n+1} and a zero acceleration
    in ``qa[2]``; v_{n+1} = v_{n+½} + ½Δt a_{n+1} (γ = ½, β = 0). Second order, symplectic,
    stable for ω Δt ≤ 2 (Hughes, *The Finite Element Method*, §9.1.3).
    """

    levels = StepLevels(alpha_m=1.0, alpha_f=1.0, gamma=0.5, beta=0.0, passes=1,
                        label="central difference (test-only)",
                        oscillator_limit=lambda: 2.0)   # the closed form quoted above

    def __init__(self):
        self._delta: dict[str, np.ndarray] = {}

    def step(self, system: System, t: float, dt: float) -> None:
        system.begin_step(t, dt)
        for b in system.blocks:
            if b.order != 2:
                raise TypeError(f"central difference advances order-2 blocks, not {b.name!r}")
            b.q[0] += dt * b.q[1] + 0.5 * dt * dt * b.q[2]
            b.q[1] += 0.5 * dt * b.q[2]
            b.q[2][...] = 0.0
            for q, qa in zip(b.q, b.qa):
                np.copyto(qa, q)
        tangents = system.evaluate(t + dt, dt)
        for b in system.blocks:
            delta = self._delta.setdefault(b.name, np.empty(b.shape))
            solve_lumped_into(b, tangents[b.name], dt, self.levels, delta)
            b.q[2] += delta
            b.q[1] += 0.5 * dt * delta
        system.after_pass(t + dt, dt)
        system.accept_step(t + dt, dt)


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
        assert isinstance(s.levels, StepLevels)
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

    def test_state_checks_keys_shapes_and_dtypes(self):
        state = _state_copy(self.make())
        check_state_is_checked(self.make().load_state_dict, state, state)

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
        n = len(budget_quantities(s.dim))
        assert rates.defect.shape == (n,)
        for side, rate in rates.sides.items():
            assert rate.shape == (n,) and np.all(np.isfinite(rate)), side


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

    def test_state_checks_shapes_and_dtypes(self):
        # the coupling's own entries (its participants check theirs); some keys are optional
        # for checkpoints older than them, so a missing one is not always an error
        state = _state_copy(self._system()[0])
        keys = [k for k in state if k.startswith("coupling/")]
        check_state_is_checked(self._system()[0].load_state_dict, state, keys, missing=False)


class GasConformance:
    """Contract of a gas model (``blastfsi.core.interfaces.GasModel``): its table of
    :meth:`thermo_into` agrees with its point functions, the derivatives with complex-step
    derivatives of ``density`` and ``internal_energy``, the sound speed with the isentropic
    derivative c² = (∂p/∂ρ)_s of the same two functions, and ``pT_from_rho_e`` inverts them."""

    def make(self):
        raise NotImplementedError("define make() returning the gas model under test")

    def states(self) -> tuple[np.ndarray, np.ndarray]:
        """(p [Pa], T [K]) where the model is checked; override for a narrower range."""
        p = np.geomspace(1e4, 1e8, 5)
        T = np.array([200.0, 300.0, 800.0, 2000.0, 4000.0])
        return np.repeat(p, T.size), np.tile(T, p.size)

    def _table(self, gas, p, T):
        from .interfaces import N_THERMO

        out = np.full((p.size, N_THERMO), np.nan)
        gas.thermo_into(p, T, out)
        return out

    @staticmethod
    def _complex_step(func, p, T):
        """(∂f/∂p, ∂f/∂T) of ``func(p, T)`` by complex step (exact to round-off)."""
        hp, hT = 1e-30 * np.abs(p), 1e-30 * np.abs(T)
        try:
            dp = np.imag(func(p + 1j * hp, T.astype(complex))) / hp
            dT = np.imag(func(p.astype(complex), T + 1j * hT)) / hT
        except TypeError as err:
            raise AssertionError("density and internal_energy must accept complex p and T "
                                 f"(complex-step derivatives): {err}") from None
        if not (np.any(dp != 0.0) or np.any(dT != 0.0)):
            raise AssertionError("density and internal_energy drop the imaginary part of "
                                 "complex input (no math.* or float() on p, T)")
        return dp, dT

    def test_interface(self):
        from .interfaces import GasModel

        gas = self.make()
        check_implements(gas, GasModel, type(gas).__name__)
        assert isinstance(gas.describe(), str) and gas.describe()

    def test_table_matches_the_point_functions(self):
        from . import interfaces as K

        gas = self.make()
        p, T = self.states()
        table = self._table(gas, p, T)
        assert np.all(np.isfinite(table)), "thermo_into left entries unset or not finite"
        for col, func in ((K.RHO, gas.density), (K.E_INT, gas.internal_energy),
                          (K.C_SOUND, gas.sound_speed)):
            np.testing.assert_allclose(table[:, col], func(p, T), rtol=1e-12,
                                       err_msg=func.__name__)
        assert np.all(table[:, K.RHO] > 0) and np.all(table[:, K.C_SOUND] > 0)

    def test_table_derivatives_are_complex_step_derivatives(self):
        from . import interfaces as K

        gas = self.make()
        p, T = self.states()
        table = self._table(gas, p, T)
        rho_p, rho_T = self._complex_step(gas.density, p, T)
        e_p, e_T = self._complex_step(gas.internal_energy, p, T)
        rho, e = gas.density(p, T), gas.internal_energy(p, T)
        # (ρe)_x = ρ_x e + ρ e_x; the scale of each entry is the size of its terms (the two
        # cancel for an ideal gas's (ρe)_T), and 1e-10 leaves room for a model's own algebra
        for col, ref, scale in ((K.RHO_P, rho_p, np.abs(rho_p)), (K.RHO_T, rho_T, np.abs(rho_T)),
                                (K.RHOE_P, rho_p * e + rho * e_p,
                                 np.abs(rho_p * e) + np.abs(rho * e_p)),
                                (K.RHOE_T, rho_T * e + rho * e_T,
                                 np.abs(rho_T * e) + np.abs(rho * e_T))):
            err = np.abs(table[:, col] - ref) / np.maximum(scale, 1e-300)
            assert err.max() <= 1e-10, (col, err.max())

    def test_sound_speed_is_the_isentropic_derivative(self):
        # de = p/ρ² dρ at constant entropy; with ρ(p, T), e(p, T) this gives dT/dp|s and
        # 1/c² = dρ/dp|s = ρ_p + ρ_T dT/dp|s (any simple compressible substance)
        gas = self.make()
        p, T = self.states()
        rho = gas.density(p, T)
        rho_p, rho_T = self._complex_step(gas.density, p, T)
        e_p, e_T = self._complex_step(gas.internal_energy, p, T)
        k = p / rho ** 2
        dT_dp = (k * rho_p - e_p) / (e_T - k * rho_T)
        c = 1.0 / np.sqrt(rho_p + rho_T * dT_dp)
        np.testing.assert_allclose(gas.sound_speed(p, T), c, rtol=1e-9)

    def test_inverse_map(self):
        gas = self.make()
        p, T = self.states()
        p2, T2 = gas.pT_from_rho_e(gas.density(p, T), gas.internal_energy(p, T))
        np.testing.assert_allclose(p2, p, rtol=1e-9)
        np.testing.assert_allclose(T2, T, rtol=1e-9)


#: the suite of each component kind
SUITES = {"material": MaterialConformance, "damage": DamageConformance,
          "solid": SolidConformance, "background": BackgroundConformance,
          "coupling": CouplingConformance, "gas": GasConformance}


def check_names(kind: str) -> list[str]:
    return sorted(n for n in dir(SUITES[kind]) if n.startswith("test_"))


class _Parts:
    """Builds a component from its example config, and the built-in partners its kind needs."""

    def __init__(self, registry):
        self.reg = registry
        self.levels = SolidConformance.levels

    def config(self, kind: str, name: str):
        from .config import from_mapping

        comp = self.reg.get(kind, name)
        if comp.example is None:
            raise AssertionError(f"{kind} {name!r} offers no example config: give its "
                                 "Component example=lambda: {...} (a small valid scene table)")
        cfg = comp.example()
        return from_mapping(comp.config, cfg, name) if isinstance(cfg, dict) else cfg

    def build(self, kind: str, name: str, config=None, *args):
        return self.reg.build(kind, name, config or self.config(kind, name), *args)

    def suite(self, kind: str, name: str):
        suite = SUITES[kind]()
        if kind in ("material", "damage", "gas"):
            suite.make = lambda: self.build(kind, name)
        elif kind == "background":
            suite.make = lambda: build_background(name, self.config(kind, name), self.levels,
                                                  self.reg)
        elif kind == "solid":
            suite.make = lambda levels: self.build(kind, name, None, self.elastic(), None, levels)
        else:
            suite.make = lambda: self.build(kind, name, None, self.levels)
            suite.make_background = self.still_fluid
            needs_damage = getattr(self.config(kind, name), "requires_damage", False)
            suite.make_solid = lambda: self.body(needs_damage)
        return suite

    def elastic(self):
        return self.build("material", "elastic")

    def still_fluid(self):
        """The IGA fluid's example without its charge: uniform gas at rest."""
        import attrs

        cfg = self.config("background", "iga_fluid")
        return build_background("iga_fluid", attrs.evolve(cfg, regions=()), self.levels, self.reg)

    def body(self, damaged: bool):
        damage = self.build("damage", "brittle") if damaged else None
        solid = self.build("solid", "pd", None, self.elastic(), damage, self.levels)
        solid.block.name = "body"
        return solid


def _registry_with(plugin):
    from .registry import Registry, get_registry

    if plugin is None:
        return get_registry()
    module = importlib.import_module(plugin) if isinstance(plugin, str) else plugin
    reg = Registry()
    reg.load_entry_points()
    if not reg.pm.is_registered(module):    # a source checkout: not installed by entry point
        reg.register(module, name=getattr(module, "__name__", None))
    return reg


def component_checks(components: Iterable[tuple[str, str]], plugin=None, registry=None
                     ) -> list[tuple[str, Callable[[], None]]]:
    """(id, check) for every check of every ``(kind, name)``; each check builds what it needs."""
    reg = registry or _registry_with(plugin)
    parts = _Parts(reg)
    out = []
    for kind, name in components:
        reg.get(kind, name)                      # an unknown name fails here, with the known ones
        for check in check_names(kind):
            def run(kind=kind, name=name, check=check):
                getattr(parts.suite(kind, name), check)()
            run.__name__ = check
            out.append((f"{kind}-{name}-{check}", run))
    return out


def parametrize_with_checks(components: Iterable[tuple[str, str]], plugin=None, registry=None):
    """A pytest decorator: one test per conformance check of each ``(kind, name)`` component.

    ``plugin`` (a module or its dotted name) is registered for a source checkout that is not
    installed; an installed plugin is found through its entry point without it. The decorated
    test takes one argument, ``check``, and calls it.
    """
    import pytest

    checks = component_checks(components, plugin, registry)
    return pytest.mark.parametrize("check", [c for _, c in checks], ids=[i for i, _ in checks])
