"""The per-step budget of mass, momentum and energy of a system, for the time series.

Every participant advances with the same generalized-α weights, so each total P (fluid ∫U at the
quadrature points, a solid's Σ m v) obeys P_{n+1} − P_n = Δt((1 − γ)Ṗ_n + γ Ṗ_{n+1}), and its
residual fixes the α_m-level rate Ṗ_αm = (1 − α_m)Ṗ_n + α_m Ṗ_{n+1} from the forces of the pass.
A force that a residual evaluation reports (the boundary's, the fluid's quadrature defect) is
therefore turned into an impulse with the same recursion (:class:`AlphaImpulse`), and what
remains after the boundary's impulse is the imbalance: the defect plus what the unconverged
corrector leaves (the last pass's update is linearised and lumped: it cancels the summed
residual only to first order in its increment). Columns: ``docs/verification/coupling.md`` §5.
"""

from __future__ import annotations

import math

import numpy as np

from .interfaces import BoundaryRates, budget_quantities
from .levels import StepLevels

_KERNELS = None


def _kernels():
    """The numba kernels of :meth:`AlphaImpulse.add` and :meth:`Budget.accept` over flat
    arrays, compiled on first use; element by element the same operations as the numpy
    expressions they replaced (same bits)."""
    global _KERNELS
    if _KERNELS is None:
        import numba

        @numba.njit(cache=True, nogil=True)
        def impulse_entry(source, dt, alpha_m, gamma, rate, step, total, k):
            new = (source - (1.0 - alpha_m) * rate[k]) / alpha_m
            step[k] = dt * ((1.0 - gamma) * rate[k] + gamma * new)
            total[k] += step[k]
            rate[k] = new

        @numba.njit(cache=True, nogil=True)
        def impulse_add(source, dt, alpha_m, gamma, rate, step, total):
            for k in range(rate.shape[0]):
                impulse_entry(source[k], dt, alpha_m, gamma, rate, step, total, k)

        @numba.njit(cache=True, nogil=True)
        def accept(sides, defect, totals, dt, alpha_m, gamma, b_rate, b_step, b_total, d_rate,
                   d_step, d_total, booked, change):
            # False (nothing written) unless every array has the totals' length; the sides
            # summed in order from 0, as Python's sum
            n = booked.shape[0]
            ok = defect.shape[0] == n and totals.shape[0] == n
            for side in sides:
                ok = ok and side.shape[0] == n
            if not ok:
                return False
            for k in range(n):
                source = 0.0
                for side in sides:
                    source += side[k]
                impulse_entry(source, dt, alpha_m, gamma, b_rate, b_step, b_total, k)
                impulse_entry(defect[k], dt, alpha_m, gamma, d_rate, d_step, d_total, k)
                change[k] = totals[k] - booked[k]
                booked[k] = totals[k]
            return True

        _KERNELS = impulse_add, accept
    return _KERNELS


class AlphaImpulse:
    """Impulse (n,) of a source given at the α_m level, integrated with the integrator's weights.

    ``rate`` is the source's rate at t_n (zero at the start, like the fluid's committed U̇ and a
    solid at rest); ``step`` the last step's impulse, ``total`` the sum over the run.
    """

    def __init__(self, levels: StepLevels, n: int):
        self.levels = levels
        self.rate = np.zeros(n)
        self.step = np.zeros(n)
        self.total = np.zeros(n)

    def add(self, source: np.ndarray, dt: float) -> None:
        """rate_{n+1} = (source − (1 − α_m) rate_n)/α_m; step = Δt((1 − γ) rate_n + γ rate_{n+1});
        total += step (one compiled call: the per-step budget books several of these)."""
        p = self.levels
        src = np.ascontiguousarray(source, dtype=float).reshape(-1)
        if src.size != self.rate.size:       # a source broadcast over the impulse's shape
            src = np.ascontiguousarray(np.broadcast_to(source, self.rate.shape),
                                       dtype=float).reshape(-1)
        _kernels()[0](src, dt, p.alpha_m, p.gamma, self.rate.reshape(-1),
                      self.step.reshape(-1), self.total.reshape(-1))


class Budget:
    """Totals, boundary impulse, quadrature defect and imbalance of (mass, momentum, energy)
    in ``dim`` dimensions (:func:`~blastfsi.core.interfaces.budget_quantities`)."""

    def __init__(self, levels: StepLevels, dim: int):
        self.quantities = budget_quantities(dim)
        n = len(self.quantities)
        self.boundary = AlphaImpulse(levels, n)
        self.defect = AlphaImpulse(levels, n)
        self.initial = np.full(n, np.nan)
        self.totals = np.full(n, np.nan)
        self.step_change = np.zeros(n)
        self.sides: dict[str, np.ndarray] = {}
        self._levels = levels

    @property
    def started(self) -> bool:
        return not math.isnan(self.initial[0])

    def start(self, totals: np.ndarray) -> None:
        self.initial[...] = totals
        self.totals[...] = totals

    def accept(self, totals: np.ndarray, rates: BoundaryRates, dt: float) -> None:
        """Book one accepted step: the new totals and the boundary rates of its last pass."""
        self.sides = rates.sides
        sides = tuple(rates.sides.values())
        p, b, d = self._levels, self.boundary, self.defect
        # one compiled call for the step's bookkeeping where the arrays are flat (the
        # contract's (d + 2,) of every side and the defect)
        if sides and _kernels()[1](
                sides, rates.defect, totals, dt, p.alpha_m, p.gamma, b.rate, b.step, b.total,
                d.rate, d.step, d.total, self.totals, self.step_change):
            return
        self.boundary.add(sum(sides), dt)
        self.defect.add(rates.defect, dt)
        np.subtract(totals, self.totals, out=self.step_change)
        self.totals[...] = totals

    def columns(self) -> dict[str, float]:
        out = {}
        step_imbalance = self.step_change - self.boundary.step
        for k, q in enumerate(self.quantities):
            out[f"budget_{q}_total"] = float(self.totals[k])
            out[f"budget_{q}_boundary"] = float(self.boundary.total[k])
            out[f"budget_{q}_defect"] = float(self.defect.total[k])
            out[f"budget_{q}_imbalance"] = float(self.totals[k] - self.initial[k]
                                                 - self.boundary.total[k])
            out[f"budget_{q}_step_imbalance"] = float(step_imbalance[k])
            out[f"budget_{q}_step_corrector"] = float(step_imbalance[k] + self.defect.step[k])
        for side, rate in self.sides.items():
            for k, force in enumerate(rate[1:-1]):
                out[f"fluid_{side}_force_{'xyz'[k]}"] = float(force)
        return out

    def state_dict(self) -> dict:
        return {"budget/initial": self.initial.copy(), "budget/totals": self.totals.copy(),
                "budget/boundary_rate": self.boundary.rate.copy(),
                "budget/boundary_total": self.boundary.total.copy(),
                "budget/defect_rate": self.defect.rate.copy(),
                "budget/defect_total": self.defect.total.copy()}

    def load_state_dict(self, state: dict) -> None:
        """Restore; a checkpoint written before budgets existed starts the budget afresh."""
        if "budget/initial" not in state:
            self.initial[...] = np.nan
            return
        for key, arr in (("initial", self.initial), ("totals", self.totals),
                         ("boundary_rate", self.boundary.rate),
                         ("boundary_total", self.boundary.total),
                         ("defect_rate", self.defect.rate), ("defect_total", self.defect.total)):
            arr[...] = state[f"budget/{key}"]
