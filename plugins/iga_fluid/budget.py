"""What the sides of the box exchange with the fluid: the budget terms of one residual evaluation.

The residual is in quasi-linear form, R_A = ∫N_A (U̇ + A_i Y_,i) + Σ ∫∂N_A(...) (Galerkin,
viscous, SUPG, DC), so with Σ_A N_A = 1 and Σ_A ∂N_A = 0 its sum over all rows (fixed rows
included, before they are zeroed) is::

    Σ_A R_A = ∫U̇ + Q,        Q = Σ_q w_q (A_i Y_,i)(x_q)   (the divergence ∂_i F_i by quadrature)

Nothing in that form names the boundary: the flux F·n through each side is carried by Q, which
would equal Σ_sides ∮ F(Y)·n if the quadrature were exact. It is not (F is rational in Y), and the
difference ε = Q − Σ_s ∮_s F·n is the quasi-linear form's non-conservation, reported on its own
(``defect``). What side s adds to the fluid's totals per unit time is then::

    B_s = Σ_{rows fixed by s} R_A − ∮_s F(Y)·n ds − (farfield term of s)

the reaction of its strongly constrained rows (the residual those rows carry before they are
zeroed: the nodal force the constraint applies) less the flux the quasi-linear form lets out.
For a slip wall u·n = 0 on the side itself (open knot vectors: only the side's own control
points are non-zero there), so ∮F·n = (0, ∮p n, 0) exactly with p + 1 Gauss points per span, and
a gas at rest at pressure p gives B = p L n_inward on each side. A converged step then satisfies
∫U̇ = Σ_s B_s − ε exactly (``docs/verification/coupling.md``).

The reaction belongs to the state the step ends in, not to the last evaluation: the last pass's
update Δ (of Ẏ, with Y += γΔt Δ) changes the inertia of the fixed rows too, through the lumped
mass's couplings between a node's fixed and free components. The update's own linearisation,
α_m M̃ Δ, is added to the fixed rows (:meth:`SideBudget.rates`); with it the summed change of
∫U̇ that the update makes is booked in full (row-sum lumping keeps sums), and only what the
update's linearisation misses is left to the imbalance.
"""

from __future__ import annotations

import numba
import numpy as np

from . import kernels as K

SIDES = ("left", "right", "bottom", "top")
OUTWARD = {"left": (-1.0, 0.0), "right": (1.0, 0.0), "bottom": (0.0, -1.0), "top": (0.0, 1.0)}
#: the velocity column a slip wall on each side fixes (its normal component)
NORMAL_COLUMN = {"left": 1, "right": 1, "bottom": 2, "top": 2}


def side_quadrature(space, side: str, n_gauss: int):
    """Gauss points on one side: ``(points (m, 2), outward normals (m, 2), weights (m,))`` [m]."""
    xi, wg = np.polynomial.legendre.leggauss(n_gauss)
    axis = 1 if side in ("left", "right") else 0        # the coordinate along the side
    n_el = space.ny if axis == 1 else space.nx
    h = space.h[axis]
    along = (space.lower[axis] + (np.arange(n_el)[:, None] + 0.5 + 0.5 * xi[None, :]) * h).ravel()
    across = {"left": space.lower[0], "right": space.upper[0], "bottom": space.lower[1],
              "top": space.upper[1]}[side]
    points = np.empty((along.size, 2))
    points[:, axis] = along
    points[:, 1 - axis] = across
    normals = np.tile(OUTWARD[side], (along.size, 1))
    return points, normals, np.tile(0.5 * h * wg, n_el)


def normal_fluxes(y: np.ndarray, thermo: np.ndarray, normals: np.ndarray, weights: np.ndarray,
                  bounds: np.ndarray, out: np.ndarray) -> None:
    """∮ F(Y)·n by quadrature on each side into ``out`` (n_sides, 4): (ρu_n, ρu u_n + p n,
    (ρE + p) u_n); side s has the points ``bounds[s]:bounds[s + 1]``.

    ``y`` (m, 4) and ``thermo`` (m, 7) at the quadrature points of all sides. The products
    are formed once for all points and dotted per side (each side's dots see the same
    entries and strides as a side alone: its bits).
    """
    rho = thermo[:, K.RHO]
    un = y[:, 1] * normals[:, 0] + y[:, 2] * normals[:, 1]
    wu = weights * un
    mom_x, mom_y = rho * y[:, 1], rho * y[:, 2]
    p_x, p_y = y[:, 0] * normals[:, 0], y[:, 0] * normals[:, 1]
    e_tot = thermo[:, K.E_INT] + 0.5 * (y[:, 1] ** 2 + y[:, 2] ** 2)
    enthalpy = rho * e_tot + y[:, 0]
    for s in range(out.shape[0]):
        a, b = bounds[s], bounds[s + 1]
        w, wus = weights[a:b], wu[a:b]
        out[s, 0] = wus @ rho[a:b]
        out[s, 1] = wus @ mom_x[a:b] + w @ p_x[a:b]
        out[s, 2] = wus @ mom_y[a:b] + w @ p_y[a:b]
        out[s, 3] = wus @ enthalpy[a:b]


class SideBudget:
    """The budget terms of the four sides at one residual evaluation (arrays allocated once).

    ``fixed_side`` (n_ctrl, 4) int: the side (index into ``SIDES``) whose constraint fixes each
    row, −1 on free rows. Per evaluation: :meth:`begin`, :meth:`add_reaction` for each array of
    rows that is about to be zeroed, :meth:`finish` with the interior sum and the inertia.
    Only the last evaluation of a step is read (:meth:`rates`, :attr:`defect`), so the side
    integrals ∮F·n wait until then, on a copy of the state they are of: a corrector pass
    does not pay for them.
    """

    def __init__(self, space, fixed_side: np.ndarray, gas):
        self.gas = gas
        flat = np.flatnonzero(fixed_side.ravel() >= 0)
        self._flat = flat
        self._key = fixed_side.ravel()[flat] * 4 + flat % 4          # side * 4 + column
        self._sums = np.empty(len(SIDES) * 4)
        self._completed = np.empty((len(SIDES), 4))
        self.reaction = np.zeros((len(SIDES), 4))
        self.farfield = np.zeros((len(SIDES), 4))
        self._flux = np.zeros((len(SIDES), 4))
        self._defect = np.zeros(4)
        self._residual_sum = np.zeros(4)
        self._inertia = np.zeros(4)
        self._flux_due = self._defect_due = False
        self._node = flat // 4
        self._col = flat % 4
        self._y_eval = np.zeros(fixed_side.shape)
        self._y_flux = np.zeros(fixed_side.shape)
        self._dt = np.nan
        # the Gauss points of all sides in one array, side s at bounds[s]:bounds[s + 1]
        quad = [side_quadrature(space, side, space.p + 1) for side in SIDES]
        self._bounds = np.cumsum([0] + [w.size for _, _, w in quad])
        self._normals = np.concatenate([nrm for _, nrm, _ in quad])
        self._weights = np.concatenate([w for _, _, w in quad])
        self._idx, self._val, _, _ = space.basis_at(np.concatenate([pts for pts, _, _ in quad]))
        self._y_sides = np.empty((self._weights.size, 4))
        self._thermo_sides = np.empty((self._weights.size, K.N_THERMO))

    def begin(self, y: np.ndarray, y_iterate: np.ndarray, dt: float) -> None:
        """Reset the reactions; ∮F·n of every side will be of the α-level state ``y`` (kept);
        ``y_iterate`` is the pass's Y (the update's starting point)."""
        _begin_into(y_iterate, y, self._y_eval, self._y_flux, self.reaction, self.farfield)
        self._flux_due = True
        self._dt = dt

    @property
    def flux(self) -> np.ndarray:
        """∮_s F·n (4 sides, 4) of the last :meth:`begin`'s state."""
        if self._flux_due:
            ys, th = self._y_sides, self._thermo_sides
            K.interpolate_points_into(self._y_flux, self._idx, self._val, ys)
            self.gas.thermo_into(ys[:, 0], ys[:, 3], th)
            normal_fluxes(ys, th, self._normals, self._weights, self._bounds, self._flux)
            self._flux_due = False
        return self._flux

    def add_reaction(self, residual: np.ndarray) -> None:
        """Add the fixed rows of ``residual`` (n_ctrl, 4) to their sides' reactions."""
        _add_reaction_into(residual.reshape(-1), self._flat, self._key, self._sums,
                           self.reaction.reshape(-1))

    def constrain(self, residual: np.ndarray, free: np.ndarray) -> None:
        """:meth:`add_reaction`, then ``residual *= free`` (0 on the fixed rows, 1 elsewhere):
        one loop, the same bits as the two calls (9 a step on the README demo)."""
        _constrain_into(residual, free, self._flat, self._key, self._sums, self.reaction)

    def finish(self, residual: np.ndarray, inertia: np.ndarray) -> None:
        """Keep the interior residual's column sums (``residual`` (n_ctrl, 4) before its fixed
        rows are zeroed) and the inertia for :attr:`defect`."""
        _finish_into(residual, inertia, self._residual_sum, self._inertia)
        self._defect_due = True

    @property
    def defect(self) -> np.ndarray:
        """ε = Q − Σ_s ∮_s F·n, with Q = Σ_A R_A − ∫U̇ from the interior residual's sum."""
        if self._defect_due:
            np.subtract(self._residual_sum, self._inertia, out=self._defect)
            self._defect -= self.flux.sum(axis=0)
            self._defect_due = False
        return self._defect

    def rates(self, y_end: np.ndarray, mass: np.ndarray, params) -> dict[str, np.ndarray]:
        """B_s (4,) per side: what side s adds to (mass, momentum x, momentum y, energy) per
        unit time [kg/s, N, N, W per unit thickness], the fixed rows completed with the last
        update α_m M̃ Δ, Δ = (``y_end`` − Y of the pass)/(γΔt); ``mass`` (n_ctrl, 4, 4) is the
        lumped ∂R/∂Ẏ that update was solved with."""
        completed = self._completed
        _completed_reactions_into(y_end, self._y_eval, mass, self._node, self._col, self._key,
                                  params.gamma * self._dt, params.alpha_m,
                                  self.reaction.reshape(-1), self._sums, completed.reshape(-1))
        flux = self.flux
        return {side: completed[s] - flux[s] - self.farfield[s]
                for s, side in enumerate(SIDES)}


@numba.njit(cache=True, nogil=True)
def column_sums_into(a, out):
    """out (k,) = the column sums of ``a`` (n, k), k ≥ 2, row by row from zero: numpy's order
    for ``a.sum(axis=0)`` of such a C-ordered array (one column is summed pairwise instead)."""
    for j in range(out.shape[0]):
        out[j] = 0.0
    for i in range(a.shape[0]):
        for j in range(out.shape[0]):
            out[j] += a[i, j]


@numba.njit(cache=True, nogil=True)
def _begin_into(y_iterate, y, y_eval, y_flux, reaction, farfield):
    """:meth:`SideBudget.begin`'s copies and resets in one call (3 a step)."""
    y_eval[:, :] = y_iterate
    y_flux[:, :] = y
    reaction[:, :] = 0.0
    farfield[:, :] = 0.0


@numba.njit(cache=True, nogil=True)
def _finish_into(residual, inertia, residual_sum, inertia_kept):
    """:meth:`SideBudget.finish`: :func:`column_sums_into` and the inertia's copy, one call."""
    column_sums_into(residual, residual_sum)
    inertia_kept[:] = inertia


@numba.njit(cache=True, nogil=True)
def _add_reaction_into(residual, flat, key, sums, reaction):
    """reaction += the sums by ``key`` of residual[flat], each from zero in the order of
    ``flat`` (``np.bincount``'s order: its bits)."""
    sums[:] = 0.0
    for i in range(flat.shape[0]):
        sums[key[i]] += residual[flat[i]]
    for k in range(reaction.shape[0]):
        reaction[k] += sums[k]


@numba.njit(cache=True, nogil=True)
def _constrain_into(residual, free, flat, key, sums, reaction):
    """:func:`_add_reaction_into` on ``residual`` (n, k) and ``reaction`` (n_sides, k), then
    residual *= free entry by entry (numpy's product: its bits, signed zeros and NaN
    included)."""
    _add_reaction_into(residual.reshape(-1), flat, key, sums, reaction.reshape(-1))
    for i in range(residual.shape[0]):
        for j in range(residual.shape[1]):
            residual[i, j] *= free[i, j]


@numba.njit(cache=True, nogil=True)
def _completed_reactions_into(y_end, y_eval, mass, node, col, key, gamma_dt, alpha_m, reaction,
                              sums, out):
    """``out`` = ``reaction`` + the sums by ``key`` of α_m M̃[node, col, :]·Δ[node], Δ =
    (y_end − y_eval)/(γΔt) at each fixed entry (``node``, ``col``): the former numpy form's
    bits (:func:`completed_reactions`): its dot of four products as ``np.einsum("ik,ik->i")``
    sums them, (p0 + p2) + (p1 + p3) onto 0 (numpy's two-lane SIMD loop, measured by the
    twin test), and ``np.bincount``'s sums from zero in order."""
    sums[:] = 0.0
    for i in range(node.shape[0]):
        a, c = node[i], col[i]
        p0 = mass[a, c, 0] * ((y_end[a, 0] - y_eval[a, 0]) / gamma_dt)
        p1 = mass[a, c, 1] * ((y_end[a, 1] - y_eval[a, 1]) / gamma_dt)
        p2 = mass[a, c, 2] * ((y_end[a, 2] - y_eval[a, 2]) / gamma_dt)
        p3 = mass[a, c, 3] * ((y_end[a, 3] - y_eval[a, 3]) / gamma_dt)
        sums[key[i]] += alpha_m * (0.0 + ((p0 + p2) + (p1 + p3)))
    for k in range(out.shape[0]):
        out[k] = reaction[k] + sums[k]


def completed_reactions(y_end, y_eval, mass, node, col, key, gamma_dt, alpha_m, reaction):
    """Plain-numpy twin of :func:`_completed_reactions_into` (the former ``rates``), (16,)."""
    delta = (y_end[node] - y_eval[node]) / gamma_dt
    update = alpha_m * np.einsum("ik,ik->i", mass[node, col], delta)
    return reaction + np.bincount(key, weights=update, minlength=reaction.size)
