"""Plain-numpy twins of :mod:`.penalty_kernels` and :mod:`.penalty_fill` (the array form the
penalty had before its loops; Π and Πᵀ as scipy CSR products, which ``PointTransfer`` reproduces
bitwise), each under its kernel's name and signature, less the kernels' scratch arguments."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def _transfer(idx, val, n_ctrl):
    """Π (m, n_ctrl) and Πᵀ as CSR matrices from the padded basis arrays."""
    m, nloc = idx.shape
    pi = sp.csr_matrix((val.ravel(), idx.ravel(), np.arange(0, m * nloc + 1, nloc)),
                       shape=(m, n_ctrl))
    return pi, pi.T.tocsr()


def _condensed(c, alpha_m, cv, node_drag, mass):
    k = c * np.broadcast_to(cv[:, None], (cv.size, mass.shape[1]))
    return k, c * node_drag, alpha_m * mass


def condense_into_fluid(c, alpha_m, cv, node_drag, mass, residual, fixed, idx, val, mom, vel,
                        res_f, drag_f):
    n_sub = idx.shape[0] // residual.shape[0]
    _, pi_t = _transfer(idx, val, res_f.shape[0])
    k, k_node, s = _condensed(c, alpha_m, cv, node_drag, mass)
    fixed_q = np.repeat(fixed, n_sub, axis=0)
    share = np.where(fixed_q, 0.0, k / np.repeat(s + k_node, n_sub, axis=0))
    kept = np.where(fixed_q, k, k * np.repeat(s / (s + k_node), n_sub, axis=0))
    res_f[:, mom] += pi_t @ (share * np.repeat(residual, n_sub, axis=0))
    for j, v in enumerate(vel):
        drag_f[:, v] += (pi_t @ kept[:, j:j + 1])[:, 0] / c


def solid_increments_into(c, alpha_m, cv, node_drag, mass, residual, fixed, idx, val, dv_fluid,
                          vel, out, update):
    n = residual.shape[0]
    n_sub = idx.shape[0] // n
    pi, _ = _transfer(idx, val, dv_fluid.shape[0])
    k, k_node, s = _condensed(c, alpha_m, cv, node_drag, mass)
    (k * (pi @ dv_fluid[:, vel])).reshape(n, n_sub, -1).sum(axis=1, out=update)
    np.subtract(update, residual, out=out)
    out /= s + k_node
    out[fixed] = 0.0
    update -= k_node * out


def drag_into(c, weight, volumes, fractions, inside, idx, val, fluid_state, vel, v_solid, cv,
              v_fluid, drag_q, force, node_drag):
    n = v_solid.shape[0]
    n_sub = fractions.size
    pi, _ = _transfer(idx, val, fluid_state.shape[0])
    cv_node = (c * weight) * volumes
    np.multiply(cv_node[:, None], fractions[None], out=cv.reshape(n, n_sub))
    cv[~inside] = 0.0
    v_fluid[...] = pi @ fluid_state[:, vel]
    np.subtract(v_fluid, np.repeat(v_solid, n_sub, axis=0), out=drag_q)
    drag_q *= cv[:, None]
    drag_q.reshape(n, n_sub, -1).sum(axis=1, out=force)
    node_drag[...] = cv.reshape(n, n_sub).sum(axis=1)[:, None]


def body_residual_into(mass, acceleration, internal, force, fixed, out):
    np.multiply(mass, acceleration, out=out)
    out -= internal
    out -= force
    out[fixed] = 0.0


def distribute_add_into(idx, val, values, rows, out):
    _, pi_t = _transfer(idx, val, out.shape[0])
    sums = pi_t @ values
    for j, row in enumerate(rows):
        out[:, row] += sums[:, j % values.shape[1]]


def kinetic_rows_into(sums, state, vel, energy_row, res_f):
    res_f[:, energy_row] += np.einsum("nj,nj->n", sums, state[:, vel])


def kinetic_tangent_into(drag, state, vel, energy_row, out):
    k = drag.shape[1]
    out[...] = 0.0
    out[:, np.arange(k), np.arange(k)] = drag
    out[:, energy_row, vel] += state[:, vel] * drag[:, vel]


def dissipation(drag_q, v_fluid, v_solid):
    n_sub = drag_q.shape[0] // v_solid.shape[0]
    return float(np.sum(drag_q * (v_fluid - np.repeat(v_solid, n_sub, axis=0))))


def bodies_momentum_change(masses, deltas):
    """Σ over bodies of Σ_P m_P Δ_P (d,): the former ``_report_fluid_increment``'s sum (the
    twin of :func:`.penalty_kernels.add_momentum_change_into` over every body from zero)."""
    return sum((m * d).sum(axis=0) for m, d in zip(masses, deltas))


# twins of coupling/penalty_fill.py's kernels


def cover_add_into(idx, val, inside, volumes, fractions, out):
    vol = np.where(inside, (volumes[:, None] * fractions[None, :]).ravel(), 0.0)
    out += np.bincount(idx.ravel(), weights=(vol[:, None] * val).ravel(), minlength=out.size)


def replace_gas_into(rows, gas, target, y, fixed, gamma_dt, lhs, res, delta, source, rate):
    sub = np.ix_(rows, gas)
    delta[sub] = np.where(fixed[sub], delta[sub], (target - y[sub]) / gamma_dt)
    after = res[rows] + np.einsum("akj,aj->ak", lhs[rows], delta[rows])
    source[rows] = after[:, gas]
    rate[:] = after[:, gas].sum(axis=0)


def subtract_source_into(rows, gas, source, res):
    res[np.ix_(rows, gas)] -= source[rows]
