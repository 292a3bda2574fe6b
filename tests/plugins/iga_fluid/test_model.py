"""IGAFluid as a whole: free stream, symmetry, conservation, boundaries, checks, outputs,
restart."""

import math

import meshio
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blastfsi.core.config import from_mapping
from blastfsi.core.errors import CheckpointError, InstabilityError, SceneError
from blastfsi.core.integrator import GeneralizedAlpha, NonFiniteIncrement
from blastfsi.core.registry import get_registry
from blastfsi.core.simulation import build_background
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.iga_fluid.config import (
    Boundaries,
    GasState,
    IGAFluidConfig,
    Region,
    Stabilization,
)
from blastfsi.plugins.iga_fluid.gas import IdealGas
from blastfsi.plugins.iga_fluid.initial import conservative
from blastfsi.plugins.iga_fluid.model import IGAFluid

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

AIR = IdealGas()                                        # γ = 1.4, R = 287.05 (SCENES.md)
SLIP = Boundaries("slip", "slip", "slip", "slip")


def run(fluid, steps, passes=3):
    integ = GeneralizedAlpha(rho_inf=0.5, passes=passes)
    system = UncoupledSystem(fluid.levels, background=fluid)
    t = 0.0
    for n in range(steps):
        dt = fluid.stable_dt().dt
        try:
            integ.step(system, t, dt)
        except NonFiniteIncrement:  # as Simulation.advance: the check names where it started
            fluid.check(n + 1, t + dt, dt)
            raise
        t += dt
        fluid.check(n + 1, t, dt)
    return t


FREE_STREAM = [
    # (name, ambient velocity, boundaries, stabilization, NURBS weights, tolerance)
    ("flow-outflow", (120.0, -40.0), Boundaries(), Stabilization(), False, 1e-10),
    ("flow-farfield", (120.0, -40.0), Boundaries("farfield", "farfield", "farfield", "farfield"),
     Stabilization(), True, 1e-13),
    ("flow-farfield-no-dc", (120.0, -40.0),
     Boundaries("farfield", "farfield", "farfield", "farfield"), Stabilization(dc="none"),
     False, 1e-14),
    ("rest-slip-box", (0.0, 0.0), SLIP, Stabilization(), True, 1e-13),
    # the bound-preserving limiter on (issue 15): a uniform state never leaves its bounds
    ("flow-outflow-limiter", (120.0, -40.0), Boundaries(), Stabilization(limiter=True), False,
     1e-10),
    ("flow-farfield-limiter", (120.0, -40.0),
     Boundaries("farfield", "farfield", "farfield", "farfield"), Stabilization(limiter=True),
     True, 1e-13),
]


@pytest.mark.parametrize("name, u, bnd, stab, nurbs, tol", FREE_STREAM,
                         ids=[c[0] for c in FREE_STREAM])
def test_free_stream_stays_uniform_for_1000_steps(name, u, bnd, stab, nurbs, tol):
    p = 2
    w = tuple(np.random.default_rng(0).uniform(0.8, 1.25, (6 + p) * (5 + p))) if nurbs else None
    cfg = IGAFluidConfig(upper=(0.6, 0.5), elements=(6, 5), degree=p, weights=w,
                         ambient=GasState(p=1e5, T=300.0, u=u), boundaries=bnd,
                         stabilization=stab)
    f = build_background("iga_fluid", cfg, LEVELS)
    y0 = f.block.q[0].copy()
    run(f, 1000)
    c = math.sqrt(1.4 * 287.05 * 300.0)
    scale = np.array([1e5, c, c, 300.0])                # p, sound speed, T of the state
    drift = np.abs(f.block.q[0] - y0).max(axis=0) / scale
    # tolerances: round-off accumulated over 1000 steps x 3 passes. "outflow" lets gas in
    # through a side with no data; its perturbations grow until YZβ (which switches on at
    # 1e-12 relative jumps) damps them, so it saturates at ~1e-11 (measured 5e-12; without DC
    # it grows ~1.4 % per step, docs/verification/fluid.md §2). farfield: measured 3e-16.
    assert drift.max() <= tol, drift
    if stab.limiter:
        assert f.limited_points == 0           # inside its bounds: left alone, bit for bit


def _blast(n=(8, 8), degree=2, bnd=SLIP, **kw):
    cfg = IGAFluidConfig(upper=(0.2, 0.2), elements=n, degree=degree, boundaries=bnd,
                         regions=(Region(shape="disc", center=(0.1, 0.1), radius=0.03, p=1e7,
                                         T=2000.0),), **kw)
    return build_background("iga_fluid", cfg, LEVELS)


@pytest.mark.parametrize("limiter", [False, True])
def test_centred_blast_in_a_box_is_symmetric(limiter):
    # with the limiter: it acts in this 100:1 blast from step 9; before the restoration's rule
    # was mended, a row an ulp outside its bound was left out and the net lost its mirror
    # symmetry by 5e-3 of the scale (docs/verification/fluid.md §5)
    f = _blast(stabilization=Stabilization(limiter=limiter))
    run(f, 60)
    assert (f.limited_points > 0) == limiter
    # mirror symmetry x -> 0.2 - x of the control net (A = ix + nbx iy)
    nb = f.space.nbx
    y = f.block.q[0].reshape(nb, nb, 4)
    mirror = y[:, ::-1]
    scale = np.abs(y).max(axis=(0, 1))
    np.testing.assert_allclose(y[..., [0, 2, 3]], mirror[..., [0, 2, 3]], rtol=0,
                               atol=1e-10 * scale[[0, 2, 3]].max())
    np.testing.assert_allclose(y[..., 1], -mirror[..., 1], rtol=0, atol=1e-10 * scale[1])
    # and under the diagonal swap x <-> y
    swap = y.transpose(1, 0, 2)
    np.testing.assert_allclose(y[..., 0], swap[..., 0], rtol=0, atol=1e-10 * scale[0])
    np.testing.assert_allclose(y[..., 1], swap[..., 2], rtol=0, atol=1e-10 * scale[1])
    m = f.integrals()
    assert abs(m["momentum_x"]) + abs(m["momentum_y"]) <= 1e-10 * math.sqrt(m["mass"]
                                                                            * m["energy"])


def _mass_drift(cfl=0.5, passes=3, inertia="conservative", t_end=1e-4, pressure=1e7):
    f = build_background("iga_fluid", IGAFluidConfig(
        upper=(0.2, 0.2), elements=(8, 8), boundaries=SLIP, cfl=cfl, inertia=inertia,
        regions=(Region(shape="disc", center=(0.1, 0.1), radius=0.03, p=pressure, T=2000.0),)),
        LEVELS)
    m0 = f.integrals()["mass"]
    system = UncoupledSystem(LEVELS, background=f)
    integ = GeneralizedAlpha(passes=passes)
    t = 0.0
    while t < t_end * (1 - 1e-12):
        dt = min(f.stable_dt().dt, t_end - t)
        integ.step(system, t, dt)
        t += dt
    return f.integrals()["mass"] / m0 - 1.0


def test_mass_drift_in_a_closed_box():
    """Space conserves (Σ_A ∇N_A = 0 for SUPG and DC, u·n = 0 on the walls). In time, the
    quasi-linear inertia ∫N A0(Y) Ẏ is not a time difference of ∫ρ(Y) (measured drift 1.8e-2
    at CFL 0.5 for this 100:1 blast); the conservative inertia (generalized-α rate of U) is,
    up to the unconverged corrector: measured 2.6e-3 with 3 passes, 1.0e-3 with 8."""
    quasi = _mass_drift(inertia="quasi_linear")
    cons3 = _mass_drift()
    cons8 = _mass_drift(passes=8)
    assert abs(cons3) < abs(quasi) / 4
    assert abs(cons8) < abs(cons3) / 2                 # the rest is the corrector
    assert abs(cons3) < 5e-3
    assert abs(_mass_drift(pressure=2e5)) < 2e-5       # weak blast: measured -7.4e-6


def test_slip_walls_hold_normal_velocity_and_zero_rows():
    f = _blast()
    run(f, 20)
    fixed = f.block.fixed
    assert fixed[:, 1].sum() == 2 * f.space.nby and fixed[:, 2].sum() == 2 * f.space.nbx
    assert np.all(f.block.q[0][fixed] == 0.0)            # imposed strongly, never moved
    f.residual_into(0.0, 1e-7)
    assert np.all(f.block.residual[fixed] == 0.0)
    # the wall's normal velocity is zero along the whole side (open knots: boundary values
    # are the boundary control points')
    ys = np.linspace(0, 0.2, 13)
    assert np.all(f.probe("u1", np.column_stack([np.zeros(13), ys])) == 0.0)


def test_point_residual_at_quadrature_points_equals_galerkin_residual():
    f = _blast(n=(5, 4), stabilization=Stabilization(tau="none", dc="none"), mu=1.8e-5,
               kappa=0.025, inertia="quasi_linear")     # point residual: A0 Ẏ inertia
    rng = np.random.default_rng(1)
    f.block.qa[0][:] = f.block.q[0] * (1 + 0.05 * rng.random(f.block.shape))
    f.block.qa[0][f.block.fixed] = 0.0
    f.block.qa[1][:] = rng.normal(size=f.block.shape) * [1e8, 1e3, 1e3, 1e4]
    f.residual_into(0.0, 1e-7)
    full = f.block.residual.copy()
    pts = f.space.quadrature_points(3)
    w = np.tile(f.space.quadrature_weights(3), 20)
    out_r = np.zeros_like(full)
    out_m = np.zeros((f.n_ctrl, 4, 4))
    f.point_residual_into(pts, w, out_r, out_m)
    scale = np.abs(full).max(axis=0)
    assert np.all(np.abs(out_r - full) <= 1e-11 * scale)
    np.testing.assert_allclose(out_m, f._mass, rtol=1e-12, atol=1e-14 * np.abs(f._mass).max())


def test_tangent_is_lumped_mass_of_a0():
    """Σ_A M_A = ∫ A0 dΩ; for a uniform state at rest that is A0 × area."""
    f = build_background("iga_fluid", IGAFluidConfig(upper=(0.3, 0.2), elements=(3, 2)), LEVELS)
    tan = f.residual_into(0.0, 1e-6)
    assert tan.by_order[0] is None and tan.by_order[1].shape == (f.n_ctrl, 4, 4)
    amb = f.config.ambient
    rho = amb.p / (287.05 * amb.T)
    cv = 287.05 / 0.4
    a0 = np.array([[rho / amb.p, 0, 0, -rho / amb.T], [0, rho, 0, 0], [0, 0, rho, 0],
                   [cv / 287.05, 0, 0, 0]])              # notes §a.2 at rest
    np.testing.assert_allclose(tan.by_order[1].sum(axis=0), a0 * 0.06, rtol=1e-13,
                               atol=1e-13 * np.abs(a0).max() * 0.06)
    # a uniform state at rest has no residual beyond round-off of Σ_A ∇N_A Y = Y Σ_A ∇N_A:
    # compare each row with what a unit relative gradient over h = 0.1 m would give:
    # mass ρ c h, momentum p h, energy ρe c h (c = 340 m/s)
    scale = np.array([rho * 340 * 0.1, amb.p * 0.1, amb.p * 0.1, amb.p / 0.4 * 340 * 0.1])
    assert np.all(np.abs(f.block.residual) <= 1e-14 * scale)


def test_stable_dt_is_cfl_h_over_max_wave_speed():
    cfg = IGAFluidConfig(upper=(0.4, 0.2), elements=(8, 5), cfl=0.4,
                         ambient=GasState(p=2e5, T=400.0, u=(30.0, 40.0)))
    f = build_background("iga_fluid", cfg, LEVELS)
    lim = f.stable_dt()
    c = math.sqrt(1.4 * 287.05 * 400.0)
    assert lim.dt == pytest.approx(0.4 * 0.04 / (50.0 + c), rel=1e-13)   # h = min(0.05, 0.04)
    assert "CFL" in lim.reason


def test_integrals_of_a_uniform_state():
    cfg = IGAFluidConfig(upper=(0.4, 0.2), elements=(4, 3),
                         ambient=GasState(p=2e5, T=400.0, u=(30.0, -40.0)))
    out = build_background("iga_fluid", cfg, LEVELS).integrals()
    rho = 2e5 / (287.05 * 400.0)
    area = 0.08
    e = 287.05 / 0.4 * 400.0 + 0.5 * 2500.0
    assert out["mass"] == pytest.approx(rho * area, rel=1e-13)
    assert out["momentum_x"] == pytest.approx(rho * 30.0 * area, rel=1e-13)
    assert out["momentum_y"] == pytest.approx(-rho * 40.0 * area, rel=1e-13)
    assert out["energy"] == pytest.approx(rho * e * area, rel=1e-13)


@settings(max_examples=25, deadline=None)
@given(ratio=st.floats(1.0, 1e4), tratio=st.floats(0.05, 20.0), r=st.floats(0.004, 0.08),
       cx=st.floats(0.0, 0.2), cy=st.floats(0.0, 0.2), p=st.integers(1, 3),
       speed=st.floats(0.0, 2000.0))
def test_projection_is_positive_and_conservative(ratio, tratio, r, cx, cy, p, speed):
    """Any disc (pressure ratio up to 1e4, moving at up to 2 km/s) gives p, T > 0 everywhere,
    and the lumped projection conserves mass and total energy: Σ_A U_A ∫N_A = ∫U*."""
    reg = Region(shape="disc", center=(cx, cy), radius=r, p=1e5 * ratio, T=300.0 * tratio,
                 u=(speed, -0.5 * speed))
    cfg = IGAFluidConfig(upper=(0.2, 0.2), elements=(7, 6), degree=p, regions=(reg,),
                         ambient=GasState(p=1e5, T=300.0), ic_quadrature=4)
    f = build_background("iga_fluid", cfg, LEVELS)
    y = f.block.q[0]
    assert np.all(y[:, 0] > 0) and np.all(y[:, 3] > 0)
    pts = f.space.quadrature_points(4)
    w = np.tile(f.space.quadrature_weights(4), 42)
    from blastfsi.plugins.flow.regions import painted_state
    ps, us, ts = painted_state(cfg, pts)
    exact = w @ conservative(AIR, ps, us, ts)
    idx, val, _, _ = f.space.basis_at(pts)
    integral_n = np.bincount(idx.ravel(), weights=(w[:, None] * val).ravel(), minlength=f.n_ctrl)
    ucons = conservative(AIR, y[:, 0], y[:, 1:3], y[:, 3])
    got = integral_n @ ucons
    np.testing.assert_allclose(got[[0, 3]], exact[[0, 3]], rtol=1e-12)


def test_region_kinds_paint_the_same_square():
    sq = dict(p=4e5, T=600.0)
    a = build_background("iga_fluid", IGAFluidConfig(upper=(0.2, 0.2), elements=(5, 5), regions=(
        Region(shape="rectangle", lower=(0.05, 0.05), upper=(0.12, 0.15), **sq),)), LEVELS)
    b = build_background("iga_fluid", IGAFluidConfig(upper=(0.2, 0.2), elements=(5, 5), regions=(
        Region(shape="polygon", vertices=((0.05, 0.05), (0.12, 0.05), (0.12, 0.15),
                                          (0.05, 0.15)), **sq),)), LEVELS)

    def func(x):
        inside = np.all((x >= [0.05, 0.05]) & (x <= [0.12, 0.15]), axis=1)
        return np.where(inside, 4e5, 101325.0), 0.0, np.where(inside, 600.0, 288.15)

    c = build_background("iga_fluid", IGAFluidConfig(upper=(0.2, 0.2), elements=(5, 5),
                                regions=(Region(shape="function", function=func),)), LEVELS)
    np.testing.assert_array_equal(a.block.q[0], b.block.q[0])
    np.testing.assert_allclose(a.block.q[0], c.block.q[0], rtol=1e-14)
    assert a.block.q[0][:, 0].max() > 2e5                # the square is there


def test_check_reports_step_time_location_and_stable_dt():
    f = _blast(n=(6, 6))
    f.check(3, 1e-5, 1e-7)                              # a good state passes
    k = 2 + 3 * f.space.nbx
    f.block.q[0][k, 0] = -5.0
    with pytest.raises(InstabilityError) as err:
        f.check(17, 2.5e-5, 1e-7)
    e = err.value
    assert e.step == 17 and e.time == 2.5e-5 and e.stable_dt is not None
    x, y = f.space.control_points[k]
    assert f"{x:.6g}" in e.where and f"{y:.6g}" in e.where
    assert "pressure" in str(e)
    f.block.q[0][k, 0] = np.nan
    with pytest.raises(InstabilityError, match="non-finite"):
        f.check(18, 2.6e-5, 1e-7)


def test_too_large_a_step_stops_with_instability_error():
    """CFL 8 (16× the default) blows up; the check stops it with a diagnostic, not NaNs. With
    the limiter ("auto", on for this ideal gas) the step stops at the first step it would have
    to act in, by its step bound (Courant 8 > 1); without it, at the first bad value."""
    for limiter in ("auto", False):
        f = _blast(n=(8, 8), cfl=8.0, stabilization=Stabilization(limiter=limiter))
        with pytest.raises(InstabilityError) as err:
            run(f, 200)
        assert err.value.step <= 200 and "control point" in err.value.where
        assert ("Courant number 8" in err.value.what) == (limiter == "auto")


def test_restart_is_bit_identical():
    f = _blast(n=(6, 6))
    system = UncoupledSystem(LEVELS, background=f)
    integ = GeneralizedAlpha()
    t = 0.0
    for _ in range(5):
        dt = f.stable_dt().dt
        integ.step(system, t, dt)
        t += dt
    state = {k: np.array(v, copy=True) for k, v in f.state_dict().items()}
    t_saved = t
    for _ in range(5):
        dt = f.stable_dt().dt
        integ.step(system, t, dt)
        t += dt
    g = _blast(n=(6, 6))
    g.load_state_dict(state)
    system2 = UncoupledSystem(LEVELS, background=g)
    integ2 = GeneralizedAlpha()
    t = t_saved
    for _ in range(5):
        dt = g.stable_dt().dt
        integ2.step(system2, t, dt)
        t += dt
    assert np.array_equal(f.block.q[0], g.block.q[0])
    assert np.array_equal(f.block.q[1], g.block.q[1])
    with pytest.raises(CheckpointError, match="shape"):
        _blast(n=(5, 6)).load_state_dict(state)


def test_outputs():
    f = _blast(n=(4, 3))
    mesh = f.field_mesh(refinement=3)
    assert isinstance(mesh, meshio.Mesh)
    assert mesh.points.shape == (13 * 10, 2) and mesh.cells[0].data.shape == (12 * 9, 4)
    assert set(mesh.point_data) == {"p", "rho", "u", "T", "speed", "mach"}
    centre = np.array([[0.1, 0.1]])
    assert f.probe("p", centre)[0] > 1e6                 # inside the charge
    assert f.density_at(centre)[0] == pytest.approx(
        f.probe("p", centre)[0] / (287.05 * f.probe("T", centre)[0]), rel=1e-14)
    with pytest.raises(SceneError, match="did you mean 'rho'"):
        f.probe("rhoo", centre)
    with pytest.raises(SceneError, match="outside"):
        f.probe("p", [[0.3, 0.1]])


def test_config_errors_are_scene_errors_with_hints():
    reg = get_registry()
    comp = reg.get("background", "iga_fluid")
    with pytest.raises(SceneError, match="did you mean 'elements'"):
        from_mapping(comp.config, {"element": [4, 4]}, "background")
    with pytest.raises(SceneError, match="inflow state"):
        from_mapping(comp.config, {"boundaries": {"left": "inflow"}}, "background")
    with pytest.raises(SceneError, match="degree"):
        from_mapping(comp.config, {"degree": 5}, "background")
    with pytest.raises(SceneError, match="weights"):
        from_mapping(comp.config, {"elements": [2, 2], "weights": [1.0] * 5}, "background")
    with pytest.raises(SceneError, match="did you mean 'slip'"):
        from_mapping(comp.config, {"boundaries": {"top": "slipp"}}, "background")
    with pytest.raises(SceneError, match="radius"):
        from_mapping(comp.config, {"regions": [{"shape": "disc", "center": [0, 0],
                                                "p": 1e5, "T": 300.0}]}, "background")
    # the gas table is a config like any other: checked when the scene is read, not built
    with pytest.raises(SceneError, match="did you mean 'ideal'") as info:
        from_mapping(comp.config, {"gas": {"type": "idael"}}, "background")
    assert info.value.path == "background.gas.type"
    with pytest.raises(SceneError, match="did you mean 'gamma'") as info:
        from_mapping(comp.config, {"gas": {"type": "ideal", "gama": 1.3}}, "background")
    assert info.value.path == "background.gas.gama"


def test_built_through_the_registry_with_gas_parameters():
    reg = get_registry()
    comp = reg.get("background", "iga_fluid")
    cfg = from_mapping(comp.config, {"elements": [3, 3], "gas": {"type": "ideal", "gamma": 1.3,
                                                                 "R": 300.0}}, "background")
    f = build_background("iga_fluid", cfg, LEVELS, reg)
    assert isinstance(f, IGAFluid) and f.gas.gamma == 1.3
    lo, hi = cfg.bounds()
    np.testing.assert_array_equal(lo, [0, 0]) and np.testing.assert_array_equal(hi, [1, 1])


def test_a_system_refuses_a_fluid_built_for_other_levels():
    f = _blast(n=(5, 5))                                # built for ρ∞ = 0.5
    other = GeneralizedAlpha(rho_inf=0.2, passes=3)
    with pytest.raises(SceneError, match="ρ∞ = 0.5.*ρ∞ = 0.2"):
        UncoupledSystem(other.levels, background=f)
    g = build_background("iga_fluid", f.config, other.levels)
    assert g.levels == other.levels
    other.step(UncoupledSystem(other.levels, background=g), 0.0, g.stable_dt().dt)


def test_supersonic_inflow_holds_its_state_and_free_stream():
    """Mach 2 stream: inflow on the left (all of Y held), farfield elsewhere; a pressure bump in
    the domain is swept out while the inflow control points never move."""
    c = math.sqrt(1.4 * 287.05 * 300.0)
    state = GasState(p=1e5, T=300.0, u=(2 * c, 0.0))
    cfg = IGAFluidConfig(upper=(0.6, 0.3), elements=(12, 6), ambient=state, inflow=state,
                         boundaries=Boundaries("inflow", "farfield", "farfield", "farfield"),
                         regions=(Region(shape="disc", center=(0.3, 0.15), radius=0.05, p=1.5e5,
                                         T=300.0, u=(2 * c, 0.0)),))
    f = build_background("iga_fluid", cfg, LEVELS)
    left = f.space.control_points[:, 0] == 0.0
    assert np.all(f.block.fixed[left]) and not np.any(f.block.fixed[~left])
    y_in = f.block.q[0][left].copy()
    np.testing.assert_array_equal(y_in, np.tile([1e5, 2 * c, 0.0, 300.0], (left.sum(), 1)))
    t = run(f, 150)
    assert t > 0.6 / (2 * c - c)                        # slowest wave (u − c) has left
    np.testing.assert_array_equal(f.block.q[0][left], y_in)
    # the bump has left through the farfield side: back to the stream to 1 %
    assert np.abs(f.block.q[0][:, 0] / 1e5 - 1).max() < 1e-2


def test_package_docstring_example_runs():
    """The fluid-only example in plugins/iga_fluid/__init__.py (3 steps instead of 100)."""
    import textwrap

    import blastfsi.plugins.iga_fluid as pkg

    code = textwrap.dedent(pkg.__doc__.split("::", 1)[1].split("Defaults worth")[0])
    assert "range(100)" in code
    env = {}
    exec(code.replace("range(100)", "range(3)"), env)
    assert env["p_centre"][0] > 101325.0 and env["totals"]["mass"] > 0
    assert isinstance(env["mesh"], meshio.Mesh)
