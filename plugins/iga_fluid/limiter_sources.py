"""The floor the limiter holds a coupling's source points to at the accepted step
(docs/verification/fluid.md §5, "Penalty sources").

A penalty's stiff drag acts on the control points whose basis reaches the body's points
(``IGAFluid.mark_source_points``). In the corrector's passes those points overshoot before the
passes converge (the kinetic exchange's pass iterates reach ρe = −2.8 × the lower bound, its
accepted states stay above 9.7 ×): limited there, the drag's energy exchange was spoilt, so in
the passes they are held to no bounds. A state accepted with ρ ≤ 0 or ρe ≤ 0 stops the run,
though, and the tight wall under penalty did so at step 54, where the fluid's own update, not
the drag, drained a control point inside the plate at a nearly constant rate (ρ falling by
0.0146 kg/m³ in step 45, from 0.120, and by 0.0117 in step 53, to 0.0019, at T ≈ 280 K; the
drag's part of the change of ρ and of ρE was 2e-4 of the fluid's and of the opposite sign).

So at the accepted step a source point whose ρ or ρe fell below κ (``limiter_bound``) × its value
at the step's start (a cheap test) is held at κ × its low-order (invariant-domain) state's: it is
moved towards a positive state U*_i just enough, U_i = U*_i + θ (U_i − U*_i) with the largest θ ∈
[0, 1] that keeps ρ_i ≥ κ ρ^L_i and ρe_i ≥ κ ρe^L_i, as the positivity limiter of Zhang & Shu (*On
positivity-preserving high order discontinuous Galerkin schemes for compressible Euler equations
on rectangular meshes*, J. Comput. Phys. 229, 2010, 8918–8934) scales a high-order state towards a
positive mean (ε ρ̄ there). U*_i has the ρ and ρe of the low-order state and the point's own
velocity, the drag's: U^L leaves out the coupling's sources, so inside a body its momentum is the
pressure gradient's push without the drag's hold (measured on the wall: limited towards U^L by
pair fluxes, a floored point reached u = 640 m/s). So the floor keeps the point's velocity and
moves ρ and ρe (so p and T) towards the low-order state's. The reference is the point's own
low-order state, not its neighbours' smallest (the bounds of every other point): a point the
fluid's update drains a step at a time would sink by κ a step under a bound that includes its own
start (measured on the wall: p 87, then 8.7 Pa), while U^L refills it from its neighbours. There
are no upper bounds: the drag may take the point anywhere above. The fluid then gives the state
back the quadrature totals it had before the floor, from the point and its neighbours
(``IGAFluid._floor_sources``): the floor moves mass, momentum and energy, it does not make them. A
source point whose state is not finite, or whose ρ or ρe is below −10 × its low-order state's (it
diverged rather than drained: an explicit drag past its step limit), is left as it is, so the
check stops the run.
"""

from __future__ import annotations

import numpy as np

#: a source point whose ρ or ρe is below −DIVERGED × its low-order state's diverged rather than
#: drained (measured, as ρe / ρe^L: an explicit drag past its step limit, test_coupling_stability,
#: −1.5e8 and −7.6e3 at 50 and 10 ns; the drained points of the wall, −3.9e-3 and −2.1e-3, and of
#: test_limiter_sources' closed 1e5:1 box with every point marked, down to −1.7)
DIVERGED = 10.0

def below_floor(u: np.ndarray, reference: np.ndarray, kappa: float, sourced: np.ndarray,
                out: np.ndarray) -> bool:
    """``out`` (n,): the ``sourced`` points whose finite conservative state ``u`` (n, 4) has ρ
    or ρe below ``kappa`` × those of ``reference`` (n, 4); returns whether there is one. The
    numpy twin of :func:`.source_split.below_floor_into` (the loop the step runs)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        low = (u[:, 0] < kappa * reference[:, 0]) | (_rho_e(u) < kappa * _rho_e(reference))
    np.logical_and(low, sourced, out=out)
    out &= np.isfinite(u).all(axis=1)
    return bool(out.any())


def floor_into(u: np.ndarray, u_low: np.ndarray, velocity: np.ndarray, kappa: float,
               points: np.ndarray, out: np.ndarray) -> np.ndarray:
    """``out`` at the drained ``points`` (indices): U* + θ (u − U*), U* the ρ and ρe of
    ``u_low`` at the points' ``velocity`` (n, 2), θ the largest in [0, 1] with ρ ≥ ``kappa`` ρ^L
    and ρe ≥ ``kappa`` ρe^L (u, u_low, out: conservative states (n, 4); U^L positive). Returns
    the drained points, those whose ρ and ρe are above −``DIVERGED`` × ρ^L and ρe^L: one further
    below has diverged rather than drained and is left to the check."""
    rho, rho_e = u[points, 0], _rho_e(u[points])
    rho_low, rho_e_low = u_low[points, 0], _rho_e(u_low[points])
    drained = (rho > -DIVERGED * rho_low) & (rho_e > -DIVERGED * rho_e_low)
    points, rho, rho_e = points[drained], rho[drained], rho_e[drained]
    rho_low, rho_e_low = rho_low[drained], rho_e_low[drained]
    theta = np.ones(points.size)
    for x, x_low in ((rho, rho_low), (rho_e, rho_e_low)):
        low = x < kappa * x_low
        theta[low] = np.minimum(theta[low], (1.0 - kappa) * x_low[low] / (x_low[low] - x[low]))
    r = rho_low + theta * (rho - rho_low)
    v = velocity[points]
    out[points, 0] = r
    out[points, 1:3] = r[:, None] * v
    out[points, 3] = rho_e_low + theta * (rho_e - rho_e_low) + 0.5 * r * (v ** 2).sum(axis=1)
    return points


def _rho_e(u: np.ndarray) -> np.ndarray:
    return u[:, 3] - 0.5 * (u[:, 1] ** 2 + u[:, 2] ** 2) / u[:, 0]


def inadmissible(u: np.ndarray) -> np.ndarray:
    """(n,) bool: the conservative states ``u`` (n, 4) with ρ ≤ 0 or ρe ≤ 0, or not finite."""
    with np.errstate(all="ignore"):
        return ~((u[:, 0] > 0.0) & (_rho_e(u) > 0.0))


def drained(u_high: np.ndarray, u_lim: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """(n,) bool: the points whose limited ρ or ρe (``u_lim``) fell below the smaller of the
    unlimited state's (``u_high``) and its lower bound (``bounds`` [:, 0], [:, 1]), or whose
    limited ρ rose above the larger of the unlimited state's and its upper bound (``bounds``
    [:, 2]): the pair fluxes' share that goes back to an exempt end floods it as well (measured
    on the free piston at level 2: a source point at the front face from ρ 0.0024 to 9.7 kg/m³
    at T = 0.37 K in one limiting, p < 0 in the next pass; docs/verification/free_piston.md
    §10)."""
    with np.errstate(all="ignore"):
        return ((u_lim[:, 0] < np.minimum(u_high[:, 0], bounds[:, 0]))
                | (u_lim[:, 0] > np.maximum(u_high[:, 0], bounds[:, 2]))
                | ~(_rho_e(u_lim) >= np.minimum(_rho_e(u_high), bounds[:, 1])))
