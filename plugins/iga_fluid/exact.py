"""Exact and reference solutions of the compressible Euler equations, to verify the fluid solver.

Nothing here depends on the IGA solver: these are the independent answers its studies are
measured against. Pure Python/numpy (the reference solvers are vectorised over cells, not
compiled). Ideal gas with ratio of specific heats ``gamma`` throughout; the functions work in
any consistent units (Toro's tests are dimensionless).

Contents
--------
* :class:`GasState` and :func:`riemann_star` / :class:`RiemannSolution` — the exact Riemann
  solver for the 1D Euler equations (Toro, *Riemann Solvers and Numerical Methods for Fluid
  Dynamics*, 3rd ed., ch. 4: pressure function, Newton iteration from an adaptive initial guess,
  sampling of shocks and centred rarefactions). Data that generate vacuum raise
  :class:`VacuumError`.
* :class:`IsentropicVortex` — the translating isentropic vortex in a uniform stream
  (Shu's vortex; exact for the inviscid equations on the plane).
* :func:`solve_radial` / :func:`toro_cylindrical_explosion` — a second-order finite-volume
  solver (MUSCL reconstruction with the MC limiter, HLLC fluxes, SSP-RK2) in one radial
  coordinate with the geometric source of cylindrical (``geometry=1``) or spherical
  (``geometry=2``) symmetry; ``geometry=0`` is the planar case, checked against the exact
  Riemann solution.
* :func:`normal_shock_state`, :func:`reflected_shock` — Rankine–Hugoniot relations for a
  normal shock moving into gas at rest and its reflection from a rigid wall.
"""

from __future__ import annotations

import functools
import logging
import math
import sys

import attrs
import numpy as np

from blastfsi.core.errors import InstabilityError, SceneError

log = logging.getLogger(__name__)

__all__ = [
    "GasState", "VacuumError", "StarState", "riemann_star", "RiemannSolution",
    "IsentropicVortex", "RadialSolution", "solve_radial", "toro_cylindrical_explosion",
    "step_initial_state", "NormalShock", "normal_shock_state", "ReflectedShock",
    "reflected_shock",
]


# --------------------------------------------------------------------------------------------
# Input checks
# --------------------------------------------------------------------------------------------

def _check_gamma(gamma: float, where: str) -> float:
    if not (isinstance(gamma, (int, float)) and math.isfinite(gamma) and gamma > 1.0):
        raise SceneError(f"{where}.gamma",
                         "the ratio of specific heats must be a finite number > 1", gamma,
                         "use 1.4 for air")
    return float(gamma)


def _check_positive(value: float, path: str, what: str) -> float:
    if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0):
        raise SceneError(path, f"{what} must be a positive finite number", value)
    return float(value)


@attrs.frozen
class GasState:
    """A uniform 1D gas state: density ρ, velocity u, pressure p (any consistent units)."""

    rho: float
    u: float
    p: float

    def checked(self, where: str) -> GasState:
        _check_positive(self.rho, f"{where}.rho", "density")
        _check_positive(self.p, f"{where}.p", "pressure")
        if not math.isfinite(self.u):
            raise SceneError(f"{where}.u", "velocity must be finite", self.u)
        return self

    def sound_speed(self, gamma: float) -> float:
        return math.sqrt(gamma * self.p / self.rho)


class VacuumError(SceneError):
    """The Riemann data generate a vacuum (Toro §4.2, pressure positivity condition)."""


# --------------------------------------------------------------------------------------------
# Exact Riemann solver (Toro ch. 4)
# --------------------------------------------------------------------------------------------

def _pressure_function(p: float, s: GasState, c: float, gamma: float) -> tuple[float, float]:
    """f_K(p) and f_K'(p) of Toro Eq. (4.6)-(4.7) and (4.37) for one side K."""
    if p > s.p:  # shock
        a_k = 2.0 / ((gamma + 1.0) * s.rho)
        b_k = (gamma - 1.0) / (gamma + 1.0) * s.p
        root = math.sqrt(a_k / (b_k + p))
        return (p - s.p) * root, root * (1.0 - 0.5 * (p - s.p) / (b_k + p))
    # rarefaction
    z = (gamma - 1.0) / (2.0 * gamma)
    ratio = p / s.p
    f = 2.0 * c / (gamma - 1.0) * (ratio**z - 1.0)
    df = ratio ** (-(gamma + 1.0) / (2.0 * gamma)) / (s.rho * c)
    return f, df


def _initial_guess(left: GasState, right: GasState, cl: float, cr: float, gamma: float) -> float:
    """Adaptive initial pressure of Toro §4.3.2 / §9.5.1: PVRS, two-rarefaction or two-shock."""
    du = right.u - left.u
    p_pv = 0.5 * (left.p + right.p) - 0.125 * du * (left.rho + right.rho) * (cl + cr)
    p_pv = max(p_pv, 0.0)
    p_min, p_max = min(left.p, right.p), max(left.p, right.p)
    if p_max / p_min < 2.0 and p_min <= p_pv <= p_max:
        return p_pv
    if p_pv < p_min:  # two-rarefaction approximation, exact for two rarefactions
        z = (gamma - 1.0) / (2.0 * gamma)
        num = cl + cr - 0.5 * (gamma - 1.0) * du
        return (num / (cl / left.p**z + cr / right.p**z)) ** (1.0 / z)
    # two-shock approximation evaluated at the PVRS pressure
    def g(s):
        b_k = (gamma - 1.0) / (gamma + 1.0) * s.p
        return math.sqrt(2.0 / ((gamma + 1.0) * s.rho) / (p_pv + b_k))

    gl, gr = g(left), g(right)
    return max((gl * left.p + gr * right.p - du) / (gl + gr), 1e-12 * p_min)


#: a residual this many ulps of its terms is zero to the arithmetic
_ROUND_OFF = 8 * sys.float_info.epsilon


@attrs.frozen
class StarState:
    """The star region of a Riemann problem (Toro §4.2).

    ``p``, ``u``: pressure and velocity between the nonlinear waves; ``rho_left``,
    ``rho_right``: densities either side of the contact; ``left_wave`` and ``right_wave`` are
    ``"shock"`` or ``"rarefaction"``; ``iterations``: Newton steps taken.
    """

    p: float
    u: float
    rho_left: float
    rho_right: float
    left_wave: str
    right_wave: str
    iterations: int


def riemann_star(left: GasState, right: GasState, gamma: float = 1.4, *, tol: float = 1e-14,
                 max_iter: int = 100) -> StarState:
    """Star-region pressure and velocity of the 1D Euler Riemann problem (Toro ch. 4).

    Solves f_L(p) + f_R(p) + (u_R − u_L) = 0 by Newton's method from the adaptive guess and
    stops when the relative pressure change 2|Δp|/(p_new + p_old) < ``tol``, or when the
    residual is at round-off (near vacuum, where f is steep in p and ``tol`` is below what the
    arithmetic can resolve).

    Raises :class:`VacuumError` when u_R − u_L ≥ 2(c_L + c_R)/(γ − 1) (the data generate a
    vacuum, which the pressure function cannot represent).
    """
    gamma = _check_gamma(gamma, "riemann")
    left, right = left.checked("riemann.left"), right.checked("riemann.right")
    cl, cr = left.sound_speed(gamma), right.sound_speed(gamma)
    du = right.u - left.u
    du_crit = 2.0 * (cl + cr) / (gamma - 1.0)
    if du >= du_crit:
        raise VacuumError(
            "riemann", "these data generate a vacuum between the waves: u_R − u_L = "
            f"{du:.6g} ≥ 2(c_L + c_R)/(γ − 1) = {du_crit:.6g}", (left, right),
            "the exact solver handles only non-vacuum data; reduce the velocity jump")
    p = _initial_guess(left, right, cl, cr, gamma)
    for it in range(1, max_iter + 1):  # noqa: B007 (``it`` is reported after the loop)
        fl, dfl = _pressure_function(p, left, cl, gamma)
        fr, dfr = _pressure_function(p, right, cr, gamma)
        residual = fl + fr + du
        if abs(residual) <= _ROUND_OFF * (abs(fl) + abs(fr) + abs(du)):
            break  # converged to round-off: near vacuum a relative Δp of tol is out of reach
        p_new = p - residual / (dfl + dfr)
        if p_new <= 0.0:  # Newton overshoot below zero: halve towards zero instead
            p_new = 0.5 * p
        change = 2.0 * abs(p_new - p) / (p_new + p)
        p = p_new
        if change < tol:
            break
    else:
        raise SceneError("riemann", f"Newton iteration did not converge in {max_iter} steps",
                         (left, right), "check that the states are physical")
    fl, _ = _pressure_function(p, left, cl, gamma)
    fr, _ = _pressure_function(p, right, cr, gamma)
    u = 0.5 * (left.u + right.u) + 0.5 * (fr - fl)
    g1 = (gamma - 1.0) / (gamma + 1.0)

    def rho_star(s: GasState) -> float:
        ratio = p / s.p
        if p > s.p:  # Toro (4.50)/(4.57)
            return s.rho * (ratio + g1) / (g1 * ratio + 1.0)
        return s.rho * ratio ** (1.0 / gamma)  # isentropic, Toro (4.53)/(4.60)

    return StarState(p=p, u=u, rho_left=rho_star(left), rho_right=rho_star(right),
                     left_wave="shock" if p > left.p else "rarefaction",
                     right_wave="shock" if p > right.p else "rarefaction", iterations=it)


@attrs.frozen
class RiemannSolution:
    """The self-similar exact solution W(x/t) of a 1D Euler Riemann problem.

    Build it with :meth:`solve`; evaluate with :meth:`sample` (on s = (x − x0)/t) or
    :meth:`__call__` (on x at time t).
    """

    left: GasState
    right: GasState
    gamma: float
    star: StarState

    @classmethod
    def solve(cls, left: GasState, right: GasState, gamma: float = 1.4) -> RiemannSolution:
        star = riemann_star(left, right, gamma)
        return cls(left=left, right=right, gamma=float(gamma), star=star)

    # wave speeds ------------------------------------------------------------------------
    def _side_speeds(self, side: str) -> tuple[float, float]:
        """(outer, inner) speeds of the left or right wave; equal for a shock (Toro §4.4)."""
        g, st = self.gamma, self.star
        s = self.left if side == "left" else self.right
        sign = -1.0 if side == "left" else 1.0
        c = s.sound_speed(g)
        if st.p > s.p:
            speed = s.u + sign * c * math.sqrt((g + 1) / (2 * g) * st.p / s.p + (g - 1) / (2 * g))
            return speed, speed
        c_star = c * (st.p / s.p) ** ((g - 1) / (2 * g))
        return s.u + sign * c, st.u + sign * c_star

    def wave_speeds(self) -> dict[str, float]:
        """Speeds of every wave edge: left outer/inner, contact, right inner/outer."""
        lo, li = self._side_speeds("left")
        ro, ri = self._side_speeds("right")
        return {"left_outer": lo, "left_inner": li, "contact": self.star.u,
                "right_inner": ri, "right_outer": ro}

    # sampling ---------------------------------------------------------------------------
    def sample(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ρ, u, p) at the similarity coordinates ``s`` = (x − x0)/t (any shape)."""
        s = np.asarray(s, dtype=float)
        g, st = self.gamma, self.star
        rho = np.empty_like(s)
        u = np.empty_like(s)
        p = np.empty_like(s)
        for side, mask in (("left", s <= st.u), ("right", s > st.u)):
            state = self.left if side == "left" else self.right
            sign = -1.0 if side == "left" else 1.0
            rho_star = st.rho_left if side == "left" else st.rho_right
            outer, inner = self._side_speeds(side)
            ss = s[mask]
            # regions by distance from the contact: sign*(ss - speed) > 0 means outside
            r = np.full(ss.shape, rho_star)
            v = np.full(ss.shape, st.u)
            q = np.full(ss.shape, st.p)
            outside = sign * (ss - outer) >= 0.0
            r[outside], v[outside], q[outside] = state.rho, state.u, state.p
            if st.p <= state.p:  # centred rarefaction fan, Toro (4.56)/(4.63)
                fan = (sign * (ss - inner) > 0.0) & ~outside
                c = state.sound_speed(g)
                base = 2.0 / (g + 1) - sign * (g - 1) / ((g + 1) * c) * (state.u - ss[fan])
                r[fan] = state.rho * base ** (2.0 / (g - 1))
                v[fan] = 2.0 / (g + 1) * (-sign * c + 0.5 * (g - 1) * state.u + ss[fan])
                q[fan] = state.p * base ** (2.0 * g / (g - 1))
            rho[mask], u[mask], p[mask] = r, v, q
        return rho, u, p

    def __call__(self, x, t: float, x0: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(ρ, u, p) at positions ``x`` and time ``t`` > 0 for the jump initially at ``x0``."""
        _check_positive(t, "riemann.t", "the sampling time")
        return self.sample((np.asarray(x, dtype=float) - x0) / t)

    def cell_averages(self, edges, t: float, x0: float = 0.0, n_sub: int = 64):
        """Cell averages of (ρ, u, p) over the cells between ``edges`` (midpoint sub-sampling)."""
        edges = np.asarray(edges, dtype=float)
        frac = (np.arange(n_sub) + 0.5) / n_sub
        xs = edges[:-1, None] + (edges[1:] - edges[:-1])[:, None] * frac[None, :]
        rho, u, p = self(xs, t, x0)
        return rho.mean(axis=1), u.mean(axis=1), p.mean(axis=1)


# --------------------------------------------------------------------------------------------
# Isentropic vortex
# --------------------------------------------------------------------------------------------

@attrs.frozen
class IsentropicVortex:
    """An isentropic vortex carried by a uniform stream (exact for the 2D Euler equations).

    With r̂ = |x − x_c − V t| / ``radius`` and the reference velocity a = sqrt(p∞/ρ∞):

    * δu = a (β/2π) e^{(1 − r̂²)/2} (−ŷ, x̂), ŷ, x̂ the offsets divided by ``radius``;
    * T/T∞ = 1 − (γ − 1) β² / (8 γ π²) e^{1 − r̂²};
    * ρ/ρ∞ = (T/T∞)^{1/(γ−1)}, p/p∞ = (T/T∞)^{γ/(γ−1)}, T = p/(ρ R).

    The radial balance ρ u_θ²/r = ∂p/∂r holds exactly and the entropy p/ρ^γ is uniform, so the
    vortex translates unchanged with the stream velocity V. ``strength`` is β (5 in Shu's
    classic test). ``period`` (Lx, Ly) with ``lower`` wraps the centre into a periodic box
    (nearest image; exact to the vortex's tail, e^{−r̂²/2} at the box edge).
    """

    center: tuple[float, float] = (0.0, 0.0)
    velocity: tuple[float, float] = (1.0, 1.0)
    strength: float = 5.0
    radius: float = 1.0
    rho_inf: float = 1.0
    p_inf: float = 1.0
    gamma: float = 1.4
    gas_constant: float = 1.0
    period: tuple[float, float] | None = None
    lower: tuple[float, float] = (0.0, 0.0)

    def __attrs_post_init__(self):
        _check_gamma(self.gamma, "vortex")
        for name in ("radius", "rho_inf", "p_inf", "gas_constant"):
            _check_positive(getattr(self, name), f"vortex.{name}", name)
        t_min = 1.0 - (self.gamma - 1) * self.strength**2 / (8 * self.gamma * math.pi**2) * math.e
        if t_min <= 0.0:
            raise SceneError("vortex.strength", "the vortex core temperature would be ≤ 0",
                             self.strength, "β must satisfy (γ−1)β²e/(8γπ²) < 1")

    def offsets(self, points, t: float) -> tuple[np.ndarray, np.ndarray]:
        pts = np.asarray(points, dtype=float)
        dx = pts[..., 0] - (self.center[0] + self.velocity[0] * t)
        dy = pts[..., 1] - (self.center[1] + self.velocity[1] * t)
        if self.period is not None:
            lx, ly = self.period
            dx = dx - lx * np.round(dx / lx)
            dy = dy - ly * np.round(dy / ly)
        return dx / self.radius, dy / self.radius

    def state(self, points, t: float = 0.0) -> dict[str, np.ndarray]:
        """``{"rho", "u" (..., 2), "p", "T"}`` at points (..., 2) and time t."""
        xh, yh = self.offsets(points, t)
        r2 = xh**2 + yh**2
        g = self.gamma
        a = math.sqrt(self.p_inf / self.rho_inf)
        amp = a * self.strength / (2 * math.pi) * np.exp(0.5 * (1.0 - r2))
        theta = 1.0 - (g - 1) * self.strength**2 / (8 * g * math.pi**2) * np.exp(1.0 - r2)
        rho = self.rho_inf * theta ** (1.0 / (g - 1))
        p = self.p_inf * theta ** (g / (g - 1))
        vel = np.stack([self.velocity[0] - amp * yh, self.velocity[1] + amp * xh], axis=-1)
        return {"rho": rho, "u": vel, "p": p, "T": p / (rho * self.gas_constant)}

    def primitive(self, points, t: float = 0.0) -> np.ndarray:
        """Y = (p, u1, u2, T) at points (m, 2): the IGA solver's unknowns, shape (m, 4)."""
        s = self.state(points, t)
        return np.column_stack([s["p"], s["u"][..., 0], s["u"][..., 1], s["T"]])


# --------------------------------------------------------------------------------------------
# Radial (and planar) second-order finite-volume reference solver
# --------------------------------------------------------------------------------------------

def _prim_to_cons(rho, u, p, gamma):
    return rho, rho * u, p / (gamma - 1.0) + 0.5 * rho * u * u


def _cons_to_prim(m0, m1, m2, gamma):
    u = m1 / m0
    return m0, u, (gamma - 1.0) * (m2 - 0.5 * m1 * u)


def _mc_slope(dm, dp):
    """Monotonised-central limited slope from backward and forward differences."""
    s = np.minimum(np.minimum(2.0 * np.abs(dm), 2.0 * np.abs(dp)), 0.5 * np.abs(dm + dp))
    return np.where(dm * dp > 0.0, np.sign(dm) * s, 0.0)


def hllc_flux(rl, ul, pl, rr, ur, pr, gamma):
    """HLLC numerical flux (Toro ch. 10) with Davis wave-speed bounds; returns 3 arrays."""
    cl = np.sqrt(gamma * pl / rl)
    cr = np.sqrt(gamma * pr / rr)
    sl = np.minimum(ul - cl, ur - cr)
    sr = np.maximum(ul + cl, ur + cr)
    el = pl / (gamma - 1.0) + 0.5 * rl * ul * ul
    er = pr / (gamma - 1.0) + 0.5 * rr * ur * ur
    ml, mr = rl * (sl - ul), rr * (sr - ur)
    s_star = (pr - pl + ml * ul - mr * ur) / (ml - mr)
    fl = (rl * ul, rl * ul * ul + pl, ul * (el + pl))
    fr = (rr * ur, rr * ur * ur + pr, ur * (er + pr))
    out = []
    for k in range(3):
        ul_k = (rl, rl * ul, el)[k]
        ur_k = (rr, rr * ur, er)[k]
        # star states, Toro (10.39)
        fac_l = ml / (sl - s_star)
        fac_r = mr / (sr - s_star)
        if k == 0:
            usl, usr = fac_l, fac_r
        elif k == 1:
            usl, usr = fac_l * s_star, fac_r * s_star
        else:
            usl = fac_l * (el / rl + (s_star - ul) * (s_star + pl / ml))
            usr = fac_r * (er / rr + (s_star - ur) * (s_star + pr / mr))
        f = np.where(sl >= 0.0, fl[k],
                     np.where(s_star >= 0.0, fl[k] + sl * (usl - ul_k),
                              np.where(sr > 0.0, fr[k] + sr * (usr - ur_k), fr[k])))
        out.append(f)
    return out


@attrs.frozen
class RadialSolution:
    """Cell averages of a radial (or planar) run: centres ``r`` and ρ, u (radial), p at ``t``."""

    r: np.ndarray
    edges: np.ndarray
    rho: np.ndarray
    u: np.ndarray
    p: np.ndarray
    t: float
    gamma: float
    geometry: int
    steps: int

    def volumes(self) -> np.ndarray:
        a = self.geometry + 1
        return (self.edges[1:] ** a - self.edges[:-1] ** a) / a

    def at(self, points, center=(0.0, 0.0)) -> dict[str, np.ndarray]:
        """Fields at 2D points (m, 2) by linear interpolation in the radius about ``center``.

        Returns ``{"rho", "p", "ur" (radial speed), "u" (m, 2)}``.
        """
        pts = np.asarray(points, dtype=float)
        dx = pts[..., 0] - center[0]
        dy = pts[..., 1] - center[1]
        rad = np.hypot(dx, dy)
        if np.any(rad > self.r[-1]):
            raise SceneError("radial.at", "a point lies beyond the reference solution's radius",
                             float(rad.max()), f"the reference covers r ≤ {self.r[-1]:.4g}")
        rho = np.interp(rad, self.r, self.rho)
        p = np.interp(rad, self.r, self.p)
        ur = np.interp(rad, self.r, self.u)
        with np.errstate(invalid="ignore", divide="ignore"):
            nx = np.where(rad > 0, dx / rad, 0.0)
            ny = np.where(rad > 0, dy / rad, 0.0)
        return {"rho": rho, "p": p, "ur": ur, "u": np.stack([ur * nx, ur * ny], axis=-1)}


def step_initial_state(r0: float, inner: GasState, outer: GasState):
    """A callable (edges) → cell averages (ρ, u, p) for a jump at ``r0`` (exact in volume)."""

    def init(edges, geometry, gamma):
        a = geometry + 1
        lo, hi = edges[:-1], edges[1:]
        vol = (hi**a - lo**a) / a
        cut = np.clip(r0, lo, hi)
        frac_in = (cut**a - lo**a) / a / vol
        ui = _prim_to_cons(inner.rho, inner.u, inner.p, gamma)
        uo = _prim_to_cons(outer.rho, outer.u, outer.p, gamma)
        cons = [frac_in * qi + (1.0 - frac_in) * qo for qi, qo in zip(ui, uo)]
        return _cons_to_prim(*cons, gamma)

    return init


def solve_radial(n_cells: int, r_max: float, t_end: float, initial, *, gamma: float = 1.4,
                 geometry: int = 1, r_min: float = 0.0, inner_boundary: str | None = None,
                 cfl: float = 0.5) -> RadialSolution:
    """Second-order finite volumes for 1D Euler with ``geometry`` = 0 (planar), 1 (cylindrical)
    or 2 (spherical) symmetry.

    Semi-discrete form per cell i (area A = r^α, volume V = Δ(r^{α+1})/(α+1), α = geometry):
    ``V_i dU_i/dt = −(A F)_{i+½} + (A F)_{i−½} + (A_{i+½} − A_{i−½}) (0, p_i, 0)``, which
    conserves mass and energy exactly and keeps a uniform pressure at rest. Primitive MUSCL
    reconstruction with the MC limiter, HLLC fluxes, SSP-RK2 (Heun) in time. The inner
    boundary is a wall (mirror) by default for α > 0 and outflow for α = 0; the outer boundary
    is outflow (zero gradient).

    ``initial(edges, geometry, gamma)`` returns cell averages (ρ, u, p) (see
    :func:`step_initial_state`).
    """
    gamma = _check_gamma(gamma, "radial")
    if geometry not in (0, 1, 2):
        raise SceneError("radial.geometry", "must be 0 (planar), 1 (cylindrical) or 2 (spherical)",
                         geometry)
    if not (isinstance(n_cells, (int, np.integer)) and n_cells >= 4):
        raise SceneError("radial.n_cells", "needs at least 4 cells", n_cells)
    if not 0.0 < cfl <= 1.0:
        raise SceneError("radial.cfl", "must lie in (0, 1]", cfl, "0.5 is safe with MC + RK2")
    if inner_boundary is None:
        inner_boundary = "wall" if geometry > 0 else "outflow"
    if inner_boundary not in ("wall", "outflow"):
        raise SceneError("radial.inner_boundary", "must be 'wall' or 'outflow'", inner_boundary)
    if geometry > 0 and r_min < 0.0:
        raise SceneError("radial.r_min", "a radial domain starts at r ≥ 0", r_min)
    edges = np.linspace(r_min, r_max, n_cells + 1)
    dr = edges[1] - edges[0]
    a = geometry + 1
    area = edges**geometry if geometry > 0 else np.ones_like(edges)
    vol = (edges[1:] ** a - edges[:-1] ** a) / a
    darea = area[1:] - area[:-1]
    rho, u, p = (np.array(q, dtype=float) for q in initial(edges, geometry, gamma))
    cons = np.array(_prim_to_cons(rho, u, p, gamma))
    ng = 2
    wall_sign = np.array([1.0, -1.0, 1.0])[:, None]

    def rhs(c):
        w = np.array(_cons_to_prim(c[0], c[1], c[2], gamma))
        if np.any(w[0] <= 0.0) or np.any(w[2] <= 0.0) or not np.all(np.isfinite(w)):
            bad = int(np.argmin(np.minimum(w[0], w[2])))
            raise InstabilityError("non-positive density or pressure in the reference solver",
                                   step=steps, time=t, where=f"cell {bad} (r = {edges[bad]:.4g})",
                                   hint="lower cfl")
        left_ghost = (w[:, ng - 1::-1] * wall_sign) if inner_boundary == "wall" \
            else np.repeat(w[:, :1], ng, axis=1)
        wg = np.concatenate([left_ghost, w, np.repeat(w[:, -1:], ng, axis=1)], axis=1)
        d = np.diff(wg, axis=1)
        slope = _mc_slope(d[:, :-1], d[:, 1:])  # for cells 1 .. n+2 of the ghosted array
        cells = wg[:, 1:-1]  # ghosted cells 1 .. n+2; real cell i is at index i + 1
        w_minus = cells - 0.5 * slope  # value at each cell's left face
        w_plus = cells + 0.5 * slope  # value at each cell's right face
        # face f (0..n) lies between real cells f−1 and f: indices f and f + 1 here
        wl = w_plus[:, 0:n_cells + 1]
        wr = w_minus[:, 1:n_cells + 2]
        f = np.array(hllc_flux(wl[0], wl[1], wl[2], wr[0], wr[1], wr[2], gamma))
        af = f * area[None, :]
        out = -(af[:, 1:] - af[:, :-1])
        out[1] += darea * w[2]
        return out / vol[None, :], w

    t, steps = 0.0, 0
    while t < t_end * (1.0 - 1e-14):
        w = np.array(_cons_to_prim(cons[0], cons[1], cons[2], gamma))
        smax = float(np.max(np.abs(w[1]) + np.sqrt(gamma * w[2] / w[0])))
        dt = min(cfl * dr / smax, t_end - t)
        k1, _ = rhs(cons)
        c1 = cons + dt * k1
        k2, _ = rhs(c1)
        cons = 0.5 * (cons + c1 + dt * k2)
        t += dt
        steps += 1
    rho, u, p = _cons_to_prim(cons[0], cons[1], cons[2], gamma)
    log.debug("radial reference: %d cells, %d steps to t = %g", n_cells, steps, t)
    return RadialSolution(r=0.5 * (edges[1:] + edges[:-1]), edges=edges, rho=rho, u=u, p=p,
                          t=t, gamma=gamma, geometry=geometry, steps=steps)


#: Toro's cylindrical explosion (Toro, 3rd ed., ch. 17, the 2D explosion test): inside
#: r < 0.4 ρ = 1, p = 1; outside
#: ρ = 0.125, p = 0.1; at rest; γ = 1.4; compared at t = 0.25.
TORO_EXPLOSION = {"r0": 0.4, "inner": GasState(1.0, 0.0, 1.0), "outer": GasState(0.125, 0.0, 0.1),
                  "gamma": 1.4, "t_end": 0.25}


@functools.lru_cache(maxsize=8)
def toro_cylindrical_explosion(n_cells: int = 4000, r_max: float = 1.5,
                               t_end: float = 0.25) -> RadialSolution:
    """Radial reference for Toro's cylindrical explosion (cached per resolution).

    ``r_max`` = 1.5 covers the corners of [−1, 1]² (r ≤ √2); no wave reaches it by t = 0.25.
    """
    e = TORO_EXPLOSION
    init = step_initial_state(e["r0"], e["inner"], e["outer"])
    return solve_radial(n_cells, r_max, t_end, init, gamma=e["gamma"], geometry=1)


# --------------------------------------------------------------------------------------------
# Normal shocks and their reflection from a rigid wall
# --------------------------------------------------------------------------------------------

@attrs.frozen
class NormalShock:
    """A normal shock of Mach ``mach`` moving at ``speed`` into gas 1 at rest; gas 2 behind it."""

    mach: float
    speed: float
    state1: GasState
    state2: GasState


def normal_shock_state(mach: float, rho1: float = 1.0, p1: float = 1.0,
                       gamma: float = 1.4) -> NormalShock:
    """Rankine–Hugoniot state behind a shock of Mach ``mach`` moving in +x into gas at rest.

    p2/p1 = 1 + 2γ/(γ+1)(M² − 1); ρ2/ρ1 = (γ+1)M²/((γ−1)M² + 2);
    u2 = W (1 − ρ1/ρ2) with W = M c1.
    """
    gamma = _check_gamma(gamma, "shock")
    if not (math.isfinite(mach) and mach > 1.0):
        raise SceneError("shock.mach", "a shock's Mach number must be > 1", mach)
    rho1 = _check_positive(rho1, "shock.rho1", "density")
    p1 = _check_positive(p1, "shock.p1", "pressure")
    c1 = math.sqrt(gamma * p1 / rho1)
    m2 = mach * mach
    p2 = p1 * (1.0 + 2.0 * gamma / (gamma + 1.0) * (m2 - 1.0))
    rho2 = rho1 * (gamma + 1.0) * m2 / ((gamma - 1.0) * m2 + 2.0)
    w = mach * c1
    u2 = w * (1.0 - rho1 / rho2)
    return NormalShock(mach=mach, speed=w, state1=GasState(rho1, 0.0, p1),
                       state2=GasState(rho2, u2, p2))


@attrs.frozen
class ReflectedShock:
    """The shock reflected from a rigid wall by an incident normal shock.

    ``mach``: reflected-shock Mach number relative to gas 2; ``speed``: its speed away from
    the wall in the laboratory frame; ``state5``: the gas at rest behind it;
    ``p5_over_p2``, ``p5_over_p1``: pressure ratios.
    """

    incident: NormalShock
    mach: float
    speed: float
    state5: GasState
    p5_over_p2: float
    p5_over_p1: float


def reflected_shock(mach: float, rho1: float = 1.0, p1: float = 1.0,
                    gamma: float = 1.4) -> ReflectedShock:
    """Normal reflection of a shock of Mach ``mach`` from a rigid wall (gas 5 at rest).

    Reflected Mach number M_R from the classical relation (e.g. Anderson, *Modern Compressible
    Flow*, §7.7):  M_R/(M_R² − 1) = M_s/(M_s² − 1) · sqrt(1 + 2(γ−1)/(γ+1)² (M_s² − 1)(γ + 1/M_s²)),
    then p5/p2 = 1 + 2γ/(γ+1)(M_R² − 1) (a normal shock of Mach M_R into gas 2, which moves
    towards the wall at u2; the gas behind it is at rest).
    """
    inc = normal_shock_state(mach, rho1, p1, gamma)
    ms2 = mach * mach
    k = mach / (ms2 - 1.0) * math.sqrt(
        1.0 + 2.0 * (gamma - 1.0) / (gamma + 1.0) ** 2 * (ms2 - 1.0) * (gamma + 1.0 / ms2))
    # M_R² − M_R/k − 1 = 0, positive root
    mr = 0.5 * (1.0 / k + math.sqrt(1.0 / k**2 + 4.0))
    s2 = inc.state2
    c2 = s2.sound_speed(gamma)
    mr2 = mr * mr
    p5 = s2.p * (1.0 + 2.0 * gamma / (gamma + 1.0) * (mr2 - 1.0))
    rho5 = s2.rho * (gamma + 1.0) * mr2 / ((gamma - 1.0) * mr2 + 2.0)
    speed = mr * c2 - s2.u  # relative to gas 2 moving at u2 towards the wall
    return ReflectedShock(incident=inc, mach=mr, speed=speed, state5=GasState(rho5, 0.0, p5),
                          p5_over_p2=p5 / s2.p, p5_over_p1=p5 / p1)
