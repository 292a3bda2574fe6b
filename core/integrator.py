"""Explicit generalized-α predictor–multicorrector over blocks of unknowns, with a lumped LHS.

Parameters (Jansen–Whiting–Hulbert, first-order form; formulation-notes §b.1)::

    α_m = ½ (3 − ρ∞)/(1 + ρ∞),   α_f = 1/(1 + ρ∞),   γ = ½ + α_m − α_f,   β = ¼ (1 + α_m − α_f)²

One set of parameters serves every block, first and second order alike, as in the paper's codes:
a strongly coupled solid's velocity *is* the fluid's, so the two must share α.

Step (for a block of order k with derivatives q[0..k]; Δ is the increment of q[k]):

* predictor: q[k] ← ((γ − 1)/γ) q[k]_n, q[k−1] ← q[k−1]_n, and for k = 2
  q[0] ← q[0]_n + Δt q[1]_n + ½Δt² ((1 − 2β) q[2]_n + 2β q[2]⁰) (a Newmark-consistent start);
* each pass: α-levels ``qa[i] = q[i]_n + α_f (q[i] − q[i]_n)`` for i < k and α_m for i = k;
  the system fills R; the integrator solves ``LHS Δ = −R`` per node with
  ``LHS = α_m ∂R/∂q[k] + α_f γ Δt ∂R/∂q[k−1] (+ α_f β Δt² ∂R/∂q[0])``, the rows in
  ``block.fixed`` replaced by identity; then ``q[k] += Δ``, ``q[k−1] += γΔt Δ``,
  ``q[k−2] += βΔt² Δ``.

With only the mass in the Tangent the scheme is explicit; at least three passes are needed for
undamped oscillation (``docs/verification/integrator.md``). With the full linear tangent one pass is
the implicit generalized-α method.

A background that declares its update explicit and that nothing couples to
(``System.explicit_background``) skips the passes: its block is set to its own explicit target.
"""

from __future__ import annotations

import logging
import math
from functools import lru_cache, partial

import numpy as np

from . import debug
from .blocks import Block
from .interfaces import System, TimeIntegrator
from .levels import StepLevels
from .linalg import solve_lumped_into
from .stability import explicit_limit
from .step_kernels import alpha_levels_into, predict_into, update_into

log = logging.getLogger(__name__)


class NonFiniteIncrement(FloatingPointError):
    """A corrector pass produced a non-finite increment (a singular lumped left-hand side, or a
    non-finite residual). Raised at once, before the next pass spreads it through the coupling,
    so that the participants' checks still find where it started."""

    def __init__(self, block: str, pass_index: int):
        self.block, self.pass_index = block, pass_index
        super().__init__(f"non-finite increment of block {block!r} in corrector pass {pass_index}")


def generalized_alpha_levels(rho_inf: float, passes: int, substeps: int = 1) -> StepLevels:
    """The :class:`StepLevels` of the explicit generalized-α with spectral radius ``rho_inf``
    at infinity and ``passes`` corrector passes (the formulas of the module docstring);
    ``substeps`` > 1: the bodies take that many sub-steps per step (multi-rate, a system that
    sub-cycles them does it; ``coupling/multirate.py``)."""
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError(f"rho_inf must lie in [0, 1] (got {rho_inf})")
    if int(passes) != passes or passes < 1:
        raise ValueError(f"passes must be a whole number >= 1 (got {passes})")
    alpha_m = 0.5 * (3.0 - rho_inf) / (1.0 + rho_inf)
    alpha_f = 1.0 / (1.0 + rho_inf)
    gamma = 0.5 + alpha_m - alpha_f
    beta = 0.25 * (1.0 + alpha_m - alpha_f) ** 2
    label = f"generalized-α (ρ∞ = {rho_inf:g}, {int(passes)} passes"
    label += f", bodies in {int(substeps)} sub-steps)" if substeps > 1 else ")"
    return StepLevels(alpha_m, alpha_f, gamma, beta, int(passes), label,
                      partial(_oscillator_limit, rho_inf, int(passes)), int(substeps))


@lru_cache(maxsize=32)
def _oscillator_limit(rho_inf: float, passes: int) -> float:
    return explicit_limit(GeneralizedAlpha(rho_inf, passes))


class GeneralizedAlpha(TimeIntegrator):
    """The paper's explicit generalized-α predictor–multicorrector.

    ``rho_inf`` in [0, 1] is the spectral radius at infinity; ``passes`` ≥ 1 corrector passes.
    ``levels`` (:func:`generalized_alpha_levels`) is what every participant is built with.
    Work arrays are allocated once per block and reused.
    """

    def __init__(self, rho_inf: float = 0.5, passes: int = 3, substeps: int = 1, *,
                 levels: StepLevels | None = None):
        # ``levels`` given: step with those (a multi-rate system's bodies take their sub-steps
        # so; ``levels.substeps`` is then the system's business, not this integrator's)
        self.levels = levels or generalized_alpha_levels(rho_inf, passes, substeps)
        self._old: dict[str, list[np.ndarray]] = {}
        self._delta: dict[str, np.ndarray] = {}
        self._lhs_work: dict[str, dict] = {}
        self._debug = debug.enabled()

    def _work(self, block: Block):
        old = self._old.get(block.name)
        if old is None or old[0].shape != block.shape:
            old = [np.empty(block.shape) for _ in block.q]
            self._old[block.name] = old
            self._delta[block.name] = np.empty(block.shape)
        return old, self._delta[block.name]

    def step(self, system: System, t: float, dt: float) -> None:
        if system.explicit_background is not None:
            self._explicit_step(system, system.explicit_background, t, dt)
            return
        p = self.levels
        blocks = system.blocks
        system.begin_step(t, dt)
        for block in blocks:
            old, _ = self._work(block)
            for src, dst in zip(block.q, old):
                np.copyto(dst, src)
            predict_into(block.q, old, dt, p.gamma, p.beta)
        t_alpha = t + p.alpha_f * dt
        for k in range(p.passes):
            for block in blocks:
                alpha_levels_into(block.q, self._old[block.name], block.qa, p.alpha_f,
                                  p.alpha_m)
            tangents = system.evaluate(t_alpha, dt)
            if self._debug:
                for block in blocks:
                    problem = debug.check_block_outputs(block, tangents[block.name])
                    if problem:
                        log.warning("BLASTFSI_DEBUG: %s (pass %d of the step from t = %.6g s)",
                                    problem, k + 1, t)
            if not system.solve_increments(tangents, dt, p, self._delta):
                for block in blocks:
                    work = self._lhs_work.setdefault(block.name, {})
                    solve_lumped_into(block, tangents[block.name], dt, p,
                                      self._delta[block.name], work)
            bad = [block.name for block in blocks
                   if not update_into(block.q, self._delta[block.name], dt, p.gamma, p.beta)]
            if bad:
                raise NonFiniteIncrement(bad[0], k + 1)
            system.after_pass(t_alpha, dt)
        system.accept_step(t + dt, dt)

    def _explicit_step(self, system: System, background, t: float, dt: float) -> None:
        """A lone explicit background's step: its block set to the state the passes land on
        (they would reach it only through its secant solve, to round-off), Ẏ from the rate
        rule Y_{n+1} = Y_n + Δt((1 − γ)Ẏ_n + γ Ẏ_{n+1}) as an update of the passes leaves it.
        The α-levels ``qa`` are not formed: without a coupling nothing reads them."""
        gamma = self.levels.gamma
        block = background.block
        old, _ = self._work(block)
        system.begin_step(t, dt)
        y, rate, y_old = block.q[0], block.q[1], old[0]
        np.copyto(y_old, y)
        background.explicit_state_into(t, dt, y)
        if not _rate_rule_kernel()(y, y_old, rate, 1.0 / (gamma * dt), (gamma - 1.0) / gamma):
            raise NonFiniteIncrement(block.name, 1)
        system.accept_step(t + dt, dt)


_RATE_RULE = None


def _rate_rule_kernel():
    """The explicit step's rate rule over a block's (2-D) arrays, compiled on first use: False
    (nothing written) if the new state y has a non-finite entry, else y_old ← (y − y_old) c_new
    and rate ← rate c_old + y_old, the operations of the numpy form in the same order (same
    bits): c_new = 1/(γ Δt), c_old = (γ − 1)/γ."""
    global _RATE_RULE
    if _RATE_RULE is None:
        import numba

        @numba.njit(cache=True, nogil=True)
        def rate_rule(y, y_old, rate, c_new, c_old):
            n, m = y.shape
            for i in range(n):
                for j in range(m):
                    if not math.isfinite(y[i, j]):
                        return False
            for i in range(n):
                for j in range(m):
                    d = (y[i, j] - y_old[i, j]) * c_new
                    y_old[i, j] = d
                    rate[i, j] = rate[i, j] * c_old + d
            return True

        _RATE_RULE = rate_rule
    return _RATE_RULE


