"""The penalty coupling's ``fictitious_state = "extend"``: the gas the drag holds in a body
replaced by the faces' gas, its mass and energy booked.

Under the penalty the drag holds a gas of its own in each body, whose pressure the smooth basis
carries onto the faces (docs/verification/free_piston.md §10.4). After each pass's joint lumped
solve, the gas columns (p, T: all but the velocity) of the increment at each control point A
whose basis lies mostly in the bodies (Σ_q V_q N_A(x_q) ≥ ½ ∫N_A dΩ over the drag's quadrature
points, at the α level) are replaced by Δ_A = (target_A − Y_A)/(γΔt), so the update lands Y_A's
p, T on the strong coupling's target (coupling/fictitious_fill.py: the nearest outside point's
state next to the outside, the harmonic fill of log p, log T deeper, the lean); the velocity
columns keep the drag's solve.

The booking. The fluid's rows sum to ∫U̇ + the boundaries' flux; the solve leaves each row's
linearised residual R_A + L_A Δ_A at 0 (L_A the pass's lumped left side), except the replaced
ones. So the step's ∫U̇ = −flux + Σ_{A∈C} (R_A + L_A Δ_A)[gas rows] of the last pass: that sum is
the condition's source, integrated like the strong coupling's (``extension``, taken out of the
budget's mass and energy totals). After each pass the replaced rows' residual, which the
background's limiter sums as the step's conservative rate, is left at −L_A Δ_A, as the solved
rows' is (:meth:`PenaltyFill.after_pass`).

The arrays over the control points are allocated once; per pass only the target's
(n_covered,)-sized ones are made (the lean's share gathered for ``lean``, and what
FictitiousFill.target and lean, shared with strong, return). The kernels' numpy twins are in
coupling/reference.py (tests/coupling/test_penalty_fill.py).
"""

from __future__ import annotations

import numba
import numpy as np

from blastfsi.core.budget import AlphaImpulse
from blastfsi.core.levels import StepLevels

from .base import basis_measure, ctrl_spacing
from .fictitious_fill import FictitiousFill, lean


@numba.njit(cache=True, nogil=True)
def cover_add_into(idx, val, inside, volumes, fractions, out):
    """Add Σ_q V_q N_A(x_q) of one body to ``out`` (n_ctrl,): q = P n_sub + j over the drag's
    quadrature points (``idx``, ``val`` (n n_sub, nloc), ``inside`` (n n_sub,)), V_q = V_P w_j."""
    m, nloc = idx.shape
    n_sub = fractions.shape[0]
    for q in range(m):
        if inside[q]:
            vol = volumes[q // n_sub] * fractions[q % n_sub]
            for a in range(nloc):
                out[idx[q, a]] += vol * val[q, a]


@numba.njit(cache=True, nogil=True)
def replace_gas_into(rows, gas, target, y, fixed, gamma_dt, lhs, res, delta, source, rate):
    """At the control points ``rows`` set the increment's columns ``gas`` to (target − Y)/(γΔt)
    (a fixed entry keeps its 0), then ``source[A]`` (n_ctrl, n_gas) = R_A + L_A Δ_A in those
    rows and ``rate`` (n_gas,) its sum over them."""
    n_gas = gas.shape[0]
    k = delta.shape[1]
    rate[:] = 0.0
    for i in range(rows.shape[0]):
        a = rows[i]
        for g in range(n_gas):
            c = gas[g]
            if not fixed[a, c]:
                delta[a, c] = (target[i, g] - y[a, c]) / gamma_dt
        for g in range(n_gas):
            c = gas[g]
            r = res[a, c]
            for j in range(k):
                r += lhs[a, c, j] * delta[a, j]
            source[a, g] = r
            rate[g] += r


@numba.njit(cache=True, nogil=True)
def subtract_source_into(rows, gas, source, res):
    """res[rows, gas] −= source[rows] (what is left is −L Δ, as at the solved rows)."""
    for i in range(rows.shape[0]):
        for g in range(gas.shape[0]):
            res[rows[i], gas[g]] -= source[rows[i], g]


class PenaltyFill:
    """The condition and its booked source for one penalty system (module docstring)."""

    def __init__(self, background, levels: StepLevels, fractions: np.ndarray):
        self.background = background
        n_ctrl, n_fields = background.block.shape
        mom = set(background.momentum_rows)
        self.gas_rows = np.array([k for k in range(n_fields) if k not in mom], dtype=np.int64)
        self._fractions = fractions
        measure = basis_measure(background)
        self._half_measure = 0.5 * measure
        self._measure = measure
        ctrl = background.control_points
        self._fill = FictitiousFill(ctrl / ctrl_spacing(ctrl))
        self._covered = np.zeros(n_ctrl)
        self._inside = np.zeros(n_ctrl, dtype=bool)
        self._cover = np.zeros(n_ctrl, dtype=bool)  # the mask ``_rows`` was taken from
        self._rows = np.zeros(0, dtype=np.int64)
        self._share = np.zeros(n_ctrl)              # each point's basis share in the gas
        self._gas = np.zeros((n_ctrl, len(self.gas_rows)))
        self._source = np.zeros((n_ctrl, len(self.gas_rows)))  # R + L Δ at the replaced rows
        self._rate = np.zeros(len(self.gas_rows))  # the last pass's source (mass, energy)
        self.replaced: np.ndarray | None = None     # the rows the last pass replaced
        self.extension = AlphaImpulse(levels, len(self.gas_rows))

    def replace_increments(self, transfers, solids, lhs: np.ndarray, gamma_dt: float,
                           delta: np.ndarray) -> None:
        """After the joint solve: the covered points' gas columns of ``delta`` (n_ctrl, k) land
        them on the target; ``lhs`` (n_ctrl, k, k) the solve's left side."""
        block = self.background.block
        covered = self._covered
        covered[...] = 0.0
        for solid, tr in zip(solids, transfers):
            cover_add_into(tr.idx, tr.val, tr.inside, solid.volumes, self._fractions, covered)
        inside = self._inside
        np.greater_equal(covered, self._half_measure, out=inside)
        n_inside = int(np.count_nonzero(inside))
        self._rate[...] = 0.0
        self.replaced = None
        if n_inside == 0 or n_inside == len(inside):  # the fill needs both sides
            return
        if not np.array_equal(inside, self._cover):  # a new cover (every few steps at most)
            np.copyto(self._cover, inside)
            self._rows = np.flatnonzero(inside)
        rows = self._rows
        np.divide(covered, self._measure, out=self._share)
        np.subtract(1.0, self._share, out=self._share)
        np.take(block.q[0], self.gas_rows, axis=1, out=self._gas)
        target = self._fill.target(inside, self._gas,
                                   lean(self._share[rows], self.background.config.degree))
        replace_gas_into(rows, self.gas_rows, target, block.q[0], block.fixed, gamma_dt, lhs,
                         block.residual, delta, self._source, self._rate)
        self.replaced = rows

    def after_pass(self) -> None:
        """The limiter reads the residual's sum as the step's conservative rate, the solved
        rows' R = −L Δ: the replaced rows' R less their source leaves the same, so its target
        carries the booked source (zeroed, as under strong, the restoration undid the fill's
        jumps wherever the limiter acted: the free piston's level 0, §11)."""
        if self.replaced is not None:
            subtract_source_into(self.replaced, self.gas_rows, self._source,
                                 self.background.block.residual)

    def book(self, dt: float) -> None:
        """Book the last pass's source; at the step's acceptance."""
        self.extension.add(self._rate, dt)

    def take_out_of(self, totals: np.ndarray) -> None:
        """The budget's totals less what the condition added to mass and energy."""
        totals[self.gas_rows] -= self.extension.total

    def state_dict(self) -> dict:
        return {"coupling/extension_rate": self.extension.rate.copy(),
                "coupling/extension_total": self.extension.total.copy()}

    def arrays(self) -> dict:
        """The checkpointed arrays, by key, to load into."""
        return {"coupling/extension_rate": self.extension.rate,
                "coupling/extension_total": self.extension.total}
