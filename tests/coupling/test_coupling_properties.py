"""Consistency of every coupling over random fluid states and random solid positions, on every
background (the IGA fluid and the finite-volume fluid on the same box).

Each check isolates the coupling's contribution ΔR to the fluid residual by subtracting the
fluid-only residual of the same state; outflow sides keep every row free (slip walls zero the
normal-velocity rows, by design), so sums are exact.
"""

import attrs
import hypothesis.strategies as st
import numpy as np
import pytest
from hypothesis import given, settings

from blastfsi.core.scene import ComponentSpec
from blastfsi.core.simulation import Simulation
from blastfsi.plugins.fv_fluid.config import Boundaries as FVBoundaries
from blastfsi.plugins.fv_fluid.config import FVFluidConfig
from blastfsi.tools.scenes import plate_scene

OUTFLOW = {"boundaries": {"left": "outflow", "right": "outflow", "bottom": "outflow",
                          "top": "outflow"}}
BACKGROUNDS = ["iga_fluid", "fv_fluid"]
COUPLINGS = [{"type": "strong", "subtract_fluid": False}, {"type": "penalty"},
             {"type": "penalty", "beta": 7.5, "implicit_drag": False}]
# the gas-tight variant (issue #16): the capturing and SUPG off over each body and one element
# beyond, with the bound-preserving limiter; only a background that can scale them has it
TIGHT = {"capturing_in_bodies": "none", "capturing_margin": 1.0, "supg_in_bodies": "none"}
TIGHT_FLUID = {"stabilization": {"limiter": True}}
TIGHT_COUPLINGS = [{"type": "strong", "subtract_fluid": False, **TIGHT},
                   {"type": "penalty", **TIGHT}]


def cases(couplings):
    """(coupling, background) pairs: every coupling on every background, the tight variants on
    the IGA fluid (the finite-volume fluid refuses ``capturing_in_bodies``)."""
    pairs = [(c, b) for c in couplings for b in BACKGROUNDS]
    pairs += [(c, "iga_fluid") for c in TIGHT_COUPLINGS
              if c["type"] in {k["type"] for k in couplings}]
    return [pytest.param(c, b, id="-".join(map(str, c.values())) + "-" + b) for c, b in pairs]


@st.composite
def states(draw):
    # The plate anywhere in the 40 mm box, from touching an edge to straddling element lines.
    x0 = draw(st.floats(0.0, 0.03))
    y0 = draw(st.floats(0.0, 0.034))
    seed = draw(st.integers(0, 2**32 - 1))
    uniform = draw(st.booleans())
    return x0, y0, seed, uniform


def on_background(scene, background: str):
    """The scene with its IGA background replaced by ``background`` on the same box and sides
    (the finite-volume fluid: one cell per element)."""
    if background == "iga_fluid":
        return scene
    cfg = scene.background.config
    fv = FVFluidConfig(lower=cfg.lower, upper=cfg.upper, cells=cfg.elements,
                       boundaries=FVBoundaries(**cfg.boundaries.sides()))
    return attrs.evolve(scene, background=ComponentSpec(background, fv))


def evaluate(coupling, state, deform=True, background="iga_fluid"):
    x0, y0, seed, uniform = state
    tight = coupling.get("capturing_in_bodies", "all") != "all"
    scene = plate_scene(coupling, lower=(x0, y0), upper=(x0 + 0.01, y0 + 0.006),
                        fluid_extra=OUTFLOW | (TIGHT_FLUID if tight else {}))
    sim = Simulation(on_background(scene, background), write=False)
    rng = np.random.default_rng(seed)
    fluid, solid, system = sim.background, sim.solids["plate"], sim.system
    dt = 5e-8
    y = fluid.block.qa[0]
    n = y.shape[0]
    vary = 0.0 if uniform else 0.1  # a uniform flow is uniform in p and T too
    y[:, 0] = 101325.0 * (1 + vary * rng.random(n))
    y[:, 3] = 288.15 * (1 + vary * rng.random(n))
    vel = rng.normal(scale=30.0, size=2) if uniform else rng.normal(scale=30.0, size=(n, 2))
    y[:, 1:3] = vel
    fluid.block.qa[1][...] = 0.0
    h = solid.spacing
    inside = solid.reference_positions
    disp = 0.2 * h * rng.uniform(-1, 1, size=inside.shape) * deform
    disp = np.clip(inside + disp, 0.0, 0.04) - inside  # keep every point in the domain
    for arr in (solid.block.q[0], solid.block.qa[0]):
        arr[...] = disp
    vs = np.broadcast_to(vel, inside.shape).copy() if uniform else rng.normal(scale=30.0,
                                                                              size=inside.shape)
    for arr in (solid.block.q[1], solid.block.qa[1]):
        arr[...] = vs
    solid.block.qa[2][...] = 0.0
    system.mask_capturing()  # the fluid alone with the same capturing and SUPG (tight only)
    fluid.residual_into(0.0, dt)
    alone = fluid.block.residual.copy()
    if coupling["type"] == "strong":
        # The slaved state is taken as given: step-start values = current, so levels = current.
        for old, q in zip(system._old[0], solid.block.q):
            old[...] = q
    system.evaluate(0.0, dt)
    delta = fluid.block.residual - alone
    return sim, delta, vs, uniform


@settings(max_examples=12, deadline=None)
@given(states())
@pytest.mark.parametrize("coupling, background", cases(COUPLINGS))
def test_exchanged_momentum_is_conserved(coupling, background, state):
    sim, delta, vs, _ = evaluate(coupling, state, background=background)
    force = sim.system.fsi_force[0]  # penalty: force on the solid; strong: r = m a − F
    mom = list(sim.background.momentum_rows)
    # Round-off scale: the forces, and for the penalty C V |v| (v^f − v^s cancels digits).
    scale = np.abs(force).sum()
    if hasattr(sim.system, "_cv"):
        scale += np.sum(sim.system._cv * np.abs(vs).sum(axis=1)) * 4
    # Penalty: fluid gets +Πᵀf in its residual, the solid −f: the sums cancel. Strong: the
    # solid residual r is distributed, Σ_A (Πᵀ r)_A = Σ_P r_P (partition of unity).
    np.testing.assert_allclose(delta[:, mom].sum(axis=0), force.sum(axis=0), atol=1e-12 * scale)
    others = [k for k in range(delta.shape[1]) if k not in mom]
    assert np.all(delta[:, others] == 0.0)  # nothing but momentum is exchanged


@settings(max_examples=12, deadline=None)
@given(states())
@pytest.mark.parametrize("coupling, background", cases(COUPLINGS[1:]))
def test_penalty_power_is_never_positive_and_uniform_motion_feels_nothing(coupling, background,
                                                                           state):
    sim, delta, vs, uniform = evaluate(coupling, state, background=background)
    fluid = sim.background
    force = sim.system.fsi_force[0]
    v_fluid = fluid.block.qa[0][:, list(fluid.velocity_components)]
    mom = list(fluid.momentum_rows)
    power = np.sum(force * vs) - np.sum(delta[:, mom] * v_fluid)
    cv = sim.system._cv[0]
    tr = sim.system.transfers[0]
    slip = tr.interpolate(v_fluid) - vs
    expected = -np.sum(cv[:, None] * slip**2)  # −Σ C V |v^f − v^s|² (independent formula)
    scale = np.sum(cv[:, None] * (np.abs(vs) + np.abs(tr.interpolate(v_fluid))) ** 2)
    assert power <= 1e-12 * scale
    assert power == pytest.approx(expected, rel=1e-9, abs=1e-12 * scale)
    if uniform:
        assert np.abs(force).max() <= 1e-11 * cv.max() * np.abs(vs).max()


@settings(max_examples=12, deadline=None)
@given(states())
@pytest.mark.parametrize("coupling, background",
                         [({"type": "strong"}, b) for b in BACKGROUNDS]
                         + [({"type": "strong", **TIGHT}, "iga_fluid"),
                            ({"type": "strong", **TIGHT, "fictitious_state": "extend"},
                             "iga_fluid")],
                         ids=["iga_fluid", "fv_fluid", "tight-iga_fluid",
                              "tight-extend-iga_fluid"])
def test_strong_uniform_motion_exchanges_nothing(coupling, background, state):
    x0, y0, seed, _ = state
    sim, delta, vs, _ = evaluate({**coupling, "subtract_fluid": True},
                                 (x0, y0, seed, True), deform=False, background=background)
    # Undeformed, unaccelerated solid in a uniform flow: r = m a − F = 0, and the fictitious
    # fluid's Galerkin terms of a uniform state vanish, so the fluid residual is unchanged
    # ("extend": the covered rows' condition Y_A − Y_B is 0 in a uniform state too).
    assert np.abs(sim.system.fsi_force[0]).max() == 0.0
    scale = 101325.0 * 0.04  # pressure × domain size: the residual's momentum scale [N/m]
    tol = np.full(delta.shape, 1e-12 * scale)
    if coupling.get("fictitious_state") == "extend":
        # the covered points' rows (α_m/(γΔt))(Y_A − Y*_A): Y* = exp of a harmonic mean of
        # log Y is Y to round-off, amplified by 1/Δt (Δt = 5e-8 s, as in evaluate())
        lv = sim.system.levels
        gas = [k for k in range(delta.shape[1]) if k not in sim.background.momentum_rows]
        y = sim.background.block.q[0][:, gas]
        tol[:, gas] += 1e-12 * lv.alpha_m / (lv.gamma * 5e-8) * np.abs(y)
    assert np.all(np.abs(delta) <= tol)
