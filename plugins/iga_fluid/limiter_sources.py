"""The bound the limiter holds a coupling's source points to: a positivity floor at the accepted
step (docs/verification/fluid.md §5, "Penalty sources").

A penalty's stiff drag acts on the control points whose basis reaches the body's points
(``IGAFluid.mark_source_points``). In the corrector's passes those points overshoot before the
passes converge (the kinetic exchange's pass iterates reach ρe = −2.8 × the lower bound, the
accepted states stay above 9.7 ×): limited there, the drag's energy exchange was spoilt, so in
the passes they are held to no bounds. The accepted step is another matter: a state committed
with ρ ≤ 0 or ρe ≤ 0 stops the run, and the tight wall under penalty did so at step 54, where
the fluid's own flux update, not the drag, drained a point inside the plate at a constant rate
(0.0096 kg/m³ of 0.12 per step; the drag's share of the change in ρ and ρE was 1e-4 and 1e-5).

So at the accepted step the source points get the lower bounds every other point has (κ × the
smallest ρ and ρe over their neighbours, of the step's start and of the low-order update) and
no upper bounds: the drag may take them anywhere above, the fluid's update not below. The pair
limiting then blends such a point's pairs towards the low-order (invariant-domain) state just
enough, as the positivity limiter of Zhang & Shu (*On positivity-preserving high order
discontinuous Galerkin schemes for compressible Euler equations on rectangular meshes*,
J. Comput. Phys. 229, 2010, 8918–8934) blends a high-order state towards a positive mean, here in
the conservative pair form of Guermond, Nazarov, Popov & Tomas (SIAM J. Sci. Comput. 40, 2018,
A3211–A3239). Where a source point's state is above its floor (every accepted step of the
energy-exchange set-up) nothing changes, bit for bit.
"""

from __future__ import annotations

import numpy as np


def floor_bounds_into(bounds: np.ndarray, sourced: np.ndarray, out: np.ndarray) -> None:
    """``out`` (n, 4): ``bounds`` (the limiter's, :data:`.limiter.N_BOUNDS` columns: lowest ρ,
    lowest ρe, highest ρ, highest E) with no upper bounds at the ``sourced`` points."""
    np.copyto(out, bounds)
    out[sourced, 2:] = np.inf


def lost_points(u: np.ndarray, sourced: np.ndarray) -> np.ndarray:
    """The ``sourced`` points whose conservative state ``u`` (n, 4) is not finite: the limiter
    leaves the whole state unlimited then (``PairFluxLimiter.limit_into``'s exempt points), so
    the check stops the run there (an explicit drag past its step limit) instead of the
    low-order state taking the point's place."""
    return sourced & ~np.isfinite(u).all(axis=1)
