"""The contracts between the pieces of a simulation.

Units are SI throughout. ``d`` is the spatial dimension (2 for the shipped examples; arrays carry
it so that 3D is an extension of kernels). In 2D, "per point" extensive quantities (mass, force,
volume) are per unit thickness: kg/m, N/m, m²/m.

Who talks to whom (see ``docs/architecture.md``):

* A :class:`CouplingOperator` combines one optional :class:`BackgroundSolver` and any number of
  :class:`ForegroundSolid` objects into a :class:`System`: the blocks of unknowns the
  :class:`TimeIntegrator` advances and the residual that joins them.
* Solids call a :class:`Material` and an optional :class:`DamageModel`; neither knows which solid
  calls it.
* No solver knows how it is coupled; a coupling reaches solvers only through these methods.

A class that misses an abstract method fails when it is built, with an :class:`InterfaceError`
that names the missing methods (see ``core/registry.py``).
"""

from __future__ import annotations

import abc
import math

import attrs
import numpy as np

from .blocks import Block, DtLimit, Tangent
from .levels import StepLevels


class Checkpointable(abc.ABC):
    """State that a checkpoint must hold for a bit-identical restart."""

    @abc.abstractmethod
    def state_dict(self) -> dict:
        """Every array and scalar needed to resume, as ``{name: np.ndarray | float | int}``.

        Block arrays are included by the owner; values must be copies or views that the caller
        may write to HDF5 immediately.
        """

    @abc.abstractmethod
    def load_state_dict(self, state: dict) -> None:
        """Restore from :meth:`state_dict` output, in place (block arrays keep their identity)."""


class System(Checkpointable):
    """The discrete problem the integrator advances: blocks and their joint residual."""

    blocks: list[Block]
    #: a background that nothing in the system couples to and whose update is explicit
    #: (:attr:`BackgroundSolver.explicit_update`): the integrator sets its block to its
    #: :meth:`~BackgroundSolver.explicit_state_into` instead of solving the corrector passes
    #: (None, the default: every block goes through the passes)
    explicit_background: BackgroundSolver | None = None

    def begin_step(self, t: float, dt: float) -> None:
        """Called once before the predictor (a strong coupling predicts its slaved points here)."""

    @abc.abstractmethod
    def evaluate(self, t: float, dt: float) -> dict[str, Tangent]:
        """Fill ``block.residual`` of every block from the α-level states ``block.qa``.

        ``t`` is the α_f-level time ``t_n + α_f Δt``. Returns each block's lumped
        :class:`Tangent`, keyed by block name. Residual convention: ``LHS Δ = −R``.
        """

    def solve_increments(self, tangents: dict, dt: float, levels: StepLevels,
                         deltas: dict) -> bool:
        """Optionally solve ``LHS Δ = −R`` for all blocks jointly; return True if done.

        ``deltas`` maps block names to preallocated (n, k) arrays to fill; ``levels`` are the
        integrator's :class:`~blastfsi.core.levels.StepLevels`. The default (False)
        lets the integrator solve each block on its own with its lumped tangent. A coupling
        whose blocks are joined by a stiff term solves them together here (the penalty does).
        """
        return False

    def after_pass(self, t: float, dt: float) -> None:
        """Called after each corrector pass's update (a strong coupling updates slaved points)."""

    @abc.abstractmethod
    def accept_step(self, t_new: float, dt: float) -> None:
        """Commit history variables (stress, plastic strain, damage) after the last pass."""

    @abc.abstractmethod
    def stable_dt(self) -> list[DtLimit]:
        """Stability limits at the current state; the integrator's driver takes the minimum."""

    def check(self, step: int, t: float, dt: float) -> None:
        """Raise :class:`~blastfsi.core.errors.InstabilityError` at the first bad value."""

    def integrals(self) -> dict[str, float]:
        """Scalars for the time series (budgets, probes): ``{name: value}``."""
        return {}

    def explain_instability(self, err, dt: float):
        """Return ``err``, or a more telling InstabilityError naming the limit that was broken."""
        return err


def budget_quantities(dim: int) -> tuple[str, ...]:
    """The conserved totals of a budget in ``dim`` dimensions, in the order of
    :class:`BoundaryRates` arrays: ``mass``, ``momentum_x`` .. (one per axis), ``energy``."""
    return ("mass", *(f"momentum_{'xyz'[i]}" for i in range(dim)), "energy")


@attrs.frozen
class BoundaryRates:
    """What a background's boundary adds to its totals per unit time, at one evaluation.

    ``sides`` maps each side name to an array (d + 2,) over :func:`budget_quantities` [kg/s,
    N (d of them), W; per unit thickness in 2D]: the force and power the boundary exerts *on
    the fluid* (a wall's load is its negative). ``defect`` (d + 2,) is the part of the
    residual's sum that the discrete form does not carry to the boundary (zero for a form that
    conserves exactly), so that a converged step has ∫U̇ = Σ sides − defect.
    """

    sides: dict[str, np.ndarray]
    defect: np.ndarray


class BackgroundSolver(Checkpointable):
    """A field solver on a fixed background grid (the IGA fluid).

    The unknowns are one order-1 :class:`Block` (``self.block``) of shape (n_ctrl, n_fields),
    e.g. Y = (p [Pa], u_1, u_2 [m/s], T [K]) at the control points.
    """

    dim: int
    block: Block
    #: the step levels of the integrator it was built for (its build's ``levels``)
    levels: StepLevels
    #: the smallest element size [m]; NaN: the background has none to give (the multi-rate
    #: resolution warning, coupling/multirate.py, then checks nothing)
    h_min: float = math.nan
    #: indices of the velocity components inside ``block`` columns (length d)
    velocity_components: tuple[int, ...]
    #: residual rows of the momentum equations (length d), where couplings add forces
    momentum_rows: tuple[int, ...]
    #: residual row of the total-energy equation, where a coupling adds the power of its forces
    #: (None: the background has no energy equation)
    energy_row: int | None = None
    #: column of ``block`` holding the pressure [Pa] (a strong coupling needs the fluid traction)
    pressure_component: int
    #: (n_ctrl, d) control-point locations (Greville abscissae for B-splines) [m]: a linear
    #: field sampled there and interpolated with the basis is reproduced exactly
    control_points: np.ndarray
    #: True: the step is an explicit update to a state the background computes itself from
    #: ``q[0]`` at t_n, its residual only steering the block onto it. Alone in a system it is
    #: then advanced by :meth:`explicit_state_into` (``System.explicit_background``)
    explicit_update: bool = False

    @abc.abstractmethod
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners (d,) of the background domain [m]."""

    @abc.abstractmethod
    def residual_into(self, t: float, dt: float) -> Tangent:
        """Fill ``self.block.residual`` from ``self.block.qa`` over the whole domain.

        Returns the lumped tangent: ``by_order[1]`` of shape (n_ctrl, n_fields, n_fields).
        Rows with ``block.fixed`` set must have zero residual (zeroed by :meth:`constrain`).
        """

    def constrain(self, residual: np.ndarray) -> None:
        """Zero the rows of ``residual`` (n_ctrl, n_fields) that ``block.fixed`` constrains.

        A coupling that adds to the block's residual calls this instead of zeroing the rows
        itself: a solver that reports :meth:`boundary_rates` first adds the rows to its
        boundary's reaction (the constraint carries what the coupling put there).
        """
        residual[self.block.fixed] = 0.0

    def boundary_rates(self, mass: np.ndarray | None = None) -> BoundaryRates | None:
        """The boundary's :class:`BoundaryRates` for the step just taken: the last pass's
        evaluation (after every :meth:`constrain` of that pass) with the fixed rows' share of
        that pass's update added. ``mass`` is the lumped ∂R/∂Ẏ (n_ctrl, n_fields, n_fields)
        the update was solved with when a coupling changed it (default: the solver's own
        tangent). Called after ``accept_step``. None (the default) where the solver does not
        report them, and then the system's budget leaves its boundary columns out."""
        return None

    @abc.abstractmethod
    def basis_at(self, points: np.ndarray, gradients: bool = False):
        """Background basis at points (m, d) [m].

        Returns ``(indices, values, grads, inside)``: ``indices`` (m, n_local) int64 control-point
        indices, ``values`` (m, n_local) basis values N_A(x_P), ``grads`` (m, n_local, d) [1/m]
        or ``None`` unless asked, ``inside`` (m,) bool. Rows of points outside the domain are zero.
        """

    @abc.abstractmethod
    def point_residual_into(self, points: np.ndarray, weights: np.ndarray,
                            out_residual: np.ndarray, out_mass: np.ndarray) -> None:
        """Add the Galerkin fluid residual, in the quasi-linear (strong) form of
        ``residual_into``, integrated by quadrature on weighted points.

        ``points`` (m, d) [m], ``weights`` (m,) [m^d]; adds to ``out_residual``
        (n_ctrl, n_fields) and to the lumped ``out_mass`` (n_ctrl, n_fields, n_fields), at the
        α-level state. A strong coupling subtracts the fictitious fluid over the solid this way
        (and restores the weak form of the pressure term itself, see ``coupling/strong.py``).
        """

    def explicit_state_into(self, t: float, dt: float, out: np.ndarray) -> None:
        """Write the block's state at ``t + dt`` (n_ctrl, n_fields) into ``out`` from ``q[0]``
        at ``t``, with no coupling: the state the corrector passes would land on. Only a
        background with :attr:`explicit_update` implements it; :meth:`accept_step` follows."""
        raise NotImplementedError(f"{type(self).__name__} has no explicit update")

    @abc.abstractmethod
    def stable_dt(self) -> DtLimit:
        """CFL limit at the current state [s]."""

    @abc.abstractmethod
    def check(self, step: int, t: float, dt: float) -> None:
        """Raise InstabilityError at the first non-finite or negative p, T or ρ."""

    def accept_step(self, t_new: float, dt: float) -> None:
        """Nothing by default: the fluid carries no history beyond its block."""

    def capturing_points(self) -> np.ndarray | None:
        """Positions (m, d) [m] at which the background's shock-capturing viscosity acts, one row
        per weight of :meth:`scale_capturing`; None (the default): it has none a coupling may
        scale (a coupling then needs ``capturing_in_bodies = "all"``)."""
        return None

    def scale_capturing(self, weights: np.ndarray) -> None:
        """Multiply the capturing viscosity at each of :meth:`capturing_points` and for each
        conservation row by ``weights`` ((m, n_rows) or (m,), in [0, 1]) from the next
        evaluation on. Only a background that gives capturing points implements it."""
        raise NotImplementedError(f"{type(self).__name__} has no capturing to scale")

    def scale_supg(self, weights: np.ndarray) -> None:
        """Multiply each conservation row of the residual the streamline-upwind (SUPG) term
        sees, at each of :meth:`capturing_points`, by ``weights`` ((m, n_rows) or (m,), in [0,
        1]) from the next evaluation on. Only a background that gives capturing points and has
        an SUPG term implements it."""
        raise NotImplementedError(f"{type(self).__name__} has no SUPG term to scale")

    def mark_source_points(self, points: np.ndarray) -> None:
        """The control points (bool mask) a coupling adds a source to (a penalty's drag and
        energy exchange), from the next correction on: a background that corrects its state
        after the update (a bound-preserving limiter) must leave them to the source, whose
        state there its own bounds do not know. The default has no such correction."""
        return None

    def split_source_increment(self, lhs, delta: np.ndarray, scale: float,
                               bodies_momentum: np.ndarray) -> None:
        """After a coupled pass's solve: ``delta`` (n, k) is the background's increment of
        ``LHS Δ = −R``, ``lhs`` (n, k, k) the lumped left side it was solved with, ``scale``
        what turns Δ into the state's change (γ Δt) and ``bodies_momentum`` (d,) the bodies'
        momentum change in the pass. A background whose correction bounds its own update at
        the source points (:meth:`mark_source_points`) separates the coupling's part from it.
        The default has no such correction."""
        return None

    def hold_velocities(self, points: np.ndarray) -> None:
        """The control points (indices) whose velocity a strong coupling slaves a body to: a
        background that corrects its state after the update (a bound-preserving limiter) must
        leave their velocity as the update made it. The default has no such correction."""
        return None

    @abc.abstractmethod
    def integrals(self) -> dict[str, float]:
        """Totals over the domain: ``mass`` [kg/m], ``momentum_x``.. [kg/s], ``energy`` [J/m]
        (the keys of :func:`budget_quantities`), optionally ``momentum_magnitude`` ∫ρ|u| [kg/s],
        the scale of the system's momentum budget."""

    @abc.abstractmethod
    def density_at(self, points: np.ndarray) -> np.ndarray:
        """Gas density (m,) [kg/m³] at points (m, d), from the α-level state."""

    @abc.abstractmethod
    def probe(self, name: str, points: np.ndarray) -> np.ndarray:
        """Field ``name`` (``"p"``, ``"rho"``, ``"speed"``, ...) at points (m, d), from ``q``."""

    @abc.abstractmethod
    def field_mesh(self, refinement: int = 2):
        """A ``meshio.Mesh`` with point data (p, rho, u, T, speed, mach) on a refined grid."""


class ForegroundSolid(Checkpointable):
    """A body discretised as a point cloud (PD, RKPM).

    The unknowns are the displacements, an order-2 :class:`Block` (``self.block``) of shape
    (n_points, d): ``q[0]`` displacement [m], ``q[1]`` velocity [m/s], ``q[2]`` acceleration.
    """

    dim: int
    block: Block
    #: the step levels of the integrator it was built for (its build's ``levels``)
    levels: StepLevels
    #: reference positions (n, d) [m]
    reference_positions: np.ndarray
    #: reference volumes (n,) [m^d]
    volumes: np.ndarray
    #: lumped masses (n,) [kg] (per unit thickness in 2D)
    masses: np.ndarray
    #: nominal point spacing h [m], used by penalty couplings
    spacing: float
    #: Young's modulus E [Pa] of the material, used by penalty couplings
    youngs_modulus: float
    #: True when a damage model is attached
    has_damage: bool

    @abc.abstractmethod
    def internal_force_into(self, t: float, dt: float, out: np.ndarray) -> None:
        """Write the internal plus external force per point (n, d) [N] into ``out``.

        Uses ``block.qa[0]`` (displacement at α_f) and ``block.qa[1]`` (velocity at α_f), and the
        history at ``t_n`` (incremental materials advance over ``dt`` from it). Trial history is
        kept until :meth:`accept_step` commits it.
        """

    @abc.abstractmethod
    def accept_step(self, t_new: float, dt: float) -> None:
        """Commit trial history and damage; recompute what damage growth invalidates."""

    @abc.abstractmethod
    def stable_dt(self) -> DtLimit:
        """Stable time step of the solid alone [s]."""

    @abc.abstractmethod
    def damage(self) -> np.ndarray:
        """Point damage (n,) in [0, 1] (zeros without a damage model)."""

    @abc.abstractmethod
    def point_data(self) -> dict[str, np.ndarray]:
        """Arrays per point for output (displacement, velocity, damage, plastic strain, ...)."""

    def wave_speed(self) -> float:
        """The body's P-wave speed c_p [m/s]; NaN by default: unknown (the multi-rate
        resolution warning, coupling/multirate.py, then skips the body)."""
        return math.nan

    def strain_energy(self) -> float:
        """Energy the body holds or has dissipated beyond the kinetic [J/m]: elastic strain
        energy plus plastic and damage dissipation (the stress work accumulated since the start
        for incremental materials). NaN by default, which leaves the body's energy out of the
        system's budget (its ``energy`` columns read NaN)."""
        return math.nan

    def positions(self, level: bool = False) -> np.ndarray:
        """Current positions (n, d): reference plus ``q[0]`` (``qa[0]`` when ``level``)."""
        disp = self.block.qa[0] if level else self.block.q[0]
        return self.reference_positions + disp

    def check(self, step: int, t: float, dt: float) -> None:
        """Raise InstabilityError at a non-finite state or a negative Jacobian."""


class CouplingOperator(abc.ABC):
    """Builds the coupled :class:`System` from a background solver and solids (paper Eq. 20/21)."""

    #: True if the coupling needs ``solid.has_damage`` (the damaged penalty)
    requires_damage: bool = False

    @abc.abstractmethod
    def build_system(self, background: BackgroundSolver | None,
                     solids: list[ForegroundSolid]) -> System:
        """Return the system whose blocks the integrator advances."""


class Material(abc.ABC):
    """A constitutive law evaluated at material points (PD bonds, RKPM nodes).

    History is double-buffered: ``old`` at ``t_n`` and ``new`` (trial); the caller copies new
    into old when a step is accepted. Stresses are 3×3 Cauchy stresses [Pa] (plane strain keeps
    σ_33). Velocity gradients are d×d [1/s].
    """

    density: float
    youngs_modulus: float
    poisson_ratio: float

    @abc.abstractmethod
    def history_layout(self) -> dict[str, tuple]:
        """Per-point history arrays, ``{name: trailing shape}``, e.g. ``{"eqps": ()}``."""

    @abc.abstractmethod
    def initial_history(self, n: int) -> dict[str, np.ndarray]:
        """Fresh history for ``n`` material points."""

    @abc.abstractmethod
    def update_stress_into(self, vel_grad: np.ndarray, dt: float, old: dict, new: dict,
                           cauchy_out: np.ndarray) -> None:
        """Advance the stress over ``dt`` with velocity gradient (n, d, d); write (n, 3, 3)."""

    def wave_speed(self) -> float:
        """Plane-strain P-wave speed sqrt((λ + 2μ)/ρ) [m/s]."""
        e, nu = self.youngs_modulus, self.poisson_ratio
        lam_2mu = e * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
        return float(np.sqrt(lam_2mu / self.density))


#: columns of the thermodynamic table (n, N_THERMO) that :meth:`GasModel.thermo_into` fills:
#: ρ, e, ∂ρ/∂p, ∂ρ/∂T, ∂(ρe)/∂p, ∂(ρe)/∂T, c (the kernels and every gas plugin use these names)
RHO, E_INT, RHO_P, RHO_T, RHOE_P, RHOE_T, C_SOUND = 0, 1, 2, 3, 4, 5, 6
N_THERMO = 7


class GasModel(abc.ABC):
    """An equation of state in the primitive variables (p [Pa], T [K]): a plugin of kind ``gas``,
    built by the scene's registry and handed to a flow background's build (``parts["gas"]``)."""

    #: registry name (``"ideal"``)
    name: str = ""

    @abc.abstractmethod
    def thermo_into(self, p: np.ndarray, T: np.ndarray, out: np.ndarray) -> None:
        """Fill ``out`` (n, 7) with ρ [kg/m³], e [J/kg], ∂ρ/∂p, ∂ρ/∂T, ∂(ρe)/∂p, ∂(ρe)/∂T, c [m/s].

        Column order as :data:`RHO` … :data:`C_SOUND` (this module's constants); ``p``, ``T``
        are (n,).
        Called on every residual evaluation at every quadrature point: must not allocate.
        """

    @abc.abstractmethod
    def density(self, p, T):
        """ρ(p, T) [kg/m³] (array or scalar)."""

    @abc.abstractmethod
    def internal_energy(self, p, T):
        """Specific internal energy e(p, T) [J/kg]."""

    @abc.abstractmethod
    def sound_speed(self, p, T):
        """c(p, T) [m/s]."""

    @abc.abstractmethod
    def pT_from_rho_e(self, rho, e):
        """Inverse map: (p, T) from density [kg/m³] and specific internal energy [J/kg]."""

    def describe(self) -> str:
        return self.name


class DamageModel(abc.ABC):
    """Irreversible damage in [0, 1] at material points, from their stress and history.

    ``requires_history`` names the material history entries the model reads (e.g.
    ``("eqps",)`` for plastic-strain damage); solids check it against the material's
    ``history_layout()`` when they are built.
    """

    requires_history: tuple[str, ...] = ()

    @abc.abstractmethod
    def update_damage_into(self, cauchy: np.ndarray, history: dict, damage_old: np.ndarray,
                           damage_new: np.ndarray) -> None:
        """Write max(damage_old, d̃(state)) into ``damage_new`` (n,)."""


class TimeIntegrator(abc.ABC):
    """Advances a :class:`System` by one step.

    ``levels`` is what the integrator's step evaluates its participants at; the driver builds
    every participant with it (``docs/architecture.md``, "The flow of one step").
    """

    levels: StepLevels

    @abc.abstractmethod
    def step(self, system: System, t: float, dt: float) -> None:
        """Advance every block of ``system`` from ``t`` to ``t + dt`` in place."""
