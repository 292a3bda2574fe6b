"""The explicit stability limit ω·Δt of a time integrator on an order-2 block.

The limit of the explicit generalized-α predictor–multicorrector (mass-only left-hand side) on
ẍ = −ω²x depends on ρ∞ and the number of passes, and for order-2 blocks it is not the
first-order value: with 3 passes it is 1.18 at ρ∞ = 0.5 and 0.86 at ρ∞ = 0.75, with 2 or 4
passes 1.92 at ρ∞ = 0.5; at ρ∞ = 1 it is 2 = sqrt(α_m/(α_f β)), where the corrector stops
contracting (docs/verification/rkpm.md). :func:`explicit_limit` measures it by running the
integrator itself on a one-dof oscillator, so it follows any change of the integrator; an
integrator hands it to the participants as :meth:`StepLevels.omega_dt_limit
<blastfsi.core.levels.StepLevels.omega_dt_limit>` (a solid's stable step is that limit over its
highest frequency).
"""

from __future__ import annotations

import numpy as np

from .blocks import Block, Tangent
from .errors import SceneError
from .interfaces import System, TimeIntegrator

#: growth per step above which a sampled ω·Δt counts as unstable
GROWTH_TOL = 1e-9


class _Oscillator(System):
    """ẍ + x = 0 as one order-2 block (ω = 1, so Δt = ω·Δt)."""

    def __init__(self):
        self.blocks = [Block.zeros("x", 2, 1, 1)]
        self._mass = Tangent.mass_only(2, np.ones((1, 1)))

    def evaluate(self, t, dt):
        b = self.blocks[0]
        np.add(b.qa[2], b.qa[0], out=b.residual)
        return {"x": self._mass}

    def accept_step(self, t_new, dt):
        pass

    def stable_dt(self):
        return []

    def state_dict(self):
        return {}

    def load_state_dict(self, state):
        pass


def spectral_radius(integrator: TimeIntegrator, omega_dt: float) -> float:
    """Spectral radius of the integrator's one-step map (d, v, a) → (d, v, a) at ω·Δt."""
    amp = np.empty((3, 3))
    for j in range(3):
        osc = _Oscillator()
        b = osc.blocks[0]
        for i in range(3):
            b.q[i][...] = 1.0 if i == j else 0.0
        integrator.step(osc, 0.0, omega_dt)
        amp[:, j] = [b.q[i][0, 0] for i in range(3)]
    return float(np.max(np.abs(np.linalg.eigvals(amp))))


def explicit_limit(integrator: TimeIntegrator, step: float = 0.005, upper: float = 4.0) -> float:
    """The first sampled ω·Δt (grid ``step``) at which the scheme amplifies, minus one step."""
    x = step
    while x <= upper:
        if spectral_radius(integrator, x) > 1.0 + GROWTH_TOL:
            break
        x += step
    limit = x - step
    if limit < 0.1:
        raise SceneError("time.passes", f"the explicit {integrator.levels.label} amplifies "
                         f"undamped vibration already at ω·Δt = {x:.3g}",
                         value=integrator.levels.passes, hint="use passes = 3 (the default) "
                         "or 2, 4")
    return limit
