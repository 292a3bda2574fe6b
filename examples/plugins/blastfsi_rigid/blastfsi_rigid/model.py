r"""A rigid body on a point cloud, advanced by blastfsi's nodal generalized-α integrator.

The body is a cloud of points (the PD generators) carrying masses m_i = ρ V_i; it moves with
three degrees of freedom, the displacement c of its centre of mass and the rotation θ. The
integrator only knows the order-2 Block of nodal displacements ``q[0]``, velocities ``q[1]`` and
accelerations ``q[2]`` (n, 2), which it updates node by node with the same scalar coefficients
at every node (``core/integrator.py``). Notation as in :mod:`.kinematics`: arms r_i about the
centre, M = Σ m_i, I = Σ m_i |r_i|², J r = (−r_y, r_x), P the mass-weighted projection onto the
rigid modes, ``P u = (U, Ω)`` with U = Σ m u / M, Ω = Σ m r × u / I.

Rigid nodal state (what the block holds at every step end)::

    d_i = c + R(θ) r0_i − r0_i,    v_i = V + ω J r_i,    a_i = A + α J r_i − ω² r_i

with r_i = R(θ) r0_i. Pairwise distances are |R(θ)(r0_i − r0_j)| = |r0_i − r0_j|: exact to
round-off, because r_i is recomputed from θ every step, never accumulated.

Where the rigid-body equations come from
----------------------------------------
The nodal residual is ``R_i = m_i a_i − F_i − f_i``: F_i is what :meth:`internal_force_into`
writes, f_i what the coupling adds after it (the fluid's drag), unknown to the solid.

1. *The force a rigid body feels.* For an applied nodal force f the rigid body responds to its
   projection F_rigid,i = m_i (F/M + (T/I) J r_i), with F = Σ f_i and T = Σ r_i × f_i: the
   M-orthogonal projection of the nodal acceleration M⁻¹f onto the rigid modes (the modes are
   M-orthogonal because Σ m_i r_i = 0, with M-norms M, M, I). The remainder f − F_rigid is
   M-orthogonal to every rigid mode: it is balanced by the body's internal constraint forces and
   does no work on a rigid motion. Newton–Euler, M A = F and I α = T, is exactly P(M⁻¹ f).

2. *What this solid adds itself.* :meth:`internal_force_into` writes
   F_i = m_i g − m_i ω² r_i^n: the body force (its own projection, uniform per unit mass) and
   the centripetal constraint force that holds a spinning body together, with ω = Ω(q_a[1]) and
   r^n the arms of the configuration committed at t_n. The centripetal part has zero net force
   and zero moment (Σ m r = 0, r × r = 0), so it changes neither momentum; it keeps the nodes
   on the circle within a step.

3. *The coupling's force, projected at the end of the step.* Within a step the coupling's f
   moves each node by its own f_i / m_i, slightly off the rigid motion. :meth:`accept_step`
   then replaces the nodal state by its projection at the step's fixed arms r^n::

       c_{n+1} = Σ m d / M,   θ_{n+1} = θ_n + Σ m r^n × (d − d_n) / I,
       (V, ω)_{n+1} = P v,    (A, α)_{n+1} = P a

   and writes the rigid state above. P at fixed arms is linear and the integrator's predictor
   and corrector updates are linear with node-independent coefficients, so P commutes with all
   of them. Each explicit solve Δ_i = −R_i / (α_m m_i) projects to
   ΔA = −Σ R_i / (α_m M), Δα = −Σ r^n × R_i / (α_m I): the lumped solve of the rigid residual
   (M A − Σ(F + f), I α − Σ r^n × (F + f)). That is the nodal residual R = M a − F_rigid of
   item 1 seen through P, because P(M⁻¹(F + f)) = P(M⁻¹ F_rigid). P of the step-start data is
   the rigid data (P a_n = (A_n, α_n) since r^n × ω²r^n = 0; Σ m r^n × Δt v_n / I = Δt ω_n), so
   the projected step *is* the integrator's step on the three Newton–Euler unknowns, with the
   same α_m, α_f, β, γ. The penalty coupling's joint solve (``coupling/penalty.py``,
   Δ_i = (k Π Δv^f − R_i)/(α_m m_i + k)) is node-wise linear too, so the rigid unknowns receive
   the projection of its increments; P keeps Σ m v, so the momentum that coupling conserves
   stays conserved. The strong coupling instead overwrites the solid's velocities with the
   fluid's (``after_pass``); the projection then gives the body the linear and angular momentum
   of that slaved field. That works (tested: a launched plate slows at every step and stays
   rigid), but the Newton–Euler argument above is not what it rests on.

4. *The torque at the right time.* Item 3 takes the moment of the step's forces with the
   step-start arms r^n; generalized-α wants them at the α_f level, r^α = R(θ_n + α_f Δθ) r0.
   For an off-centre load on a spinning body the difference, O(ω Δt) in T, makes the rotation
   first-order accurate. :meth:`accept_step` therefore recovers the force the step balanced
   besides the solid's own, f_eff,i = m_i (a_n + α_m (a − a_n))_i − F_i (exact for the lumped
   explicit solve after the last pass; the penalty's implicit drag is included as balanced),
   and corrects the rigid accelerations by δα = Σ (r^α − r^n) × f_eff / (α_m I), with
   ω += γ Δt δα and θ += β Δt² δα (Newmark's dependence of ω, θ on α_{n+1}). α_m, α_f, γ, β
   are the integrator's step levels (``levels`` at build), so the body follows whatever
   integrator advances it. Measured on a corner-loaded plate
   against scipy: θ error 6.0e-4 → 5.2e-6 at Δt = 1e-4 s, rate 1.16 → 1.82.

Consequences, each checked in ``tests/``: a free spin turns by exactly ω Δt per step (f_eff
is zero there, so item 4 does nothing); a uniform body force gives c = ½ g t² exactly
(generalized-α is exact for a constant acceleration); pairwise distances are constant to
round-off; the projection keeps linear momentum, and angular momentum up to item 4's torque
correction. The projection discards the non-rigid kinetic energy Σ ½ m |v − Pv|² of the step
(O(Δt²) per step): a perfectly inelastic constraint.
"""

from __future__ import annotations

import logging

import numpy as np

from blastfsi.core.blocks import Block, DtLimit
from blastfsi.core.errors import InstabilityError, SceneError
from blastfsi.core.interfaces import ForegroundSolid
from blastfsi.core.levels import StepLevels
from blastfsi.core.state import load_state_into

from . import kinematics as kin
from .config import RigidConfig

log = logging.getLogger(__name__)


class RigidBody(ForegroundSolid):
    """The ``rigid`` solid: a point cloud moving as one rigid body (see the module docstring).

    ``material`` supplies the density ρ [kg/m³] (masses m_i = ρ V_i) and the Young's modulus E
    [Pa] that penalty couplings scale C = β E Δt / h² with; its stress update is never called.
    A damage model is refused: a rigid body cannot break.
    """

    dim = 2
    has_damage = False

    def __init__(self, config: RigidConfig, material, damage, levels: StepLevels):
        if damage is not None:
            raise SceneError("bodies.damage", "a rigid body cannot carry a damage model",
                             value=type(damage).__name__, hint="remove [bodies.damage]")
        self.config = config
        cloud = config.geometry.build("solid.geometry")
        self.reference_positions = np.array(cloud.positions, dtype=float)
        self.volumes = np.array(cloud.volumes, dtype=float)
        self.masses = float(material.density) * self.volumes
        self.spacing = float(cloud.spacing)
        self.youngs_modulus = float(material.youngs_modulus)
        n = len(self.masses)
        if n < 2:
            raise SceneError("solid.geometry", "a rigid body needs at least two points", value=n,
                             hint="lower geometry.spacing")
        self.total_mass, self.centre0, self.inertia, self.arms0 = kin.mass_properties(
            self.reference_positions, self.masses)
        self.gravity = np.asarray(config.body_force, dtype=float)
        self.theta = 0.0
        self.arms = self.arms0.copy()        # r^n = R(θ_n) r0, the committed arms
        self._d_old = np.zeros((n, 2))       # d_n, for the rotation increment
        self._a_old = np.zeros((n, 2))       # a_n, for the force the step balanced
        self._force = np.zeros((n, 2))       # F of the last evaluation
        self._arms_alpha = np.zeros((n, 2))  # α_f-level arms, for the torque
        self._work = np.zeros((n, 2))
        self.levels = levels
        self._radius = float(np.sqrt(np.einsum("ij,ij->i", self.arms0, self.arms0).max()))
        v0 = np.asarray(config.initial_velocity, dtype=float)
        w0 = float(config.initial_angular_velocity)
        q = [np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))]
        kin.rigid_field_into(v0, w0, self.arms, q[1])
        kin.rigid_field_into(self.gravity, 0.0, self.arms, q[2], radial=-w0 * w0)
        self.block = Block(name=config.name, order=2, q=q, components=("x", "y"))
        np.copyto(self._a_old, q[2])
        log.debug("rigid body %s: %d points, M = %.6g kg/m, I = %.6g kg m, centre %s",
                  config.name, n, self.total_mass, self.inertia, self.centre0)

    # -- the rigid unknowns -------------------------------------------------------------------

    def rigid_state(self) -> dict:
        """Centre displacement c (2,) [m], θ [rad], V (2,) [m/s], ω [rad/s], A, α of ``q``."""
        q0, q1, q2 = self.block.q
        c = (self.masses[:, None] * q0).sum(axis=0) / self.total_mass
        v, w = kin.project(self.masses, self.arms, q1, self.total_mass, self.inertia)
        a, alpha = kin.project(self.masses, self.arms, q2, self.total_mass, self.inertia)
        return {"c": c, "theta": self.theta, "V": v, "omega": w, "A": a, "alpha": alpha}

    # -- ForegroundSolid ----------------------------------------------------------------------

    def internal_force_into(self, t: float, dt: float, out: np.ndarray) -> None:
        """F_i = m_i g − m_i ω² r_i^n [N/m] (body force + centripetal constraint force)."""
        _, w = kin.project(self.masses, self.arms, self.block.qa[1], self.total_mass,
                           self.inertia)
        kin.rigid_field_into(self.gravity, 0.0, self.arms, out, radial=-w * w)
        out *= self.masses[:, None]
        np.copyto(self._force, out)

    def accept_step(self, t_new: float, dt: float) -> None:
        """Project the nodal state onto the rigid motion (module docstring, items 3 and 4)."""
        q0, q1, q2 = self.block.q
        m, total, inertia, p = self.masses, self.total_mass, self.inertia, self.levels
        work = self._work
        c = (m[:, None] * q0).sum(axis=0) / total
        np.subtract(q0, self._d_old, out=work)                  # d − d_n
        # minus its mean, so that round-off in Σ m r = 0 cannot turn a translation into a turn
        work -= (m[:, None] * work).sum(axis=0) / total
        theta_n = self.theta
        self.theta += float(np.sum(m * kin.cross(self.arms, work)) / inertia)
        v, w = kin.project(m, self.arms, q1, total, inertia)
        a, alpha = kin.project(m, self.arms, q2, total, inertia)
        # Item 4: the torque at the α_f-level arms. f_eff = m (a_n + α_m (a − a_n)) − F is the
        # force the step balanced besides the solid's own F (the coupling's drag). The local
        # names: ``work`` holds f_eff, ``arms_alpha`` r^α − r^n.
        np.subtract(q2, self._a_old, out=work)
        work *= p.alpha_m
        work += self._a_old
        work *= m[:, None]
        work -= self._force
        arms_alpha = kin.rotate_into(self.arms0, theta_n + p.alpha_f * (self.theta - theta_n),
                                     self._arms_alpha)
        kin.recentre_into(m, total, arms_alpha)
        arms_alpha -= self.arms                                 # r^α − r^n
        d_alpha = float(np.sum(kin.cross(arms_alpha, work)) / (p.alpha_m * inertia))
        alpha += d_alpha
        w += p.gamma * dt * d_alpha
        self.theta += p.beta * dt * dt * d_alpha
        self._write_rigid(c, v, w, a, alpha)

    def _write_rigid(self, c, v, w, a, alpha) -> None:
        q0, q1, q2 = self.block.q
        kin.rotate_into(self.arms0, self.theta, self.arms)
        kin.recentre_into(self.masses, self.total_mass, self.arms)
        np.subtract(self.arms, self.arms0, out=q0)
        q0 += c
        kin.rigid_field_into(v, w, self.arms, q1)
        kin.rigid_field_into(a, alpha, self.arms, q2, radial=-w * w)
        np.copyto(self._d_old, q0)
        np.copyto(self._a_old, q2)

    def stable_dt(self) -> DtLimit:
        """A rigid body has no wave: limit the turn and the travel per step, cap at dt_max."""
        cfg = self.config
        st = self.rigid_state()
        w = abs(st["omega"])
        speed = float(np.linalg.norm(st["V"])) + w * self._radius
        limits = [DtLimit(cfg.dt_max, "rigid body: dt_max")]
        if w > 0:
            limits.append(DtLimit(cfg.max_step_rotation / w,
                                  f"rigid body: rotation per step <= {cfg.max_step_rotation} rad"))
        if speed > 0:
            limits.append(DtLimit(cfg.max_step_travel * self.spacing / speed,
                                  f"rigid body: travel per step <= {cfg.max_step_travel} h"))
        return min(limits)

    def damage(self) -> np.ndarray:
        return np.zeros(len(self.masses))

    def strain_energy(self) -> float:
        """A rigid body stores and dissipates nothing beyond its kinetic energy."""
        return 0.0

    def point_data(self) -> dict[str, np.ndarray]:
        return {"displacement": self.block.q[0], "velocity": self.block.q[1],
                "acceleration": self.block.q[2],
                "rotation": np.full(len(self.masses), self.theta)}

    def check(self, step: int, t: float, dt: float) -> None:
        for i, arr in enumerate(self.block.q):
            if not np.all(np.isfinite(arr)):
                bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
                raise InstabilityError(f"non-finite {('displacement', 'velocity', 'accel')[i]} "
                                       f"of rigid body {self.block.name!r}", step=step, time=t,
                                       where=f"point {bad}", dt=dt,
                                       hint="lower time.dt (see the stable-dt log)")

    def state_dict(self) -> dict:
        return self.block.state_dict() | {"theta": float(self.theta)}

    def load_state_dict(self, state: dict) -> None:
        # the core helper checks keys, shapes and dtypes before it writes (CheckpointError)
        scalars = load_state_into(state, self.block.state_arrays(),
                                  f"rigid body {self.block.name!r}", scalars=("theta",))
        self.theta = scalars["theta"]
        kin.rotate_into(self.arms0, self.theta, self.arms)
        kin.recentre_into(self.masses, self.total_mass, self.arms)
        np.copyto(self._d_old, self.block.q[0])
        np.copyto(self._a_old, self.block.q[2])
