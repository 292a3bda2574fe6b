"""The rigid solid: blastfsi's solid contract, the projection, and closed-form motions."""

import numpy as np
import pytest
from blastfsi_rigid import kinematics as kin
from helpers import DISC, PLATE, STEEL, alone, pair_distances, rigid, run
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from blastfsi.core.errors import SceneError
from blastfsi.core.system import UncoupledSystem
from blastfsi.core.testing import SolidConformance


class TestRigidConformance(SolidConformance):
    """blastfsi's contract for every solid (shapes, zero force at rest, momentum, restart)."""

    def make(self, levels):
        return rigid(PLATE, levels=levels, initial_velocity=[1.0, -0.5],
                     initial_angular_velocity=3.0)


class TestRigidDiscConformance(SolidConformance):
    def make(self, levels):
        return rigid(DISC, levels=levels)


def test_mass_properties_of_the_plate_match_the_continuum():
    body = rigid(PLATE)
    # 6 mm × 4 mm plate of steel: M = ρ a b, I = M (a² + b²)/12 for the continuum; the cell-
    # centred cloud of 1 mm cells gives M (a² + b² − 2h²)/12 (each cell loses its own h²/12·2).
    a, b, h, rho = 0.006, 0.004, 0.001, 7850.0
    m = rho * a * b
    assert body.total_mass == pytest.approx(m, rel=1e-14)
    assert body.inertia == pytest.approx(m * (a * a + b * b - 2 * h * h) / 12, rel=1e-12)
    np.testing.assert_allclose(body.centre0, [a / 2, b / 2], rtol=1e-14)


fields = st.lists(st.floats(-1e3, 1e3), min_size=48, max_size=48)


@settings(max_examples=40, deadline=None)
@given(fields, st.floats(-10.0, 10.0), st.floats(-5.0, 5.0), st.floats(-5.0, 5.0))
def test_projection_is_identity_on_rigid_fields_and_keeps_momenta(values, w, vx, vy):
    body = rigid(PLATE)                     # 24 points → 48 values
    m, r, M, inertia = body.masses, body.arms, body.total_mass, body.inertia
    rigid_v = kin.rigid_field_into(np.array([vx, vy]), w, r, np.empty((24, 2)))
    mean, ang = kin.project(m, r, rigid_v, M, inertia)
    np.testing.assert_allclose(mean, [vx, vy], atol=1e-12 * (abs(w) * 0.004 + 5))
    assert ang == pytest.approx(w, abs=1e-12 * (abs(w) + 1e3 * (abs(vx) + abs(vy))))
    u = np.array(values).reshape(24, 2)
    pu = kin.rigid_field_into(*kin.project(m, r, u, M, inertia), r, np.empty((24, 2)))
    scale = np.abs(m[:, None] * u).sum() + 1e-300
    # linear and angular momentum of u are those of its projection (definition of P)
    np.testing.assert_allclose((m[:, None] * pu).sum(0), (m[:, None] * u).sum(0),
                               atol=1e-12 * scale)
    assert np.sum(m * kin.cross(r, pu)) == pytest.approx(np.sum(m * kin.cross(r, u)),
                                                         abs=1e-12 * scale * 0.004)
    # P is a projection: P(P u) = P u
    ppu = kin.rigid_field_into(*kin.project(m, r, pu, M, inertia), r, np.empty((24, 2)))
    np.testing.assert_allclose(ppu, pu, atol=1e-12 * np.abs(pu).max() + 1e-300)


@pytest.mark.parametrize("rho_inf, passes", [(0.5, 3), (0.0, 3), (1.0, 4)])
def test_free_spin_turns_by_omega_t(rho_inf, passes):
    w, vel = 40.0, (3.0, -2.0)                 # rad/s, m/s: a tumbling, drifting plate
    body = rigid(PLATE, rho_inf, initial_velocity=list(vel), initial_angular_velocity=w)
    x0 = body.positions().copy()
    dist0 = pair_distances(x0)
    dt, steps = 1e-4, 500                      # ω Δt = 4e-3 rad; 2 rad in all
    t = run(alone(body), dt, steps, rho_inf, passes)
    s = body.rigid_state()
    # no torque: α = 0 and θ_{n+1} = θ_n + Δt ω exactly; only round-off of 500 sums remains
    assert s["theta"] == pytest.approx(w * t, rel=1e-12)
    assert s["omega"] == pytest.approx(w, rel=1e-12)
    np.testing.assert_allclose(s["c"], np.array(vel) * t, rtol=1e-12)
    off = ~np.eye(len(x0), dtype=bool)
    rel = np.abs(pair_distances(body.positions()) - dist0)[off] / dist0[off]
    assert rel.max() < 1e-12
    # the points are where the exact rigid motion puts them
    c0, r0 = body.centre0, body.arms0
    ct, st_ = np.cos(w * t), np.sin(w * t)
    exact = c0 + np.array(vel) * t + r0 @ np.array([[ct, st_], [-st_, ct]])
    np.testing.assert_allclose(body.positions(), exact, atol=1e-12)


def test_uniform_body_force_is_free_fall():
    g = (0.0, -9.81)                            # m/s²
    body = rigid(DISC, body_force=list(g), initial_velocity=[1.0, 0.0])
    dt, steps = 1e-3, 200
    t = run(alone(body), dt, steps)
    s = body.rigid_state()
    # generalized-α is exact for a constant acceleration: c = v0 t + ½ g t², V = v0 + g t
    np.testing.assert_allclose(s["c"], [1.0 * t, 0.5 * g[1] * t * t], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(s["V"], [1.0, g[1] * t], rtol=1e-12, atol=1e-14)
    assert abs(s["theta"]) < 1e-15 and abs(s["omega"]) < 1e-12


class PointLoad(UncoupledSystem):
    """A solid alone plus a constant lab-frame force on one point (a non-rigid applied load,
    added to the residual after the solid's own force, as a coupling adds its drag)."""

    def __init__(self, body, point, force):
        super().__init__(body.levels, solids=[body])
        self.point, self.force = point, np.asarray(force, float)
        # consistent start: a(0) = P(M⁻¹ f), the rigid acceleration the load gives at rest
        f = np.zeros(body.block.shape)
        f[point] = self.force
        a, alpha = kin.project(body.masses, body.arms, f / body.masses[:, None],
                               body.total_mass, body.inertia)
        kin.rigid_field_into(a, alpha, body.arms, body.block.q[2])

    def evaluate(self, t, dt):
        tangents = super().evaluate(t, dt)
        self.solids[0].block.residual[self.point] -= self.force
        return tangents


def _newton_euler(body, point, force, t_end):
    """scipy reference of M c'' = F, I θ'' = (R(θ) r0_k) × F (rtol 1e-11)."""
    r0 = body.arms0[point]

    def rhs(_, y):
        th = y[2]
        r = np.array([np.cos(th) * r0[0] - np.sin(th) * r0[1],
                      np.sin(th) * r0[0] + np.cos(th) * r0[1]])
        torque = r[0] * force[1] - r[1] * force[0]
        return [y[3], y[4], y[5], force[0] / body.total_mass, force[1] / body.total_mass,
                torque / body.inertia]

    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(6), method="DOP853", rtol=1e-11, atol=1e-14)
    return sol.y[:, -1]


def test_off_centre_load_follows_newton_euler():
    """A corner load spins the plate up: the rigid DOFs converge to the Newton–Euler ODE."""
    force = (0.0, 40.0)                         # N/m on a 0.19 kg/m plate: ~1 rad in 5 ms
    errors = []
    for dt in (1e-4, 5e-5):
        body = rigid(PLATE)
        dist0 = pair_distances(body.positions())
        t = run(PointLoad(body, 0, force), dt, int(round(5e-3 / dt)))
        ref = _newton_euler(rigid(PLATE), 0, force, t)
        s = body.rigid_state()
        errors.append(abs(s["theta"] - ref[2]) / abs(ref[2]))
        # translation: exact (the centre is linear in the nodal state); 1e-15 m: round-off
        np.testing.assert_allclose(s["c"], ref[:2], rtol=1e-9, atol=1e-15)
        off = dist0 > 0
        assert (np.abs(pair_distances(body.positions()) - dist0)[off] / dist0[off]).max() < 1e-12
    rate = np.log2(errors[0] / errors[1])
    # measured: 5.2e-6 and 1.5e-6 (rate 1.82) with the α-level torque arm (model docstring,
    # item 4); 6.0e-4 and 2.7e-4 (rate 1.16) with the step-start arm alone
    assert errors[1] < 5e-6 and rate > 1.6, (errors, rate)


def test_damage_model_is_refused():
    from blastfsi_rigid.config import RigidConfig
    from blastfsi_rigid.model import RigidBody

    from blastfsi.core.config import from_mapping
    from blastfsi.plugins.materials.config import DuctileConfig
    from blastfsi.plugins.materials.model import DuctileDamage

    cfg = from_mapping(RigidConfig, {"geometry": PLATE})
    with pytest.raises(SceneError, match="cannot carry a damage model"):
        RigidBody(cfg, STEEL, DuctileDamage(DuctileConfig(eps_th=0.2, eps_cr=0.3)), None)


def test_unknown_key_answers_did_you_mean():
    from blastfsi_rigid.config import RigidConfig

    from blastfsi.core.config import from_mapping

    with pytest.raises(SceneError, match="initial_angular_velocity"):
        from_mapping(RigidConfig, {"geometry": PLATE, "initial_angular_velocty": 1.0}, "solid")


def test_restart_is_bit_identical():
    force = (5.0, 20.0)                         # N/m at a corner: translation and spin-up
    straight = rigid(PLATE, initial_angular_velocity=10.0)
    run(PointLoad(straight, 0, force), 1e-4, 20)
    first = rigid(PLATE, initial_angular_velocity=10.0)
    run(PointLoad(first, 0, force), 1e-4, 10)
    state = {k: np.array(v, copy=True) for k, v in first.state_dict().items()}
    resumed = rigid(PLATE)
    system = PointLoad(resumed, 0, force)       # (its consistent start is overwritten below)
    resumed.load_state_dict(state)
    run(system, 1e-4, 10)
    for key, value in straight.state_dict().items():
        assert np.array_equal(np.asarray(value), np.asarray(resumed.state_dict()[key])), key


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2 ** 32 - 1), st.floats(-50.0, 50.0))
def test_accept_step_makes_any_nodal_state_rigid_and_keeps_momenta(seed, w):
    body = rigid(DISC, initial_angular_velocity=w)
    rng = np.random.default_rng(seed)
    q0, q1, q2 = body.block.q
    for arr, scale in ((q0, 1e-5), (q1, 1.0), (q2, 1e3)):   # m, m/s, m/s²: non-rigid noise
        arr += scale * rng.normal(size=arr.shape)
    m = body.masses
    p_before = (m[:, None] * q1).sum(axis=0)
    l_before = np.sum(m * kin.cross(body.arms, q1))
    # dt = 0: the torque-arm correction (item 4 of the model docstring) then moves neither ω
    # nor θ, and what is left is the projection alone, which must keep both momenta
    body.accept_step(1e-4, 0.0)
    s = body.rigid_state()
    # exact rigid state: positions are the rotated reference about the moved centre
    r = body.positions() - (body.centre0 + s["c"])
    ct, st_ = np.cos(s["theta"]), np.sin(s["theta"])
    np.testing.assert_allclose(r, body.arms0 @ np.array([[ct, st_], [-st_, ct]]),
                               atol=1e-15)
    np.testing.assert_allclose(q1, kin.rigid_field_into(s["V"], s["omega"], body.arms,
                                                        np.empty_like(q1)), atol=1e-12)
    # the projection keeps linear momentum and angular momentum about the centre
    np.testing.assert_allclose((m[:, None] * q1).sum(axis=0), p_before,
                               atol=1e-13 * np.abs(m[:, None] * q1).sum())
    l_after = body.inertia * s["omega"]
    assert l_after == pytest.approx(l_before, abs=1e-12 * abs(l_before) + 1e-18)
