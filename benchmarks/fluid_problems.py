"""The fluid verification problems, set up for blastfsi's IGA fluid solver.

Shared by the verification tests (``tests/verification/test_fluid_*.py``) and the benchmark
(``benchmarks/fluid_vs_pyclaw.py``). Every problem is dimensionless (gas constant R = 1, so
T = p/ρ) and returns a :class:`FluidRun` that holds the solver, the run statistics and an
error measure against the independent reference in :mod:`blastfsi.plugins.iga_fluid.exact`.

Runs go through the lead's ``GeneralizedAlpha`` and ``UncoupledSystem`` exactly as a scene
would; the time step is ``safety`` × the solver's own CFL estimate (its ``config.cfl``),
re-evaluated every step, shortened to land on the end time.
"""

from __future__ import annotations

import inspect
import math
import time

import attrs
import numpy as np

from blastfsi.core.errors import SceneError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid.config import (
    Boundaries,
    GasState,
    IGAFluidConfig,
    Region,
    Stabilization,
)
from blastfsi.plugins.iga_fluid.exact import GasState as ExactState
from blastfsi.plugins.iga_fluid.exact import (
    IsentropicVortex,
    RiemannSolution,
    normal_shock_state,
    reflected_shock,
    toro_cylindrical_explosion,
)

GAMMA = 1.4
GAS = {"type": "ideal", "gamma": GAMMA, "R": 1.0}  # dimensionless: T = p/ρ
SLIP = Boundaries(left="slip", right="slip", bottom="slip", top="slip")


@attrs.define
class FluidRun:
    """A finished run: the solver, its statistics and the problem's error measures."""

    fluid: object
    steps: int
    t: float
    wall_s: float
    passes: int
    cpu_s: float = float("nan")         # process CPU time of the time loop (all threads)
    errors: dict = attrs.field(factory=dict)
    history: list = attrs.field(factory=list)

    @property
    def n_ctrl(self) -> int:
        return self.fluid.n_ctrl

    @property
    def updates_per_pass_per_s(self) -> float:
        """Control-point updates per second per corrector pass."""
        return self.n_ctrl * self.steps * self.passes / self.wall_s


def consistent_projection_into(fluid, function, n_quad: int | None = None) -> None:
    """Overwrite the fluid's Y with the consistent L² projection of ``function(points) -> Y
    (m, 4)``: M c = ∫ N f (sparse solve). The solver's own lumped projection is positivity
    preserving but only O(h²) accurate; a convergence study of smooth data needs this one."""
    import scipy.sparse as sps
    import scipy.sparse.linalg as spla

    cfg = fluid.config
    pts, w = _gauss_points(cfg, n_quad or cfg.degree + 2)
    idx, val, _, inside = fluid.basis_at(pts)
    assert inside.all()
    n = fluid.n_ctrl
    rows = np.repeat(idx, idx.shape[1], axis=1).ravel()
    cols = np.tile(idx, (1, idx.shape[1])).ravel()
    vals = (w[:, None, None] * val[:, :, None] * val[:, None, :]).ravel()
    mass = sps.csc_matrix((vals, (rows, cols)), shape=(n, n))
    f = np.asarray(function(pts), float)
    rhs = np.zeros((n, f.shape[1]))
    np.add.at(rhs, idx.ravel(), (w[:, None] * val).reshape(-1, 1) * np.repeat(f, idx.shape[1],
                                                                              axis=0))
    lu = spla.splu(mass)
    y = fluid.block.q[0]
    fixed = fluid.block.fixed
    y[...] = np.where(fixed, y, lu.solve(rhs))


def consistent_rate_into(fluid, dt: float, iterations: int = 40) -> float:
    """Set Ẏ(0) so that the residual vanishes at Y(0) (lumped-mass fixed-point iteration on
    R(Y0, Ẏ) = 0). Starting generalized-α from Ẏ = 0 with a moving solution leaves an O(Δt)
    start-up error; returns the final relative residual."""
    blk = fluid.block
    blk.qa[0][...] = blk.q[0]
    blk.qa[1][...] = blk.q[1]
    r0 = None
    for _ in range(iterations):
        tangent = fluid.residual_into(0.0, dt)
        res = blk.residual
        norm = float(np.linalg.norm(res))
        r0 = norm if r0 is None else r0
        m = tangent.by_order[1]
        delta = np.linalg.solve(m, res[..., None])[..., 0]
        delta[blk.fixed] = 0.0
        blk.qa[1] -= delta
    blk.q[1][...] = blk.qa[1]
    return norm / r0 if r0 else 0.0


def _with_inertia(kw: dict, inertia: str) -> dict:
    """Add ``inertia`` to config keywords when the solver has that option."""
    if "inertia" in {f.name for f in attrs.fields(IGAFluidConfig)}:
        return {**kw, "inertia": inertia}
    return kw


def as_fv(config: IGAFluidConfig, **fv_options):
    """The same problem for the finite-volume fluid: one cell per IGA element, the same domain,
    gas, initial regions and sides; ``fv_options`` are further FVFluidConfig keys (cfl,
    limiter)."""
    from blastfsi.plugins.fv_fluid import config as fv

    def state(s):
        return None if s is None else fv.GasState(p=s.p, T=s.T, u=tuple(s.u))

    return fv.FVFluidConfig(
        lower=config.lower, upper=config.upper, cells=tuple(config.elements), gas=config.gas,
        ambient=state(config.ambient), boundaries=fv.Boundaries(**config.boundaries.sides()),
        regions=tuple(fv.Region(**attrs.asdict(r, recurse=False)) for r in config.regions),
        inflow=state(config.inflow), farfield=state(config.farfield), **fv_options)


#: run() keywords that every problem passes through
RUN_KEYS = ("passes", "rho_inf", "safety", "dt", "solver", "fv_options")


def last_residual_arguments(call):
    """Call ``call()`` (a run) and return the arguments of the last residual kernel call it
    made, by name (arrays copied): a real state to replay the kernel on."""
    names = list(inspect.signature(K.fluid_residual_into.py_func).parameters)
    seen = {}
    kernel = K.fluid_residual_into

    def record(*args):
        seen.update(zip(names, args))
        return kernel(*args)

    K.fluid_residual_into = record
    try:
        call()
    finally:
        K.fluid_residual_into = kernel
    return {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in seen.items()}


def run(config: IGAFluidConfig, t_end: float, *, passes: int = 3, rho_inf: float = 0.5,
        safety: float = 1.0, dt: float | None = None, record_integrals: bool = False,
        max_steps: int = 1_000_000, initial_y=None, consistent_rate: bool = False,
        solver: str = "iga", fv_options: dict | None = None, stops: tuple = (),
        on_stop=None, on_step=None) -> FluidRun:
    """Advance a fluid-only system to ``t_end``; raise InstabilityError at the first bad state.

    ``stops``: times the steps land on exactly, calling ``on_stop(fluid, t)`` at each;
    ``on_step(fluid)`` is called after every step (and once at the start).

    ``initial_y``: a function points -> Y (m, 4) projected consistently over the solver's own
    initial state; ``consistent_rate``: start from a consistent Ẏ(0) instead of zero.
    ``solver = "fv"`` runs the finite-volume fluid on the same problem (:func:`as_fv`).
    """

    if solver == "fv":
        if initial_y is not None or consistent_rate:
            raise SceneError("solver", "a consistent start is an IGA projection", "fv")
        integ = GeneralizedAlpha(rho_inf=rho_inf, passes=passes)
        fluid = build_background("fv_fluid", as_fv(config, **(fv_options or {})), integ.levels)
        return _advance(fluid, integ, t_end, safety, dt, record_integrals, max_steps, stops,
                        on_stop, on_step)
    if (initial_y is not None or consistent_rate) and \
            getattr(config, "inertia", "quasi_linear") == "conservative":
        raise SceneError("background.inertia", "a consistent start overwrites Y and Ẏ after "
                         "construction, which the conservative inertia's quadrature-point "
                         "history (U, U̇ at t_n) does not follow", "conservative",
                         "use inertia = 'quasi_linear' for these studies (vortex() does)")
    integ = GeneralizedAlpha(rho_inf=rho_inf, passes=passes)
    fluid = build_background("iga_fluid", config, integ.levels)
    if initial_y is not None:
        consistent_projection_into(fluid, initial_y)
    if consistent_rate:
        h0 = dt if dt is not None else safety * fluid.stable_dt().dt
        consistent_rate_into(fluid, min(h0, t_end))
    return _advance(fluid, integ, t_end, safety, dt, record_integrals, max_steps, stops, on_stop,
                    on_step)


def advance_steps(fluid, integ, steps: int) -> float:
    """``steps`` steps of a fluid alone at its stable dt under ``integ`` (the fluid built with
    its levels), each state checked (InstabilityError at the first bad one); the time reached."""
    system = UncoupledSystem(integ.levels, background=fluid)
    t = 0.0
    for n in range(steps):
        dt = fluid.stable_dt().dt
        integ.step(system, t, dt)
        t += dt
        fluid.check(n + 1, t, dt)
    return t


def _advance(fluid, integ, t_end, safety, dt, record_integrals, max_steps, stops=(),
             on_stop=None, on_step=None) -> FluidRun:
    system = UncoupledSystem(integ.levels, background=fluid)
    t, steps = 0.0, 0
    history = [(0.0, fluid.integrals())] if record_integrals else []
    if on_step is not None:
        on_step(fluid)
    t0 = time.perf_counter()
    c0 = time.process_time()
    pending = sorted(s for s in stops if s < t_end) + [t_end]
    while t < t_end * (1 - 1e-12) and steps < max_steps:
        h = dt if dt is not None else safety * fluid.stable_dt().dt
        h = min(h, pending[0] - t)
        integ.step(system, t, h)
        t += h
        steps += 1
        fluid.check(steps, t, h)
        if t >= pending[0] * (1 - 1e-12) and len(pending) > 1:
            on_stop(fluid, pending.pop(0))
        if record_integrals:
            history.append((t, fluid.integrals()))
        if on_step is not None:
            on_step(fluid)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    return FluidRun(fluid=fluid, steps=steps, t=t, wall_s=wall, passes=integ.levels.passes,
                    history=history, cpu_s=cpu)


# -------------------------------------------------------------------------------- Sedov blast

def sedov_config(n: int, limiter: bool, ambient_ratio: float = 1e-6,
                 degree: int = 2) -> IGAFluidConfig:
    """Cylindrical Sedov on the quarter [0, 1.2]² (slip symmetry axes): energy E0 = 1 per unit
    length (full plane) in a disc of 3.5 elements, ρ = 1, ambient p = ``ambient_ratio`` × the
    disc's."""
    h = 1.2 / n
    r0 = 3.5 * h
    p_in = (GAMMA - 1.0) / (math.pi * r0 ** 2)
    return IGAFluidConfig(
        lower=(0.0, 0.0), upper=(1.2, 1.2), elements=(n, n), degree=degree, gas=GAS,
        ambient=GasState(p=p_in * ambient_ratio, T=p_in * ambient_ratio),
        regions=(Region(shape="disc", center=(0.0, 0.0), radius=r0, p=p_in, T=p_in),),
        boundaries=Boundaries(left="slip", bottom="slip", right="outflow", top="outflow"),
        stabilization=Stabilization(limiter=limiter))


# -------------------------------------------------------------------------------- Sod strip

SOD_LEFT, SOD_RIGHT = ExactState(1.0, 0.0, 1.0), ExactState(0.125, 0.0, 0.1)  # Toro test 1
SOD_X0, SOD_T = 0.5, 0.2


def sod_config(nx: int, *, degree: int = 2, ny: int = 2, width: float | None = None,
               stabilization: Stabilization | None = None, cfl: float = 0.5) -> IGAFluidConfig:
    """Sod on a thin strip [0, 1] × [0, w] (w = 2 elements high), slip walls on every side."""
    width = width if width is not None else ny / nx
    return IGAFluidConfig(
        lower=(0.0, 0.0), upper=(1.0, width), elements=(nx, ny), degree=degree, gas=GAS,
        ambient=GasState(p=SOD_RIGHT.p, T=SOD_RIGHT.p / SOD_RIGHT.rho),
        regions=(Region(shape="rectangle", lower=(-1.0, -1.0), upper=(SOD_X0, 2.0 * width),
                        p=SOD_LEFT.p, T=SOD_LEFT.p / SOD_LEFT.rho),),
        boundaries=SLIP, stabilization=stabilization or Stabilization(), cfl=cfl)


def sod(nx: int, **kw) -> FluidRun:
    """Run Sod to t = 0.2; errors: L¹ density error on the centre line (1000 uniform sample
    points per unit length at least 20 per element), and the shock position."""
    run_kw = {k: kw.pop(k) for k in RUN_KEYS if k in kw}
    cfg = sod_config(nx, **kw)
    out = run(cfg, SOD_T, **run_kw)
    n_s = max(1000, 20 * nx)
    x = (np.arange(n_s) + 0.5) / n_s
    pts = np.column_stack([x, np.full(n_s, 0.5 * cfg.upper[1])])
    rho = out.fluid.probe("rho", pts)
    exact = RiemannSolution.solve(SOD_LEFT, SOD_RIGHT, GAMMA)
    rho_ex, _, _ = exact(x, SOD_T, SOD_X0)
    out.errors["l1_rho"] = float(np.mean(np.abs(rho - rho_ex)))
    # shock: last crossing of the mid-level between the post-shock and the right density
    level = 0.5 * (exact.star.rho_right + SOD_RIGHT.rho)
    above = np.nonzero(rho > level)[0]
    x_shock = float(x[above[-1]]) if above.size else math.nan
    out.errors["shock_x"] = x_shock
    out.errors["shock_x_exact"] = SOD_X0 + SOD_T * exact.wave_speeds()["right_outer"]
    out.errors["shock_offset_elements"] = (x_shock - out.errors["shock_x_exact"]) * nx
    out.errors["min_p"] = float(out.fluid.block.q[0][:, 0].min())
    return out


# ------------------------------------------------------------------------ isentropic vortex

def vortex_problem(velocity=(1.0, 0.0)) -> IsentropicVortex:
    """Shu's vortex (β = 5, unit radius) in a stream, dimensionless (ρ∞ = p∞ = R = 1)."""
    return IsentropicVortex(center=(0.0, 0.0), velocity=velocity, strength=5.0, gamma=GAMMA)


def vortex(n: int, *, degree: int = 2, t_end: float = 1.0, half_width: float = 5.0,
           velocity=(1.0, 0.0), boundaries: Boundaries | None = None,
           stabilization: Stabilization | None = None, consistent: bool = False,
           **run_kw) -> FluidRun:
    """The vortex on [−L, L]² with n × n elements, run to ``t_end``; errors: L² of density and
    of pressure against the exact translated vortex (Gauss quadrature, 4 points per direction
    per element), normalised by the domain area. ``consistent``: start from the consistent L²
    projection of the exact state and a consistent Ẏ(0) (see :func:`run`)."""
    vx = vortex_problem(velocity)
    amb = GasState(p=1.0, T=1.0, u=tuple(velocity))

    def initial(points):
        s = vx.state(points, 0.0)
        return s["p"], s["u"], s["T"]

    extra = {}
    if consistent or "initial_y" in run_kw or run_kw.get("consistent_rate"):
        # the study overwrites Y (and Ẏ) after construction: quasi-linear inertia only
        extra = _with_inertia({}, "quasi_linear")
    cfg = IGAFluidConfig(
        lower=(-half_width, -half_width), upper=(half_width, half_width), elements=(n, n),
        degree=degree, gas=GAS, ambient=amb, regions=(Region(shape="function", function=initial),),
        boundaries=boundaries or Boundaries(), stabilization=stabilization or Stabilization(),
        **extra)
    if consistent:
        run_kw.setdefault("initial_y", lambda pts: vx.primitive(pts, 0.0))
        run_kw.setdefault("consistent_rate", True)
    out = run(cfg, t_end, **run_kw)
    pts, w = _gauss_points(cfg, 4)
    rho = out.fluid.probe("rho", pts)
    p = out.fluid.probe("p", pts)
    s = vx.state(pts, out.t)
    area = (2 * half_width) ** 2
    out.errors["l2_rho"] = float(np.sqrt(np.dot(w, (rho - s["rho"]) ** 2) / area))
    out.errors["l2_p"] = float(np.sqrt(np.dot(w, (p - s["p"]) ** 2) / area))
    return out


def _gauss_points(cfg: IGAFluidConfig, nq: int):
    """Tensor Gauss points and weights over every element of the config's rectangle."""
    g, gw = np.polynomial.legendre.leggauss(nq)
    (x0, y0), (x1, y1) = cfg.lower, cfg.upper
    nx, ny = cfg.elements
    ex = np.linspace(x0, x1, nx + 1)
    ey = np.linspace(y0, y1, ny + 1)
    hx, hy = (x1 - x0) / nx, (y1 - y0) / ny
    xs = (ex[:-1, None] + 0.5 * hx * (g[None, :] + 1)).ravel()
    ys = (ey[:-1, None] + 0.5 * hy * (g[None, :] + 1)).ravel()
    wx = np.tile(0.5 * hx * gw, nx)
    wy = np.tile(0.5 * hy * gw, ny)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    W = np.outer(wx, wy)
    return np.column_stack([X.ravel(), Y.ravel()]), W.ravel()


# ------------------------------------------------------------------- cylindrical explosion

def explosion_config(n: int, *, degree: int = 2, quarter: bool = True,
                     stabilization: Stabilization | None = None, cfl: float = 0.5):
    """Toro's cylindrical explosion on the quarter [0, 1]² (slip walls on the symmetry axes,
    outflow outside) or the full [−1, 1]² (outflow), n elements per unit length."""
    lo = (0.0, 0.0) if quarter else (-1.0, -1.0)
    el = (n, n) if quarter else (2 * n, 2 * n)
    bnd = (Boundaries(left="slip", bottom="slip", right="outflow", top="outflow") if quarter
           else Boundaries())
    return IGAFluidConfig(
        lower=lo, upper=(1.0, 1.0), elements=el, degree=degree, gas=GAS,
        ambient=GasState(p=0.1, T=0.1 / 0.125),
        regions=(Region(shape="disc", center=(0.0, 0.0), radius=0.4, p=1.0, T=1.0),),
        boundaries=bnd, stabilization=stabilization or Stabilization(), cfl=cfl)


def explosion(n: int, *, reference_cells: int = 6000, quarter: bool = True, **kw) -> FluidRun:
    """Run the explosion to t = 0.25; errors: L¹ density error over the quarter [0, 1]²
    against the radial reference (4 × 4 Gauss points per element), and the symmetry error:
    mean |ρ(r, 0) − ρ(r/√2, r/√2)| over 200 radii in [0, 1]."""
    run_kw = {k: kw.pop(k) for k in RUN_KEYS if k in kw}
    cfg = explosion_config(n, quarter=quarter, **kw)
    out = run(cfg, 0.25, **run_kw)
    ref = toro_cylindrical_explosion(reference_cells)
    qcfg = explosion_config(n, quarter=True)
    pts, w = _gauss_points(qcfg, 4)
    rho = out.fluid.probe("rho", pts)
    out.errors["l1_rho"] = float(np.dot(w, np.abs(rho - ref.at(pts)["rho"])))  # area 1
    r = (np.arange(200) + 0.5) / 200
    axis = out.fluid.probe("rho", np.column_stack([r, np.zeros_like(r)]))
    diag = out.fluid.probe("rho", np.column_stack([r, r]) / math.sqrt(2.0))
    out.errors["symmetry_l1"] = float(np.mean(np.abs(axis - diag)))
    out.errors["axis_vs_reference_l1"] = float(np.mean(np.abs(axis - np.interp(r, ref.r,
                                                                                ref.rho))))
    return out


# ------------------------------------------------------------------------ blast robustness

def blast_config(ratio: float, n: int, *, degree: int = 2,
                 stabilization: Stabilization | None = None, cfl: float = 0.5,
                 temperature_ratio: float = 10.0):
    """A disc (r = 0.2, at the centre of [0, 1]²... quarter with slip symmetry axes) at
    ``ratio`` × the ambient pressure and ``temperature_ratio`` × its temperature (hot gas),
    outflow outside."""
    return IGAFluidConfig(
        lower=(0.0, 0.0), upper=(1.0, 1.0), elements=(n, n), degree=degree, gas=GAS,
        ambient=GasState(p=1.0, T=1.0),
        regions=(Region(shape="disc", center=(0.0, 0.0), radius=0.2, p=float(ratio),
                        T=float(temperature_ratio)),),
        boundaries=Boundaries(left="slip", bottom="slip", right="outflow", top="outflow"),
        stabilization=stabilization or Stabilization(), cfl=cfl)


def blast(ratio: float, n: int, t_end: float | None = None, **kw) -> FluidRun:
    """Run the blast until its shock has travelled ~0.5 (t_end from the planar shock speed of
    the same pressure jump unless given); errors: min p, min T over the final control points."""
    run_kw = {k: kw.pop(k) for k in RUN_KEYS if k in kw}
    if t_end is None:
        inner = ExactState(ratio / kw.get("temperature_ratio", 10.0), 0.0, float(ratio))
        sol = RiemannSolution.solve(inner, ExactState(1.0, 0.0, 1.0), GAMMA)
        t_end = 0.5 / sol.wave_speeds()["right_outer"]
    out = run(blast_config(ratio, n, **kw), t_end, **run_kw)
    y = out.fluid.block.q[0]
    out.errors["t_end"] = t_end
    out.errors["min_p"] = float(y[:, 0].min())
    out.errors["min_T"] = float(y[:, 3].min())
    return out


# ------------------------------------------------------------------------ shock reflection

def reflection_config(mach: float, nx: int, *, length: float = 1.0, x_shock: float = 0.5,
                      stabilization: Stabilization | None = None, cfl: float = 0.5):
    """A strip [0, L] × [0, 2L/nx]: gas 1 at rest (ρ = p = 1) right of ``x_shock`` and the
    Rankine–Hugoniot post-shock gas 2 left of it, moving towards the slip wall at x = L."""
    sh = normal_shock_state(mach, 1.0, 1.0, GAMMA)
    s2 = sh.state2
    width = 2 * length / nx
    return IGAFluidConfig(
        lower=(0.0, 0.0), upper=(length, width), elements=(nx, 2), degree=2, gas=GAS,
        ambient=GasState(p=1.0, T=1.0),
        regions=(Region(shape="rectangle", lower=(-1.0, -1.0), upper=(x_shock, 2 * width),
                        p=s2.p, T=s2.p / s2.rho, u=(s2.u, 0.0)),),
        boundaries=Boundaries(left="outflow", right="slip", bottom="slip", top="slip"),
        stabilization=stabilization or Stabilization(), cfl=cfl)


def reflection(mach: float, nx: int, **kw) -> FluidRun:
    """Run until the reflected shock is 0.25 L from the wall; errors: the plateau pressure
    between wall and reflected shock (median over [L − 0.15 L, L − 0.02 L]) against p5."""
    run_kw = {k: kw.pop(k) for k in RUN_KEYS if k in kw}
    length, x_shock = 1.0, 0.5
    refl = reflected_shock(mach, 1.0, 1.0, GAMMA)
    t_hit = (length - x_shock) / refl.incident.speed
    t_end = t_hit + 0.25 * length / refl.speed
    cfg = reflection_config(mach, nx, length=length, x_shock=x_shock, **kw)
    out = run(cfg, t_end, **run_kw)
    x = np.linspace(length * 0.85, length * 0.98, 50)
    p = out.fluid.probe("p", np.column_stack([x, np.full_like(x, 0.5 * cfg.upper[1])]))
    out.errors["p5_numeric"] = float(np.median(p))
    out.errors["p5_exact"] = refl.state5.p
    out.errors["p5_rel_error"] = abs(out.errors["p5_numeric"] / refl.state5.p - 1.0)
    # reflected shock position: first point from the wall side where p falls below mid-level
    xs = np.linspace(0.0, length, 2001)
    pl = out.fluid.probe("p", np.column_stack([xs, np.full_like(xs, 0.5 * cfg.upper[1])]))
    level = 0.5 * (refl.state5.p + refl.incident.state2.p)
    below = np.nonzero(pl < level)[0]
    out.errors["reflected_x"] = float(xs[below[-1]]) if below.size else math.nan
    out.errors["reflected_x_exact"] = length - 0.25 * length
    return out


# ----------------------------------------------------------------------------- closed box

def closed_box(n: int, t_end: float = 0.5, **kw) -> FluidRun:
    """The explosion in a closed box [0, 1]² (slip walls on all four sides, disc off-centre
    so that waves reflect): records mass and total energy each step."""
    run_kw = {k: kw.pop(k) for k in RUN_KEYS if k in kw}
    cfg = IGAFluidConfig(
        lower=(0.0, 0.0), upper=(1.0, 1.0), elements=(n, n), degree=2, gas=GAS,
        ambient=GasState(p=0.1, T=0.8),
        regions=(Region(shape="disc", center=(0.4, 0.45), radius=0.2, p=1.0, T=1.0),),
        boundaries=SLIP, **kw)
    out = run(cfg, t_end, record_integrals=True, **run_kw)
    m0, e0 = out.history[0][1]["mass"], out.history[0][1]["energy"]
    masses = np.array([h[1]["mass"] for h in out.history])
    energies = np.array([h[1]["energy"] for h in out.history])
    out.errors["mass_drift"] = float(masses[-1] / m0 - 1.0)
    out.errors["energy_drift"] = float(energies[-1] / e0 - 1.0)
    out.errors["mass_max_dev"] = float(np.max(np.abs(masses / m0 - 1.0)))
    out.errors["energy_max_dev"] = float(np.max(np.abs(energies / e0 - 1.0)))
    return out
