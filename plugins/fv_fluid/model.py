"""The finite-volume background: orchestration around :mod:`.kernels`.

How an explicit scheme fits the generalized-α loop
--------------------------------------------------
The block is Y = (p, u, v, T) per cell, as the IGA fluid's, so every coupling reads velocities
and pressure and adds forces the same way. Once per step (at the first evaluation) the fluid
computes its own explicit update U* from U_n = U(Y_n): MUSCL–Hancock (``scheme`` default; the
primitive half-step predictor, then one HLLC sweep, U* = U_n − Δt div F) or SSP-RK2 (Heun) over
two forward-Euler stages, U* = ½ U_n + ½ E(E(U_n)). Its residual at every pass is

    R = (α_m/γ) V (U(Y) − U*)/Δt + c_s s_n + (what a coupling adds),   c_s = 1 − α_m − α_m(1−γ)/γ

with Y = ``q[0]`` (the end-of-step state) and s_n the cell's coupling source rate at t_n. A
coupling's source −P thus enters as every other participant's force does: its impulse over the
step is Δt((1 − γ)s_n + γ s_{n+1}) with (1 − α_m)s_n + α_m s_{n+1} = −P, so fluid and bodies
exchange the same momentum per step. The lumped mass is the cell's secant matrix
V ∂U/∂Y along the path from the current Y to Y* = Y(U*) (:func:`.kernels.secant_mass_into`),
exact for that step: without a coupling the first pass lands on Y* to round-off and further
passes change nothing, whatever ρ∞ and the number of passes. So the fluid declares its update
explicit: alone in a system, the integrator sets its block to Y* directly
(:meth:`FVFluid.explicit_state_into`), without the passes' secant solve.

Order in time: 2 for the flow (either scheme); a coupling's source is split from the flux update
(Lie splitting), so a coupled run is first order in the splitting.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from blastfsi.core.blocks import Block, DtLimit, Tangent
from blastfsi.core.errors import InstabilityError, SceneError, did_you_mean
from blastfsi.core.interfaces import BackgroundSolver, BoundaryRates
from blastfsi.core.levels import StepLevels
from blastfsi.core.state import copies, load_state_into

from . import kernels as K
from .config import FVFluidConfig
from .initial import initial_cell_averages

log = logging.getLogger(__name__)

COMPONENTS = ("p", "u1", "u2", "T")
PROBE_FIELDS = ("p", "u1", "u2", "T", "rho", "speed", "mach", "e", "u")
_BC = {"slip": K.BC_SLIP, "outflow": K.BC_OUTFLOW, "farfield": K.BC_FARFIELD,
       "inflow": K.BC_INFLOW}
_LIMITER = {"minmod": K.LIM_MINMOD, "van_leer": K.LIM_VAN_LEER, "mc": K.LIM_MC,
            "superbee": K.LIM_SUPERBEE}
_BAD = {1: "non-finite state", 2: "non-positive pressure", 3: "non-positive temperature"}
#: fallback rounds per stage: each flags the cells that lost positivity and recomputes
_FALLBACK_ROUNDS = 32


def ideal_gas_constants(gas, path: str = "background.gas") -> tuple[float, float]:
    """(R, γ) of a calorically perfect ideal gas, read through the gas-model interface
    (density, internal energy, sound speed at three states); SceneError for any other gas:
    the HLLC kernels use p = (γ − 1)ρe."""
    p = np.array([1e4, 1e5, 1e7])
    T = np.array([200.0, 300.0, 3000.0])
    r = p / (np.asarray(gas.density(p, T), float) * T)
    cv = np.asarray(gas.internal_energy(p, T), float) / T
    gamma = 1.0 + r / cv
    c = np.asarray(gas.sound_speed(p, T), float)
    ok = (np.ptp(r) <= 1e-12 * r[0] and np.ptp(cv) <= 1e-12 * cv[0]
          and np.allclose(c, np.sqrt(gamma * r * T), rtol=1e-12, atol=0))
    if not ok:
        raise SceneError(path, "fv_fluid needs a calorically perfect ideal gas "
                               "(p = ρRT, e = c_v T)", value=gas.describe(),
                         hint="use gas = { type = 'ideal', ... } or the iga_fluid background")
    return float(r[0]), float(gamma[0])


class FVFluid(BackgroundSolver):
    """Compressible Euler flow in cell averages: MUSCL (primitive, limited) + HLLC +
    MUSCL–Hancock or SSP-RK2, with a per-cell first-order fallback that keeps ρ and p positive
    (module docstring for the time loop). ``levels`` are the integrator's
    :class:`~blastfsi.core.levels.StepLevels`, ``gas`` the gas model built from ``config.gas``
    (the registry's build passes both)."""

    dim = 2
    velocity_components = (1, 2)
    momentum_rows = (1, 2)
    energy_row = 3
    pressure_component = 0
    explicit_update = True

    def __init__(self, config: FVFluidConfig, levels: StepLevels, gas):
        if not isinstance(config, FVFluidConfig):
            raise SceneError("background", "expected an FVFluidConfig",
                             value=type(config).__name__)
        self.config = config
        self.gas = gas
        self.gas_r, self.gamma = ideal_gas_constants(self.gas)
        self.nx, self.ny = config.cells
        self.dx, self.dy = config.spacing
        self.h_min = min(self.dx, self.dy)
        self.volume = self.dx * self.dy
        n = self.nx * self.ny
        self.n_ctrl = n
        self.lower, self.upper = config.bounds()
        i, j = np.arange(n) % self.nx, np.arange(n) // self.nx
        #: cell centres (n, 2) [m]: the interpolation's nodes (linear fields reproduced)
        self.control_points = np.stack([self.lower[0] + (i + 0.5) * self.dx,
                                        self.lower[1] + (j + 0.5) * self.dy], axis=1)
        sides = config.boundaries.sides()
        self._bc = np.array([_BC[sides[s]] for s in K.SIDES], dtype=np.int64)
        self._ext = np.zeros((4, 4))
        for k, s in enumerate(K.SIDES):
            state = (config.inflow if sides[s] == "inflow" else
                     (config.farfield or config.ambient) if sides[s] == "farfield" else None)
            if state is not None:
                rho = state.p / (self.gas_r * state.T)
                self._ext[k] = [rho, state.u[0], state.u[1], state.p]
        self._limiter = _LIMITER[config.limiter]
        # a direction with one cell between two slip walls carries no waves (its two walls
        # balance): a 1-D strip has no fluxes and no CFL limit along it
        self._walled = np.array([n == 1 and self._bc[2 * k] == self._bc[2 * k + 1] == K.BC_SLIP
                                 for k, n in enumerate((self.nx, self.ny))])
        self._totals = np.empty(5)
        #: 1/Δx, 1/Δy of the CFL rate (0 along a walled direction)
        self._inv_spacing = tuple(0.0 if walled else 1.0 / h
                                  for walled, h in zip(self._walled, (self.dx, self.dy)))
        self._hancock = config.scheme == "muscl_hancock"
        self.levels = levels
        a = levels
        self._c_source = 1.0 - a.alpha_m - a.alpha_m * (1.0 - a.gamma) / a.gamma
        u0 = initial_cell_averages(config, self.gas_r, self.gamma)
        y0 = np.empty((n, 4))
        K.y_from_conservative_into(u0, self.gas_r, self.gamma, y0)
        self.block = Block(name="fluid", order=1, q=[y0, np.zeros_like(y0)],
                           components=COMPONENTS)
        # the step's explicit target and the coupling's source history
        self._u_n = np.empty((n, 4))
        self._u_target = np.empty((n, 4))
        self._y_target = np.empty((n, 4))
        self._u_now = np.empty((n, 4))
        self._source = np.zeros((n, 4))        # s_n [per cell: kg/s, N, N, W per unit thickness]
        self._target_dt: float | None = None
        # what the fast path's one pass over Y* = Y(U*) found (K.state_summary_into, with U(Y*)
        # into _u_n): used while the block's state is still Y*, compared value by value
        self._summary_totals = np.empty(5)
        self._summary_rate = np.empty(1)
        self._summary_bad = np.empty(2, dtype=np.int64)
        self._summarised = False
        self._mass = np.zeros((n, 4, 4))
        self._own_residual = np.zeros((n, 4))   # this pass's residual before any coupling
        self._tangent = Tangent(by_order=[None, self._mass])
        self._work = K.empty_work(n, self.nx, self.ny)
        self._step_rates = np.zeros((4, 4))    # the step's mean boundary rates per side
        self._side_rate = np.zeros((4, 4))     # their α_m-level mirror (boundary_rates)
        self._reported = np.zeros((4, 4))
        # views of the rows of _reported (what accept_step last committed), built once
        self._rates = BoundaryRates(sides={s: self._reported[k] for k, s in enumerate(K.SIDES)},
                                    defect=np.zeros(4))
        self.fallback_cells = 0                # cells the last step computed first order
        log.info("fv_fluid: %d x %d cells, limiter %s, %s", self.nx, self.ny, config.limiter,
                 self.gas.describe())

    # -- the explicit update --------------------------------------------------------------------

    def _explicit_target(self, dt: float) -> None:
        """U* from U_n (the state at t_n, ``q[0]``): MUSCL–Hancock's one update, or SSP-RK2's
        ½ U_n + ½ E(E(U_n)), first order in the cells (and their faces) where the second-order
        update lost positivity; Y* = Y(U*) and the step's boundary rates
        (:func:`.kernels.explicit_target_into`, one call)."""
        have_u_n = self._at_summary()          # U(Y_n) in _u_n from the last step's pass
        self._summarised = False
        self.fallback_cells = K.explicit_target_into(
            self.block.q[0], dt, self._hancock, self.nx, self.ny, self.dx, self.dy, self.gas_r,
            self.gamma, self._bc, self._ext, self._walled, self._limiter, _FALLBACK_ROUNDS,
            self._work, have_u_n, self._u_n, self._u_target, self._y_target, self._step_rates)
        self._target_dt = dt

    def _at_summary(self) -> bool:
        """True while the block's state is the Y* that :meth:`explicit_state_into` summarised
        (value by value: any change to ``q[0]`` since, a coupling's or a user's, falls back to
        the kernels over ``q[0]``)."""
        return self._summarised and K.same_values(self.block.q[0], self._y_target)

    # -- the BackgroundSolver contract ----------------------------------------------------------

    def bounds(self):
        return self.lower.copy(), self.upper.copy()

    def residual_into(self, t: float, dt: float) -> Tangent:
        if self._target_dt != dt:
            self._explicit_target(dt)
        a = self.levels
        res = self.block.residual
        K.explicit_residual_into(self.block.q[0], self._y_target, self._u_target, self._source,
                                 (a.alpha_m / a.gamma) * self.volume / dt, self._c_source,
                                 self.gas_r, self.gamma, self.volume, res, self._mass)
        np.copyto(self._own_residual, res)
        return self._tangent

    def explicit_state_into(self, t: float, dt: float, out: np.ndarray) -> None:
        """Y* = Y(U*) of the step from ``q[0]``: what the passes land on without a coupling
        (the integrator's fast path for a fluid alone)."""
        self._explicit_target(dt)
        np.copyto(out, self._y_target)
        # one pass over Y* for what follows the step (the source update, the budget's totals,
        # check, the next stable step and the next step's U_n)
        K.state_summary_into(self._y_target, self.gas_r, self.gamma, self.volume,
                             *self._inv_spacing, self._u_n, self._summary_totals,
                             self._summary_rate, self._summary_bad)
        self._summarised = True

    def accept_step(self, t_new: float, dt: float) -> None:
        """Commit the coupling's source rate s_{n+1} and the boundary's α_m-level rates."""
        a = self.levels
        if self._at_summary():
            K.source_rate_from_u(self._u_n, self._u_target, self.volume / dt, a.gamma,
                                 self._source)
        else:
            K.source_rate_update(self.block.q[0], self._u_target, self.volume / dt, a.gamma,
                                 self.gas_r, self.gamma, self._source, self._u_now)
        # The budget integrates a boundary rate r given at the α_m level with the generalized-α
        # weights; report the r whose impulse is this step's exact Δt × mean flux.
        K.side_rates_commit(self._step_rates, a.gamma, a.alpha_m, self._side_rate, self._reported)
        self._target_dt = None

    def boundary_rates(self, mass: np.ndarray | None = None) -> BoundaryRates:
        """Each side's flux into the fluid over the last step (as the α_m-level rate whose
        generalized-α impulse is the step's exact Δt × mean flux); no defect: the scheme
        conserves exactly."""
        return self._rates

    def basis_at(self, points, gradients: bool = False):
        """Bilinear interpolation between cell centres (4 cells per point), clamped to the
        outer centres in the half cell along each side."""
        pts = np.ascontiguousarray(np.asarray(points, float).reshape(-1, 2))
        m = pts.shape[0]
        idx = np.empty((m, 4), dtype=np.int64)
        val = np.empty((m, 4))
        grad = np.empty((m, 4, 2))
        inside = np.empty(m, dtype=bool)
        K.dual_basis_into(pts, self.lower, self.upper, self.dx, self.dy, self.nx, self.ny, idx,
                          val, grad, inside)
        return idx, val, (grad if gradients else None), inside

    def point_residual_into(self, points, weights, out_residual, out_mass) -> None:
        """The cells' residual restricted to weighted points: a finite-volume residual is a
        Galerkin residual with each cell's indicator as test function and a piecewise-constant
        density R_c/V, so its integral over the points is Σ_P w_P R_c(P)/V (likewise the mass),
        c(P) the cell holding P. Uses the last :meth:`residual_into` of this pass (the strong
        coupling calls it after that). Points outside the domain add nothing."""
        pts = np.asarray(points, float).reshape(-1, 2)
        w = np.asarray(weights, float)
        i = np.floor((pts[:, 0] - self.lower[0]) / self.dx).astype(np.int64)
        j = np.floor((pts[:, 1] - self.lower[1]) / self.dy).astype(np.int64)
        inside = np.all((pts >= self.lower) & (pts <= self.upper), axis=1)
        cell = np.clip(i, 0, self.nx - 1) + self.nx * np.clip(j, 0, self.ny - 1)
        share = np.bincount(cell[inside], weights=w[inside], minlength=self.n_ctrl) / self.volume
        out_residual += share[:, None] * self._own_residual
        out_mass += share[:, None, None] * self._mass

    def stable_dt(self) -> DtLimit:
        rate = (self._summary_rate[0] if self._at_summary() else
                K.max_signal_rate(self.block.q[0], self.gas_r, self.gamma, *self._inv_spacing))
        if not math.isfinite(rate):
            return DtLimit(math.nan, "fluid CFL (non-finite state)")
        if rate <= 0.0:
            return DtLimit(math.inf, "fluid CFL (no waves)")
        return DtLimit(self.config.cfl / rate, "fluid CFL")

    def check(self, step: int, t: float, dt: float) -> None:
        y = self.block.q[0]
        c, code = (self._summary_bad if self._at_summary() else K.first_bad_cell(y))
        if c < 0:
            return
        x = self.control_points[c]
        lim = self.stable_dt()
        vals = ", ".join(f"{n} = {v:.6g}" for n, v in zip(COMPONENTS, y[c]))
        raise InstabilityError(
            f"fluid {_BAD[code]} ({vals})", step=step, time=t,
            where=f"cell {c} at (x, y) = ({x[0]:.6g}, {x[1]:.6g}) m",
            stable_dt=lim.dt if math.isfinite(lim.dt) else None, dt=dt,
            hint="lower background.cfl or time.safety (the first-order fallback keeps the flow "
                 "positive for Δt within the CFL limit); a coupling's source can also drain the "
                 "gas's energy (coupling.energy_exchange)")

    def integrals(self) -> dict[str, float]:
        tot = self._totals
        if self._at_summary():
            np.copyto(tot, self._summary_totals)
        else:
            K.totals_into(self.block.q[0], self.gas_r, self.gamma, self.volume, tot)
        return {"mass": float(tot[0]), "momentum_x": float(tot[1]), "momentum_y": float(tot[2]),
                "energy": float(tot[3]), "momentum_magnitude": float(tot[4])}

    def _conservative(self, y: np.ndarray) -> np.ndarray:
        K.conservative_from_y_into(y, self.gas_r, self.gamma, self._u_now)
        return self._u_now

    # -- evaluation and output ------------------------------------------------------------------

    def state_at(self, points, level: bool = False) -> np.ndarray:
        """Y (m, 4) at points, interpolated as :meth:`basis_at`; ``level``: the α-level state."""
        idx, val, _, inside = self.basis_at(points)
        if not inside.all():
            k = int(np.flatnonzero(~inside)[0])
            raise SceneError("points", "point outside the background domain",
                             value=np.asarray(points, float).reshape(-1, 2)[k].tolist(),
                             hint=f"the domain is {self.lower.tolist()}–{self.upper.tolist()}")
        y = self.block.qa[0] if level else self.block.q[0]
        return np.einsum("pa,pak->pk", val, y[idx])

    def density_at(self, points) -> np.ndarray:
        y = self.state_at(points, level=True)
        return np.asarray(self.gas.density(y[:, 0], y[:, 3]), float)

    def _field(self, name: str, y: np.ndarray) -> np.ndarray:
        if name in COMPONENTS:
            return y[:, COMPONENTS.index(name)].copy()
        if name == "u":
            return y[:, 1:3].copy()
        if name == "rho":
            return np.asarray(self.gas.density(y[:, 0], y[:, 3]), float)
        if name == "e":
            return np.asarray(self.gas.internal_energy(y[:, 0], y[:, 3]), float)
        speed = np.hypot(y[:, 1], y[:, 2])
        if name == "speed":
            return speed
        return speed / np.asarray(self.gas.sound_speed(y[:, 0], y[:, 3]), float)   # mach

    def probe(self, name: str, points) -> np.ndarray:
        if name not in PROBE_FIELDS:
            raise SceneError("probe", "unknown fluid field", value=name,
                             hint=did_you_mean(name, PROBE_FIELDS))
        return self._field(name, self.state_at(points))

    def field_mesh(self, refinement: int = 2):
        """meshio.Mesh of quads on the cell grid refined ``refinement`` times, with point data
        p, rho, u (m, 2), T, speed, mach from the interpolation of :meth:`basis_at`."""
        import meshio

        r = max(int(refinement), 1)
        xs = np.linspace(self.lower[0], self.upper[0], self.nx * r + 1)
        ys = np.linspace(self.lower[1], self.upper[1], self.ny * r + 1)
        gx, gy = np.meshgrid(xs, ys, indexing="xy")
        pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
        y = self.state_at(pts)
        n = xs.size
        i, j = np.meshgrid(np.arange(n - 1), np.arange(ys.size - 1), indexing="xy")
        a = (i + n * j).ravel()
        cells = np.stack([a, a + 1, a + 1 + n, a + n], axis=1)
        data = {f: self._field(f, y) for f in ("p", "rho", "u", "T", "speed", "mach")}
        return meshio.Mesh(pts, [("quad", cells)], point_data=data)

    def cell_conservative(self) -> np.ndarray:
        """U = (ρ, ρu, ρv, ρE) (n, 4) of the cells at the current state (a copy)."""
        return self._conservative(self.block.q[0]).copy()

    # -- checkpoint -----------------------------------------------------------------------------

    def _state_arrays(self) -> dict[str, np.ndarray]:
        return {**self.block.state_arrays(("Y", "Ydot")), "source_rate": self._source,
                "side_rate": self._side_rate, "side_reported": self._reported}

    def state_dict(self) -> dict:
        return copies(self._state_arrays())

    def load_state_dict(self, state: dict) -> None:
        load_state_into(state, self._state_arrays(), "FV fluid")
        self.block.reset_levels()
        self._target_dt = None
        self._summarised = False
