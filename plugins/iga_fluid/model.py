"""The IGA compressible-flow background solver: orchestration around :mod:`.kernels`.

:class:`IGAFluid` owns the spline space, the block Y = (p, u1, u2, T) at the control points,
the basis tables and every work array (allocated once in the constructor; a residual evaluation
allocates nothing).
"""

from __future__ import annotations

import logging
import math

import attrs
import numpy as np

from blastfsi.core.blocks import Block, DtLimit, Tangent
from blastfsi.core.errors import InstabilityError, SceneError, did_you_mean
from blastfsi.core.interfaces import BackgroundSolver, BoundaryRates
from blastfsi.core.levels import StepLevels
from blastfsi.core.state import copies, load_state_into

from . import kernels as K
from . import limiter as L
from . import limiter_graph as LG
from . import limiter_restore as LR
from . import limiter_sources as LF
from . import limiter_states as LS
from . import source_split as SS
from .budget import NORMAL_COLUMN, SIDES, SideBudget, side_quadrature
from .config import PROBE_FIELDS, IGAFluidConfig
from .gas import GasModel
from .initial import project_initial_state
from .spline import SplineSpace
from .totals import TOTALS, quadrature_totals_into

log = logging.getLogger(__name__)

COMPONENTS = ("p", "u1", "u2", "T")
_TAU = {"none": K.TAU_NONE, "direct": K.TAU_DIRECT, "scalar": K.TAU_SCALAR}
_DC = {"none": K.DC_NONE, "yzb": K.DC_YZB, "residual": K.DC_RESIDUAL}
_CAP = {"none": K.CAP_NONE, "k_cap": K.CAP_KCAP, "explicit": K.CAP_EXPLICIT}
#: sets of points the restoration tries: the changed ones, then each time with their graph
#: neighbours (measured: a 1e5:1 box blast at p = 2 needed the third once in 8 steps)
_RESTORE_RINGS = 4
#: the largest Courant number Δt s_max / h_min of a step the limiter may act in: its guarantee is
#: for a CFL-type step. Measured (8² 100:1 blast, 200 steps): Courant 1 stays mirror-symmetric
#: (momentum 1e-16), Courant 2 runs on positive but lopsided (|∫ρu| 0.8 of ∫ρ|u| = 4.3); the
#: 1e-9 allows for round-off in Δt = CFL h_min / s_max itself
_COURANT_LIMITED = 1.0 + 1e-9
_BAD = {1: "non-finite state", 2: "non-positive pressure", 3: "non-positive temperature",
        4: "non-positive or non-finite density"}


@attrs.frozen
class FarfieldQuadrature:
    """Gauss points on the farfield sides: their basis, the exterior state, work arrays."""

    #: control-point indices (m, n_local) and basis values (m, n_local) at the points
    idx: np.ndarray
    val: np.ndarray
    #: outward unit normals (m, 2) and quadrature weights (m,) [m]
    normals: np.ndarray
    weights: np.ndarray
    #: the exterior state Y_ext = (p, u1, u2, T)
    yext: np.ndarray
    #: work: Y (m, 4) and its thermodynamic table (m, N_THERMO) at the points
    y: np.ndarray
    thermo: np.ndarray
    #: (side index into ``SIDES``, slice of its points), one per farfield side
    segments: list


class IGAFluid(BackgroundSolver):
    """Compressible Euler / Navier–Stokes in (p, u, T) on a C^{p−1} B-spline (NURBS) space.

    Residual: Galerkin (quasi-linear form, consistent inertia) + SUPG + DC; see
    :func:`.kernels.fluid_residual_into`. ``gas`` is the :class:`~.gas.GasModel` built from
    ``config.gas`` (the registry's build passes it). ``levels`` are the
    :class:`~blastfsi.core.levels.StepLevels` of the integrator that advances the block (the
    registry's build passes them too): the conservative inertia (``config.inertia``), the
    limiter and the boundary budget use their α_m, α_f and γ.
    """

    dim = 2
    #: the limiter's restoration work arrays (:meth:`_restore_work`) and its low-order update's
    #: graph set-up (:meth:`_graph_work`)
    _restore: LR.RestoreWork | None = None
    _graph: LG.GraphWork | None = None
    velocity_components = (1, 2)
    momentum_rows = (1, 2)
    energy_row = 3
    pressure_component = 0

    def __init__(self, config: IGAFluidConfig, levels: StepLevels, gas: GasModel):
        if not isinstance(config, IGAFluidConfig):
            raise SceneError("background", "expected an IGAFluidConfig",
                             value=type(config).__name__)
        self.config = config
        self.gas = gas
        self.space = SplineSpace(config.lower, config.upper, config.elements, config.degree,
                                 config.weights)
        sp = self.space
        self.n_ctrl = sp.n_ctrl
        #: Greville abscissae (n_ctrl, 2) [m]; linear fields are reproduced exactly for
        #: B-splines (not for NURBS with non-uniform weights)
        self.control_points = sp.control_points
        nq1 = config.n_quadrature
        self.elem_ctrl = sp.element_ctrl()
        (self.elem_tab, self.tab_N, self.tab_dN, self.tab_w, self.tab_G) = sp.tables(nq1)
        self.nel = sp.nx * sp.ny
        self.nq = nq1 * nq1
        self.qp_weights = self.tab_w[self.elem_tab].ravel()          # (nel * nq,)
        self.tables = K.SplineTables(self.elem_ctrl, self.elem_tab, self.tab_N, self.tab_dN,
                                     self.tab_w, self.tab_G)
        # state
        y0 = project_initial_state(sp, self.gas, config)
        fixed_side = self._boundary_fixed(y0)
        fixed = fixed_side >= 0
        self.block = Block(name="fluid", order=1, q=[y0, np.zeros_like(y0)],
                           components=COMPONENTS, fixed=fixed)
        self._free = (~fixed).astype(float)
        self._sides = SideBudget(sp, fixed_side, self.gas)
        self._inertia_sum = np.zeros(4)
        # options
        st = config.stabilization
        amb = config.ambient
        rho = float(self.gas.density(amb.p, amb.T))
        c = float(self.gas.sound_speed(amb.p, amb.T))
        etot = float(self.gas.internal_energy(amb.p, amb.T)) + 0.5 * float(np.dot(amb.u, amb.u))
        self.yref = np.array([rho, rho * c, rho * c, rho * etot])
        self.h_min = float(sp.h.min())
        # work arrays (allocated once)
        nqp = self.nel * self.nq
        self._yq = np.empty((nqp, 4))
        self._thermo_q = np.empty((nqp, K.N_THERMO))
        self._thermo_c = np.empty((self.n_ctrl, K.N_THERMO))
        self._mass = np.zeros((self.n_ctrl, 4, 4))
        self.nu_q = np.zeros(nqp)
        self.dc_weight_q = np.ones((nqp, 4))  # the capturing's multiplier per row
        self.supg_weight_q = np.ones((nqp, 4))  # SUPG's multiplier of each residual row
        self._qp_x = None
        self._tangent = Tangent(by_order=[None, self._mass])
        self._setup_farfield()
        # conservative inertia: U and U̇ at the quadrature points at t_n (history of the step)
        self.levels = levels
        self._conservative = config.inertia == "conservative"
        self._u_n = np.zeros((nqp, 4))
        self._udot_n = np.zeros((nqp, 4))
        self._u_k = np.empty((nqp, 4))
        self._inertia = np.zeros((nqp, 4) if self._conservative else (1, 4))
        self._yk = np.empty((nqp, 4))
        self._thermo_k = np.empty((nqp, K.N_THERMO))
        # ∫U of the state ``_totals_of`` (its bits), kept for :meth:`integrals`
        self._totals = np.empty(len(TOTALS))
        self._totals_of: np.ndarray | None = None
        self._totals_scratch = np.empty((len(TOTALS), nqp))
        self._y_n = self.block.q[0].copy()       # Y at t_n (the limiter's low-order start)
        if self._conservative:
            self._state_u_into(self.block.q[0], self._u_n)
        self._setup_limiter()
        self._bounds_ready = False
        self._low_ready = False
        #: most control points the limiter changed in one pass (since construction)
        self.limited_points = 0
        #: ∫U(Y_h) the last restoration left changed (mass, momentum x, y, energy)
        self.totals_defect = np.zeros(4)
        log.info("iga_fluid: %d x %d elements, degree %d, %d control points, %s, tau=%s, dc=%s",
                 sp.nx, sp.ny, sp.p, self.n_ctrl, self.gas.describe(), st.tau, st.dc)

    # -- set-up ---------------------------------------------------------------------------------

    def _boundary_fixed(self, y: np.ndarray) -> np.ndarray:
        """Side (index into ``SIDES``) fixing each row (n_ctrl, 4), −1 where free; sets the
        imposed values in ``y``."""
        sp = self.space
        ix = np.arange(self.n_ctrl) % sp.nbx
        iy = np.arange(self.n_ctrl) // sp.nbx
        on = {"left": ix == 0, "right": ix == sp.nbx - 1, "bottom": iy == 0,
              "top": iy == sp.nby - 1}
        fixed_side = np.full((self.n_ctrl, 4), -1, dtype=np.int64)
        sides = self.config.boundaries.sides()
        for side, kind in sides.items():
            if kind == "slip":
                fixed_side[on[side], NORMAL_COLUMN[side]] = SIDES.index(side)
                y[on[side], NORMAL_COLUMN[side]] = 0.0
        for side, kind in sides.items():        # inflow wins at shared corners
            if kind == "inflow":
                s = self.config.inflow
                fixed_side[on[side], :] = SIDES.index(side)
                y[on[side]] = [s.p, s.u[0], s.u[1], s.T]
        return fixed_side

    def _setup_farfield(self) -> None:
        """Gauss points (p + 1 per span) on the farfield sides, their basis and normals."""
        sp = self.space
        pts, nrm, wts, segments = [], [], [], []
        start = 0
        for side, kind in self.config.boundaries.sides().items():
            if kind != "farfield":
                continue
            p, n, w = side_quadrature(sp, side, self.config.degree + 1)
            pts.append(p)
            nrm.append(n)
            wts.append(w)
            segments.append((SIDES.index(side), slice(start, start + w.size)))
            start += w.size
        self._ff = None
        if pts:
            p = np.concatenate(pts)
            idx, val, _, _ = sp.basis_at(p)
            s = self.config.farfield or self.config.ambient
            self._ff = FarfieldQuadrature(
                idx=idx, val=val, normals=np.concatenate(nrm), weights=np.concatenate(wts),
                yext=np.array([s.p, s.u[0], s.u[1], s.T], float), y=np.empty((p.shape[0], 4)),
                thermo=np.empty((p.shape[0], K.N_THERMO)), segments=segments)

    def _setup_limiter(self) -> None:
        """The graph (c_ij, lumped mass) and work arrays of the bound-preserving limiter."""
        self._lim = None
        wanted = self.config.stabilization.limiter
        if wanted is False:
            return
        gamma = getattr(self.gas, "gamma", None)
        if self.gas.name != "ideal" or gamma is None:
            if wanted == "auto":
                log.info("iga_fluid: the bound-preserving limiter is off: it needs an ideal gas "
                         "(gas %r)", self.gas.name)
                return
            raise SceneError("background.stabilization.limiter", "the bound-preserving limiter "
                             "needs an ideal gas (its wave-speed bound is the ideal gas's)",
                             value=self.gas.name, hint="set stabilization.limiter = false")
        row_ptr, cols, c, mass = L.graph_coefficients(self.elem_ctrl, self.elem_tab, self.tab_N,
                                                      self.tab_dN, self.tab_w, self.n_ctrl)
        n = self.n_ctrl
        fixed = self.block.fixed
        self._lim = {"row_ptr": row_ptr, "cols": cols, "c": c, "mass": mass,
                     "gamma": float(gamma), "d": np.empty(cols.size),
                     "u_n": np.empty((n, 4)), "u_low": np.empty((n, 4)),
                     "u_tmp": np.empty((n, 4)), "u_high": np.empty((n, 4)),
                     "u_lim": np.empty((n, 4)), "bounds": np.empty((n, L.N_BOUNDS)),
                     "bounds_low": np.empty((n, L.N_BOUNDS)),
                     "pairs": L.PairFluxLimiter(row_ptr, cols, mass),
                     "fluxes": np.empty((n, 2, 4)), "thermo": np.empty((n, K.N_THERMO)),
                     # rows whose velocity component is imposed (slip walls, inflow) and
                     # rows imposed whole (inflow)
                     "fixed_u": [np.nonzero(fixed[:, k])[0] for k in (1, 2)],
                     "fixed_all": np.nonzero(fixed[:, 0] | fixed[:, 3])[0],
                     # velocity components the limiter keeps: the imposed ones, and those of
                     # the points a strong coupling slaves a body to (hold_velocities)
                     "vel_kept": fixed[:, 1:3].copy(),
                     # the points a coupling's sources act on (mark_source_points): held to
                     # no bounds in the passes, to a floor at the accepted step; those below it
                     "sourced": np.zeros(n, dtype=bool), "any_sourced": False,
                     "source_rows": np.zeros(0, dtype=np.int64),
                     # scratch of the source points' loops (.source_split): the stacked
                     # systems and their right sides, the rows' buffer, two (n, 4) arrays
                     "split_work": (np.empty((n, 4, 4)), np.empty((n, 4, 1)),
                                    np.empty(n, dtype=np.int64), np.empty((n, 4)),
                                    np.empty((n, 4))),
                     "below": np.zeros(n, dtype=bool),
                     # the fluid's own residual of the last pass; the coupling's part of this
                     # step's change of Y at the source points and the bodies' momentum change
                     # (split_source_increment; "split": reported this step); the source
                     # points' own part U(Y − ΔY_coupling), the limiting's exempt points, and
                     # whether a source point was limited by its own part this step
                     "r_fluid": np.zeros((n, 4)), "coupling_y": np.zeros((n, 4)),
                     "split": False, "bodies_momentum": np.zeros(2),
                     "u_own": np.zeros((n, 4)), "exempt": np.zeros(n, dtype=bool),
                     "own_limited": False,
                     # the points changed in this step, and ∫U(Y_h) at its start
                     "step_changed": np.zeros(n, dtype=bool), "totals_n": None,
                     # (Courant number, control point of the fastest wave) of the first step
                     # too large for the limiter
                     "too_large": None}

    def _conservative_into(self, y: np.ndarray, out: np.ndarray) -> None:
        """U = (ρ, ρu1, ρu2, ρE) of the control-point states ``y`` (n, 4) (the ideal gas's: the
        limiter needs it)."""
        LS.conservative_into(y, self.gas.R, self.gas.cv, out)

    def _low_order_into(self, dt: float) -> None:
        """lim['u_low']: the graph-viscosity update of lim['u_n'] over ``dt`` in forward-Euler
        sub-steps that each keep it a convex combination of admissible states."""
        lim = self._lim
        u, tmp = lim["u_low"], lim["u_tmp"]
        np.copyto(u, lim["u_n"])
        y_imposed = self.block.q[0]
        graph = self._graph_work()
        if lim["fixed_all"].size:
            self._conservative_into(y_imposed, lim["u_lim"])
        left = dt
        while left > 0.0:
            LG.graph_viscosity_into(u, lim["row_ptr"], lim["cols"], graph, lim["gamma"],
                                    lim["d"])
            h = min(left, L.idp_dt(lim["row_ptr"], lim["cols"], lim["mass"], lim["d"]))
            if not h > 1e-12 * dt:
                return        # a non-finite state: check() reports it after the step
            L.fluxes_into(u, lim["gamma"], lim["fluxes"])
            L.low_order_step_into(u, lim["row_ptr"], lim["cols"], lim["c"], lim["mass"],
                                  lim["d"], lim["fluxes"], h, tmp)
            # imposed rows: the velocity component as imposed (energy kept: the internal
            # energy can only grow), inflow rows whole
            LG.impose_rows_into(tmp, y_imposed, lim["fixed_u"][0], lim["fixed_u"][1],
                                lim["fixed_all"], lim["u_lim"], u)
            left -= h

    def _graph_work(self) -> LG.GraphWork:
        """The low-order update's graph set-up and wave table, made at the first use."""
        if self._graph is None:
            lim = self._lim
            self._graph = LG.graph_work(lim["row_ptr"], lim["cols"], lim["c"],
                                        lim["pairs"].transpose)
        return self._graph

    def _limit_iterate(self, dt: float) -> None:
        """Limit the control points where the current iterate Y (a pass's result or the
        accepted step) breaks the bounds, conservatively (module :mod:`.limiter`). Ẏ and the
        α-levels follow (Y_{n+1} − Y_n = Δt((1 − γ)Ẏ_n + γ Ẏ_{n+1}); qa = q_n + α (q − q_n)), so
        the passes go on from the limited state.

        Cheap test first: the bounds from U^n's neighbours (κ × the smallest ρ and ρe, (1 +
        slack) × the largest ρ and E) are computed once per step; an iterate inside them is
        inside the full bounds (their union with the low-order state's), so nothing else is
        computed. The low-order update is computed at most once per step, when an iterate fails
        the test. The limited state gets the totals of a conservative step
        (:meth:`_conserve`)."""
        lim = self._lim
        lim["conserved"] = False
        if lim["too_large"] is not None:
            return
        st = self.config.stabilization
        bounds, pairs = lim["bounds"], lim["pairs"]
        if not self._bounds_ready:
            self._conservative_into(self._y_n, lim["u_n"])
            L.neighbour_bounds_into(lim["u_n"], lim["row_ptr"], lim["cols"], st.limiter_bound,
                                    st.limiter_slack, bounds)
            self._bounds_ready = True
        self._conservative_into(self.block.q[0], lim["u_high"])
        exempt = self._exempt_sources()
        if not self._outside(bounds, exempt):
            return
        if not self._low_ready:
            if not self._merge_low_order(dt) or not self._outside(bounds, exempt):
                return
        n = pairs.limit_into(lim["u_high"], lim["u_low"], bounds, lim["u_lim"], exempt)
        while lim["split"] and n and self._own_part_where_drained(exempt, bounds):
            n = pairs.limit_into(lim["u_high"], lim["u_low"], bounds, lim["u_lim"], exempt)
        self.limited_points = max(self.limited_points, n)
        if n == 0:
            return
        rows = np.nonzero(pairs.changed)[0]
        if lim["split"]:
            self._add_coupling_part(rows[lim["sourced"][rows] & ~exempt[rows]])
        self._set_rows(rows, lim["u_lim"][rows], dt)
        lim["step_changed"] |= pairs.changed
        self._conserve(dt)
        lim["conserved"] = True

    def _exempt_sources(self) -> np.ndarray:
        """The points the limiting leaves to their sources (its ``exempt``, lim['exempt']): the
        coupling's source points, but where the coupling reported its part of this step's
        change (:meth:`split_source_increment`) not those whose own part, U(Y − ΔY_coupling)
        (lim['u_own']), is not admissible (ρ or ρe ≤ 0, or not finite): their lim['u_high'] is
        that part, limited as at any point, and the coupling's part is given back after
        (:meth:`_add_coupling_part`). Measured: the demo at an ambient 1 Pa, the fluid's own
        update took source point 230 inside the bar from p = 1 to 3688 and −3102 Pa in its
        passes, the drag's part 1e-4 of it."""
        lim = self._lim
        exempt = lim["exempt"]
        np.copyto(exempt, lim["sourced"])
        if not lim["split"]:
            return exempt
        *_, diff, part = lim["split_work"]
        if SS.own_part_into(self.block.q[0], lim["coupling_y"], lim["source_rows"], self.gas.R,
                            self.gas.cv, diff, part, lim["u_own"], lim["u_high"], exempt):
            lim["own_limited"] = True
        return exempt

    def _own_part_where_drained(self, exempt: np.ndarray, bounds: np.ndarray) -> bool:
        """After a limiting with ``exempt`` source points: the exempt points it drained (ρ or
        ρe below the smaller of U^H's and the lower bound: the pair fluxes are a global
        potential field, and the share of a limited pair's flux that goes back to its exempt
        end can exceed a near-vacuum point's content; the demo at 1000 Pa: point 187 from
        p = 1361 to −6.2e4 Pa at step 1) are limited by their own part from now on; whether
        there was one (the limiting is then redone)."""
        lim = self._lim
        drained = LF.drained(lim["u_high"], lim["u_lim"], bounds) & exempt & lim["pairs"].changed
        self._own_part_at(drained)
        return bool(drained.any())

    def _own_part_at(self, points: np.ndarray) -> None:
        """Limit the source ``points`` (bool) by their own part: lim['u_high'] there becomes
        lim['u_own'] and they are no longer exempt; lim['own_limited'] notes it."""
        lim = self._lim
        if not points.any():
            return
        lim["u_high"][points] = lim["u_own"][points]
        lim["exempt"][points] = False
        lim["own_limited"] = True

    def _add_coupling_part(self, rows: np.ndarray) -> None:
        """Give the source points ``rows`` limited by their own part (lim['u_lim']) the
        iterate's velocity, the drag's, and back the coupling's part of this step's change of
        temperature (lim['coupling_y'], the energy exchange's), at their limited ρ. Measured
        on the demo at 1 Pa: the coupling's part added as conservative amounts to a ρ the
        limiter lowered gave u = 9.7e3 m/s at step 2; its velocity change added to the
        limited velocity pumped the bar to a kinetic energy of 7545 J/m by step 12 (the
        velocity kept: 0.26 J/m, with lim['vel_kept'] holding it through the restoration)."""
        lim = self._lim
        u, dy = lim["u_lim"][rows], lim["coupling_y"][rows]
        rho = u[:, 0]
        vel = self.block.q[0][rows, 1:3].copy()
        temp = (u[:, 3] / rho - 0.5 * (u[:, 1:3] ** 2).sum(axis=1) / rho ** 2) / self.gas.cv
        temp += dy[:, 3]
        u[:, 1:3] = rho[:, None] * vel
        u[:, 3] = rho * (self.gas.cv * temp + 0.5 * (vel ** 2).sum(axis=1))
        lim["u_lim"][rows] = u

    def split_source_increment(self, lhs, delta: np.ndarray, scale: float,
                               bodies_momentum: np.ndarray) -> None:
        """Add the coupling's part of a pass's change of Y at the source points to
        lim['coupling_y']: ``scale`` (γ Δt) × (Δ − Δ_fluid), Δ_fluid = −lhs⁻¹ R_fluid the
        increment of the fluid's own residual (inertia, fluxes, stabilisation) through the same
        lumped left side ``lhs`` (n, 4, 4), the drag's included; the coupling's part is what
        its drag, energy exchange and condensation add. The limiter then bounds the fluid's
        part there and leaves the coupling's (:meth:`_own_part_at_sources`)."""
        lim = self._lim
        if lim is None or lhs is None or not lim["any_sourced"]:
            return
        rows = lim["source_rows"]
        a, b, *_ = lim["split_work"]
        m = rows.size
        SS.gather_system_into(lhs, lim["r_fluid"], rows, a, b)
        own = np.linalg.solve(a[:m], b[:m])         # LAPACK, as on the fancy-indexed copies
        SS.add_coupling_part_into(own, delta, self.block.fixed, rows, scale, lim["coupling_y"])
        # the bodies' momentum change in the step: the drag's momentum for the step's totals
        # (:meth:`_step_target`)
        if not lim["split"]:
            lim["bodies_momentum"][:] = 0.0
            lim["vel_kept"][lim["sourced"]] = True     # the drag's velocity (_own_part_at)
        lim["bodies_momentum"] += bodies_momentum
        lim["split"] = True

    def _merge_low_order(self, dt: float) -> bool:
        """Compute the low-order update and widen lim['bounds'] by its neighbourhood bounds;
        False (and lim['too_large'] set, for check()) if the step is too large for it."""
        lim, st = self._lim, self.config.stabilization
        courant, fastest = self._courant(dt)
        if courant > _COURANT_LIMITED:
            lim["too_large"] = (courant, fastest)   # check() stops the run with the reason
            return False
        bounds = lim["bounds"]
        self._low_order_into(dt)
        L.neighbour_bounds_into(lim["u_low"], lim["row_ptr"], lim["cols"], st.limiter_bound,
                                st.limiter_slack, lim["bounds_low"])
        np.minimum(bounds[:, :2], lim["bounds_low"][:, :2], out=bounds[:, :2])
        np.maximum(bounds[:, 2:], lim["bounds_low"][:, 2:], out=bounds[:, 2:])
        self._low_ready = True
        return True

    def _floor_sources(self, dt: float) -> None:
        """At the accepted step: hold the coupling's source points whose ρ or ρe fell below
        κ × the step start's at κ × their low-order state's, keeping their velocity
        (:mod:`.limiter_sources`), then give the state back the quadrature totals it had
        (:meth:`_restore_around`): the floor moves mass, momentum and energy between points,
        so the budget's books stay as the step left them. Not the conservative step's totals
        (:meth:`_step_target`): its rate is the last pass's residual, whose drag is not the
        implicit drag's realised change."""
        lim = self._lim
        if not lim["any_sourced"] or lim["too_large"] is not None:
            return
        u, below, kappa = lim["u_high"], lim["below"], self.config.stabilization.limiter_bound
        self._conservative_into(self.block.q[0], u)     # lim['u_n']: U^n, by _limit_iterate
        if not SS.below_floor_into(u, lim["u_n"], kappa, lim["sourced"], below):
            return
        if not self._low_ready and not self._merge_low_order(dt):
            return
        totals = self._quadrature_totals(self.block.q[0])
        rows = LF.floor_into(u, lim["u_low"], self.block.q[0][:, 1:3], kappa,
                             np.nonzero(below)[0], lim["u_lim"])
        if not rows.size:
            return
        self._set_rows(rows, lim["u_lim"][rows], dt)
        self.limited_points = max(self.limited_points, rows.size)
        below[:] = False
        below[rows] = True
        self._restore_around(below, totals, dt)

    def _outside(self, bounds: np.ndarray, exempt: np.ndarray) -> bool:
        """Whether the iterate lim['u_high'] breaks ``bounds`` at a point not ``exempt``."""
        lim = self._lim
        return LS.outside_free_into(lim["u_high"], bounds, exempt, lim["pairs"].outside) > 0

    def _courant(self, dt: float) -> tuple[float, int]:
        """Δt s_max / h_min of the step's start state, and the control point of s_max."""
        th, y = self._lim["thermo"], self._y_n
        self.gas.thermo_into(y[:, 0], y[:, 3], th)
        speed = self._restore_work().speed
        np.hypot(y[:, 1], y[:, 2], out=speed)
        speed += th[:, K.C_SOUND]
        i = int(np.argmax(speed))
        return dt * float(speed[i]) / self.h_min, i

    def _conserve(self, dt: float) -> None:
        """Give the limited iterate the totals of a conservative step (:meth:`_step_target`):
        the points the limiter changed in this step first; what they cannot take inside their
        bounds, with their graph neighbours, then theirs (up to ``_RESTORE_RINGS`` times)."""
        self._restore_around(self._lim["step_changed"], self._step_target(dt), dt)

    def _restore_around(self, flags: np.ndarray, target: np.ndarray, dt: float) -> None:
        """Give the iterate the quadrature totals ``target``: the ``flags`` points first, then
        with their graph neighbours, and so on (up to ``_RESTORE_RINGS`` times)."""
        lim = self._lim
        work = self._restore_work()
        for ring in range(_RESTORE_RINGS):
            n = LR.rows_of_into(flags, work.rows)
            if self._restore_totals(work.rows[:n], target, dt):
                return
            wider = work.rings[ring % 2]
            LR.grow_into(flags, lim["row_ptr"], lim["cols"], wider)   # every pair of a row in
            flags = wider

    def _step_target(self, dt: float) -> np.ndarray:
        """∫U^n + Δt S: the quadrature totals ∫U(Y_h) a conservative step ends with. S is what
        the boundaries and the couplings add per unit time, read off the last evaluation (whose
        residual, couplings' terms included, ``block.residual`` still holds): its free rows sum
        to ∫U̇ + Σ_s ∮F·n + ε − reactions + sources (:mod:`.budget`), so S = ∫U̇ − Σ R_free + ε
        is what makes them sum to zero, with the sides' fluxes exact (ε, the quasi-linear
        form's quadrature defect, left out). In a closed box S is (0, wall forces, 0): mass and
        energy end as they began. The high-order passes conserve ∫U only as far as they
        converge, and an iterate that went wild (p or T ≤ 0 at a control point) by much less."""
        lim = self._lim
        if lim["totals_n"] is None:
            lim["totals_n"] = self._whole_totals(self._y_n, np.empty(4))
        rate = self._inertia_sum - self.block.residual.sum(axis=0) + self._sides.defect
        if not lim["own_limited"]:
            return lim["totals_n"] + dt * rate
        # the drag's momentum as the bodies' change, not the last pass's evaluated drag
        own = self._inertia_sum[1:3] - lim["r_fluid"][:, 1:3].sum(axis=0)
        rate[1:3] = own + self._sides.defect[1:3]
        return lim["totals_n"] + dt * rate - np.concatenate(([0.0], lim["bodies_momentum"], [0.0]))

    def _set_rows(self, rows: np.ndarray, u: np.ndarray, dt: float) -> None:
        """Write the conservative states ``u`` (len(rows), 4) into Y at ``rows``; imposed
        velocity components stay imposed (ρ and E are kept, so mass and energy). Ẏ and the
        α-levels follow the change (Y_{n+1} − Y_n = Δt((1 − γ)Ẏ_n + γ Ẏ_{n+1}))
        (:func:`.limiter_restore.set_rows_into`)."""
        LR.set_rows_into(rows, u, self._row_state(), self._row_constants(dt))

    def _row_state(self) -> LR.RowState:
        b = self.block
        return LR.RowState(b.q[0], b.qa[0], b.q[1], b.qa[1], b.fixed, self._lim["vel_kept"])

    def _row_constants(self, dt: float) -> LR.RowConstants:
        a = self.levels
        return LR.RowConstants(self.gas.R, self.gas.cv, float(a.alpha_f), float(a.alpha_m),
                               float(a.gamma), float(dt))

    def _restore_work(self) -> LR.RestoreWork:
        """The restoration's work arrays, allocated at the first use."""
        if self._restore is None:
            self._restore = LR.restore_work(self.n_ctrl, self.nel)
        return self._restore

    def _restore_totals(self, rows: np.ndarray, target: np.ndarray, dt: float) -> bool:
        """Give the limited iterate the quadrature totals ∫U(Y_h) ``target`` (mass, momentum,
        energy; :meth:`_step_target`): the measure the high-order step conserves (its
        conservative inertia is ∫N_A U(Y_h)), which the pair fluxes, conservative in Σ m_i U(Y_i),
        do not keep (U is not linear in Y). On ``rows``, those that can take it inside their
        bounds: ρ and E scaled, the free velocity components shifted, by the defect over those
        rows' lumped totals. A row the correction would take outside its bounds is left out and
        the rest take its share; repeated, since U(Y_h) is not linear in the control values.
        Only the elements around ``rows`` change, so after one evaluation of the whole field the
        totals are followed there (:func:`.limiter.element_totals`). ``self.totals_defect``:
        what is left; returns whether it is round-off."""
        lim = self._lim
        work = self._restore_work()
        whole = self._whole_totals(self.block.q[0], work.whole)
        return bool(LR.restore_totals_into(
            rows, target, whole, self._row_state(), self._row_constants(dt), lim["mass"],
            lim["bounds"], self.tables, work, self.totals_defect))

    def _whole_totals(self, y: np.ndarray, out: np.ndarray) -> np.ndarray:
        """:meth:`_quadrature_totals` of ``y`` in ``out[:4]`` for the limiter (an ideal gas): the
        same bits in one kernel (:func:`.limiter_states.whole_totals_into`)."""
        LS.whole_totals_into(y, self.elem_ctrl, self.elem_tab, self.tab_N, self.qp_weights,
                             self.gas.R, self.gas.cv, self._totals_scratch, out)
        return out[:4]

    def _state_u_into(self, y: np.ndarray, out_u: np.ndarray) -> None:
        """U at the quadrature points of the control-point state ``y``."""
        K.interpolate_qp_into(y, self.elem_ctrl, self.elem_tab, self.tab_N, self._yk)
        self.gas.thermo_into(self._yk[:, 0], self._yk[:, 3], self._thermo_k)
        K.conservative_rate_into(self._yk, self._thermo_k, self._u_n, self._udot_n, 1.0,
                                 self.levels.gamma, 0.0, out_u, self._inertia)

    def project_gas_only(self, fluid_weight) -> None:
        """Project the initial state again onto the gas alone (``fluid_weight(points)``: 0
        inside the bodies; :func:`.initial.project_initial_state`), before the first step; the
        rows a boundary fixes keep their imposed values."""
        y = project_initial_state(self.space, self.gas, self.config, fluid_weight)
        free = ~self.block.fixed
        self.block.q[0][free] = y[free]
        self.block.q[1][...] = 0.0
        self.block.reset_levels()
        np.copyto(self._y_n, self.block.q[0])
        if self._conservative:
            self._state_u_into(self.block.q[0], self._u_n)

    # -- the BackgroundSolver contract ----------------------------------------------------------

    def bounds(self):
        return self.config.bounds()

    def residual_options(self, dt: float) -> K.ResidualOptions:
        """The residual kernel's scalar options for a step ``dt`` [s]."""
        st = self.config.stabilization
        return K.residual_options(
            mu=self.config.mu, kappa=self.config.kappa, dt=dt, tau_kind=_TAU[st.tau],
            tau_iters=st.tau_iterations, dc_kind=_DC[st.dc], yzb_scale=st.yzb_scale,
            c_dc=st.c_dc, cap_kind=_CAP[st.cap] if st.k_cap else K.CAP_NONE,
            cap_factor=st.cap_factor, use_inertia=self._conservative)

    def residual_into(self, t: float, dt: float) -> Tangent:
        if self._lim is not None:
            self._limit_iterate(float(dt))
        y = self.block.qa[0]
        yd = self.block.qa[1]
        K.interpolate_qp_into(y, self.elem_ctrl, self.elem_tab, self.tab_N, self._yq)
        self.gas.thermo_into(self._yq[:, 0], self._yq[:, 3], self._thermo_q)
        st = self.config.stabilization
        if self._conservative:
            K.interpolate_qp_into(self.block.q[0], self.elem_ctrl, self.elem_tab, self.tab_N,
                                  self._yk)
            self.gas.thermo_into(self._yk[:, 0], self._yk[:, 3], self._thermo_k)
            K.conservative_rate_into(self._yk, self._thermo_k, self._u_n, self._udot_n,
                                     float(dt), self.levels.gamma, self.levels.alpha_m, self._u_k,
                                     self._inertia)
        K.fluid_residual_into(y, yd, self.tables, self._thermo_q, self.yref,
                              self.residual_options(dt), self._inertia, self.dc_weight_q,
                              self.supg_weight_q, self.block.residual, self._mass, self.nu_q)
        res = self.block.residual
        sides = self._sides
        sides.begin(y, self.block.q[0], dt)
        if self._conservative:
            np.dot(self.qp_weights, self._inertia, out=self._inertia_sum)
        else:
            np.einsum("akl,al->k", self._mass, yd, out=self._inertia_sum)
        sides.finish(res, self._inertia_sum)
        if self._ff is not None:
            ff = self._ff
            K.interpolate_points_into(y, ff.idx, ff.val, ff.y)
            self.gas.thermo_into(ff.y[:, 0], ff.y[:, 3], ff.thermo)
            for s, seg in ff.segments:         # one side at a time: its term goes to its budget
                before = res.sum(axis=0)
                K.farfield_flux_into(y, ff.idx[seg], ff.val[seg], ff.normals[seg],
                                     ff.weights[seg], ff.thermo[seg], ff.yext,
                                     self.config.farfield_epsilon, max(st.tau_iterations, 20),
                                     self._free, res)
                sides.farfield[s] = res.sum(axis=0) - before
        self.constrain(res)
        if self._lim is not None:
            np.copyto(self._lim["r_fluid"], res)    # before a coupling adds its terms
        return self._tangent

    def mark_source_points(self, points: np.ndarray) -> None:
        """The control points (bool mask (n_ctrl,)) a coupling adds a source to, from the next
        limiting on: the limiter holds them to no bounds in the passes (nor reads their state as a
        violation), and at the accepted step to a floor only (ρ, ρe at least κ × the point's
        low-order state's once they fell below κ × the step start's; :mod:`.limiter_sources`). A
        penalty's stiff drag and energy exchange take them, within one step, outside their
        neighbours' bounds of U^n and of the source-free low-order update, and the corrector's
        passes overshoot there before they converge: limited in the passes, the drag work on a plate
        moving through still air was +3971 J/m instead of −1.098 (docs/verification/fluid.md §5). A
        non-finite one is left to ``check()``, which stops the run (an explicit drag past its step
        limit). Where the coupling reports its part of the update (:meth:`split_source_increment`,
        the implicit drag), a source point whose own part and iterate are both inadmissible, or
        that the pair limiting drained, is limited by its own part and keeps the drag's velocity
        (:meth:`_exempt_sources`). Replaces the last call's."""
        if self._lim is not None:
            lim = self._lim
            np.copyto(lim["sourced"], points)
            buffer = lim["split_work"][2]
            lim["source_rows"] = buffer[:LR.rows_of_into(points, buffer)]
            lim["any_sourced"] = lim["source_rows"].size > 0

    def hold_velocities(self, points: np.ndarray) -> None:
        """The control points (indices) whose velocity a strong coupling slaves a body to, from
        the next limiting on: the limiter keeps their velocity (ρ and E are still limited), so
        the body keeps moving with the fluid's control velocities. Replaces the last call's."""
        if self._lim is None:
            return
        kept = self._lim["vel_kept"]
        np.copyto(kept, self.block.fixed[:, 1:3])
        kept[points] = True

    def constrain(self, residual: np.ndarray) -> None:
        """Add the fixed rows of ``residual`` to their sides' reactions, then zero them."""
        self._sides.constrain(residual, self._free)

    def boundary_rates(self, mass: np.ndarray | None = None) -> BoundaryRates:
        """Per side and the quadrature defect of the last pass, its reactions completed with
        that pass's update (:mod:`.budget`)."""
        lhs = self._mass if mass is None else mass
        return BoundaryRates(sides=self._sides.rates(self.block.q[0], lhs, self.levels),
                             defect=self._sides.defect.copy())

    def accept_step(self, t_new: float, dt: float) -> None:
        """Limit the step (``stabilization.limiter``), then commit U and U̇ at the quadrature
        points for the conservative inertia."""
        if self._lim is not None:
            self._limit_iterate(float(dt))
            self._floor_sources(float(dt))
            lim = self._lim
            if lim["step_changed"].any() and not lim["conserved"]:
                # the limiter acted in a pass: the accepted state gets the conservative totals
                # even where it is inside its bounds (the wild pass's defect is carried)
                self._conserve(float(dt))
            lim["step_changed"][:] = False
            lim["totals_n"] = None
            if lim["split"]:
                lim["coupling_y"][...] = 0.0
                lim["split"] = lim["own_limited"] = False
                np.copyto(lim["vel_kept"], self.block.fixed[:, 1:3])
            self._bounds_ready = False
            self._low_ready = False
        np.copyto(self._y_n, self.block.q[0])
        if not self._conservative:
            return
        K.interpolate_qp_into(self.block.q[0], self.elem_ctrl, self.elem_tab, self.tab_N,
                              self._yk)
        self.gas.thermo_into(self._yk[:, 0], self._yk[:, 3], self._thermo_k)
        self._remember_totals(self.block.q[0], self._yk, self._thermo_k)  # for integrals()
        K.conservative_rate_into(self._yk, self._thermo_k, self._u_n, self._udot_n, float(dt),
                                 self.levels.gamma, 1.0, self._u_k, self._inertia)
        np.copyto(self._u_n, self._u_k)
        np.copyto(self._udot_n, self._inertia)

    @property
    def quadrature_points(self) -> np.ndarray:
        """(nel * nq, 2) positions of the residual's quadrature points [m], row e * nq + q."""
        if self._qp_x is None:
            xq = np.empty((self.qp_weights.size, 4))
            K.interpolate_qp_into(np.pad(self.control_points, ((0, 0), (0, 2))), self.elem_ctrl,
                                  self.elem_tab, self.tab_N, xq)
            self._qp_x = xq[:, :2].copy()
        return self._qp_x

    def capturing_points(self) -> np.ndarray:
        """The residual's quadrature points (:attr:`quadrature_points`): the DC viscosity is
        computed, and may be scaled, at each."""
        return self.quadrature_points

    def scale_capturing(self, weights: np.ndarray) -> None:
        """Multiply the discontinuity-capturing viscosity at each quadrature point and for each
        conservation row (mass, momentum x, y, energy) by ``weights`` ((nel * nq, 4), or
        (nel * nq,) for all rows alike; in [0, 1]) from the next evaluation on (1: as computed)."""
        w = np.asarray(weights, float)
        np.copyto(self.dc_weight_q, w[:, None] if w.ndim == 1 else w)

    def scale_supg(self, weights: np.ndarray) -> None:
        """Multiply each row (mass, momentum x, y, energy) of the strong residual the SUPG term
        sees, at each quadrature point (:meth:`capturing_points`), by ``weights`` ((nel * nq,
        4), or (nel * nq,) for all rows alike; in [0, 1]) from the next evaluation on (1: as
        computed)."""
        w = np.asarray(weights, float)
        np.copyto(self.supg_weight_q, w[:, None] if w.ndim == 1 else w)

    def basis_at(self, points, gradients: bool = False):
        return self.space.basis_at(points, gradients)

    def point_residual_into(self, points, weights, out_residual, out_mass) -> None:
        """Galerkin terms at weighted points (inertia A0(Y)Ẏ, inviscid and viscous fluxes)."""
        pts = np.asarray(points, float).reshape(-1, 2)
        idx, val, grad, inside = self.space.basis_at(pts, gradients=True)
        w = np.where(inside, np.asarray(weights, float), 0.0)
        y = self.block.qa[0]
        yp = np.empty((pts.shape[0], 4))
        K.interpolate_points_into(y, idx, val, yp)
        # points outside carry zero weight; give them a harmless state for the gas model
        yp[~inside] = y[0]
        th = np.empty((pts.shape[0], K.N_THERMO))
        self.gas.thermo_into(yp[:, 0], yp[:, 3], th)
        K.point_residual_into(y, self.block.qa[1], idx, val, grad, w, th, self.config.mu,
                              self.config.kappa, self._free, out_residual, out_mass)

    def stable_dt(self) -> DtLimit:
        y = self.block.q[0]
        self.gas.thermo_into(y[:, 0], y[:, 3], self._thermo_c)
        s = K.max_wave_speed(y, self._thermo_c)
        if not math.isfinite(s):
            return DtLimit(math.nan, "fluid CFL (non-finite state)")
        if s <= 0.0:
            return DtLimit(math.inf, "fluid CFL (no waves)")
        return DtLimit(self.config.cfl * self.h_min / s, "fluid CFL")

    def check(self, step: int, t: float, dt: float) -> None:
        if self._lim is not None and self._lim["too_large"] is not None:
            courant, i = self._lim["too_large"]
            x = self.space.control_points[i]
            lim = self.stable_dt()
            raise InstabilityError(
                f"a step too large for the bound-preserving limiter (Courant number "
                f"{courant:.3g} > 1 in a step it had to act in; it was left out there)",
                step=step, time=t, dt=dt, stable_dt=lim.dt if math.isfinite(lim.dt) else None,
                where=f"the fastest wave, at control point {i} near (x, y) = ({x[0]:.6g}, "
                      f"{x[1]:.6g}) m, at the step's start",
                hint="lower background.cfl (or time.dt) to a Courant number of at most 1: the "
                     "limiter keeps the state positive and right only for a CFL-type step "
                     "(docs/verification/fluid.md §5)")
        y = self.block.q[0]
        with np.errstate(all="ignore"):
            self.gas.thermo_into(y[:, 0], y[:, 3], self._thermo_c)
        i, code = K.first_bad_point(y, self._thermo_c)
        if i < 0:
            return
        x = self.space.control_points[i]
        lim = self.stable_dt()
        vals = ", ".join(f"{n} = {v:.6g}" for n, v in zip(COMPONENTS, y[i]))
        raise InstabilityError(
            f"fluid {_BAD[code]} ({vals}, rho = {self._thermo_c[i, K.RHO]:.6g})", step=step,
            time=t, where=f"control point {i} near (x, y) = ({x[0]:.6g}, {x[1]:.6g}) m",
            stable_dt=lim.dt if math.isfinite(lim.dt) else None, dt=dt, hint=self._remedy(i))

    def _remedy(self, point: int) -> str:
        """Advice for a bad state at control point ``point``: only what was measured to cure it
        (docs/verification/fluid.md §5). A smaller step, a finer grid and a larger YZβ
        multiplier were not (issue 15: the point blast and the 1e5 jumps still stopped with each
        of them). The coupling adds its own (``explain_instability``: the explicit drag's
        step limit)."""
        if self._lim is None and self.gas.name == "ideal":
            return ("turn on stabilization.limiter (measured: it carries the cylindrical Sedov "
                    "blast and the planar 1e5 pressure jump that stop here at step 1 to their "
                    "end; docs/verification/fluid.md §5)")
        if self._lim is None:
            return (f"no fluid setting is known to cure it for the gas {self.gas.name!r} (the "
                    "bound-preserving limiter needs an ideal gas)")
        if self._lim["sourced"][point]:
            return ("the point is one a coupling's source acts on: the bound-preserving "
                    "limiter bounds the fluid's own part of its update where the coupling "
                    "reports its part (the implicit drag), holds it to a floor at the accepted "
                    "step, and leaves it to that source where its state is not finite or "
                    "diverged far below zero; no fluid setting is known to cure it")
        return ("the bound-preserving limiter was on, so this state most likely came from "
                "outside the fluid's update (a coupling's constraint, or a restart); no fluid "
                "setting is known to cure it")

    def _quadrature_totals(self, y: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """∫U(Y_h) (mass, momentum x, y, energy) of the control-point state ``y`` by the
        residual's quadrature (``self._yq`` and ``self._thermo_q`` hold its points after), in
        ``out[:4]`` (``out``: (5,), all of ``TOTALS``) or a new array."""
        K.interpolate_qp_into(y, self.elem_ctrl, self.elem_tab, self.tab_N, self._yq)
        self.gas.thermo_into(self._yq[:, 0], self._yq[:, 3], self._thermo_q)
        if out is None:
            out = np.empty(len(TOTALS))
        quadrature_totals_into(self.qp_weights, self._yq, self._thermo_q, self._totals_scratch,
                               out)
        return out[:4]

    def _remember_totals(self, y: np.ndarray, yq: np.ndarray, thermo: np.ndarray) -> None:
        """Keep ∫U of ``y`` from its quadrature points' state ``yq`` and table ``thermo``."""
        quadrature_totals_into(self.qp_weights, yq, thermo, self._totals_scratch, self._totals)
        if self._totals_of is None:
            self._totals_of = np.empty_like(y)
        np.copyto(self._totals_of, y)

    def integrals(self) -> dict[str, float]:
        y = self.block.q[0]
        # the budget reads them at every step, the series again: the accepted state's were
        # kept by accept_step (the same points and table); recomputed when Y's bits changed
        if self._totals_of is None or not np.array_equal(y.view(np.uint64),
                                                         self._totals_of.view(np.uint64)):
            K.interpolate_qp_into(y, self.elem_ctrl, self.elem_tab, self.tab_N, self._yq)
            self.gas.thermo_into(self._yq[:, 0], self._yq[:, 3], self._thermo_q)
            self._remember_totals(y, self._yq, self._thermo_q)
        return dict(zip(TOTALS, self._totals.tolist()))

    # -- evaluation and output ------------------------------------------------------------------

    def state_at(self, points, level: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(Y (m, 4), thermodynamic table (m, 7)) at points; ``level`` uses the α-level state."""
        pts = np.asarray(points, float).reshape(-1, 2)
        idx, val, _, inside = self.space.basis_at(pts)
        if not inside.all():
            k = int(np.nonzero(~inside)[0][0])
            lo, hi = self.bounds()
            raise SceneError("points", "point outside the background domain",
                             value=pts[k].tolist(), hint=f"the domain is {lo.tolist()}–"
                                                         f"{hi.tolist()}")
        y = self.block.qa[0] if level else self.block.q[0]
        yp = np.empty((pts.shape[0], 4))
        K.interpolate_points_into(y, idx, val, yp)
        th = np.empty((pts.shape[0], K.N_THERMO))
        self.gas.thermo_into(yp[:, 0], yp[:, 3], th)
        return yp, th

    def density_at(self, points) -> np.ndarray:
        _, th = self.state_at(points, level=True)
        return th[:, K.RHO].copy()

    @staticmethod
    def _field(name: str, y: np.ndarray, th: np.ndarray) -> np.ndarray:
        if name in ("p", "u1", "u2", "T"):
            return y[:, COMPONENTS.index(name)].copy()
        if name == "rho":
            return th[:, K.RHO].copy()
        if name == "e":
            return th[:, K.E_INT].copy()
        if name == "u":
            return y[:, 1:3].copy()
        speed = np.hypot(y[:, 1], y[:, 2])
        if name == "speed":
            return speed
        if name == "mach":
            return speed / th[:, K.C_SOUND]
        raise SceneError("probe", "unknown fluid field", value=name,
                         hint=did_you_mean(name, PROBE_FIELDS))

    def probe(self, name: str, points) -> np.ndarray:
        if name not in PROBE_FIELDS:
            raise SceneError("probe", "unknown fluid field", value=name,
                             hint=did_you_mean(name, PROBE_FIELDS))
        y, th = self.state_at(points)
        return self._field(name, y, th)

    def field_mesh(self, refinement: int = 2):
        """meshio.Mesh of quads, ``refinement`` sub-cells per element edge, with point data
        p, rho, u (m, 2), T, speed, mach."""
        import meshio

        r = max(int(refinement), 1)
        sp = self.space
        xs = np.linspace(sp.lower[0], sp.upper[0], sp.nx * r + 1)
        ys = np.linspace(sp.lower[1], sp.upper[1], sp.ny * r + 1)
        gx, gy = np.meshgrid(xs, ys, indexing="xy")
        pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
        y, th = self.state_at(pts)
        n = xs.size
        i, j = np.meshgrid(np.arange(xs.size - 1), np.arange(ys.size - 1), indexing="xy")
        a = (i + n * j).ravel()
        cells = np.stack([a, a + 1, a + 1 + n, a + n], axis=1)
        data = {name: self._field(name, y, th) for name in ("p", "rho", "u", "T", "speed",
                                                            "mach")}
        return meshio.Mesh(pts, [("quad", cells)], point_data=data)

    # -- checkpoint -----------------------------------------------------------------------------

    def _state_arrays(self) -> dict[str, np.ndarray]:
        arrays = self.block.state_arrays(("Y", "Ydot"))
        if self._conservative:
            arrays.update(U_qp=self._u_n, Udot_qp=self._udot_n)
        return arrays

    def state_dict(self) -> dict:
        return copies(self._state_arrays())

    def load_state_dict(self, state: dict) -> None:
        load_state_into(state, self._state_arrays(), "IGA fluid")
        self.block.reset_levels()
        np.copyto(self._y_n, self.block.q[0])
