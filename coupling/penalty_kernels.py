"""The penalty coupling's per-pass loops: the drag at the body's points and the condensed solve.

The drag (``PenaltySystem._solid_residual``, ``evaluate``): C V per quadrature point, the fluid
velocity Π v^f there, f_q = C V (Π v^f − v^s), its sum per node and that of C V, the body's
residual, and Πᵀ of what goes to the fluid. The condensed solve per body
(``PenaltySystem.solve_increments``):

With k_q = c C_q V_q per drag quadrature point q of node P (c = α_f γ Δt), k_P = Σ_j k_Pj and
s_P = α_m m_P, the condensation (coupling/penalty.py's module docstring) adds to the fluid

    R_f^mom  += Πᵀ (k/(s + k_P) R_s),      D_f^vel += Πᵀ (k s/(s + k_P)) / c

(fixed solid rows: k/(s + k_P) → 0 and k s/(s + k_P) → k), and after the fluid's solve gives each
body Δv^s = (Σ_j k Π Δv^f − R_s)/(s + k_P) with the drag's linearised change
u = Σ_j k Π Δv^f − k_P Δv^s. The loops do the array version's operations in its order (each
product of Π into a zeroed sum that is then added, point by point as ``PointTransfer`` adds),
so the results are its bits; the array version is the twin (:mod:`.reference`, compared in
tests/coupling/test_penalty_kernels.py).
Nothing is allocated: the sums go in the caller's scratch.
"""

from __future__ import annotations

import numba

from blastfsi.core.summation import pairwise_sum


@numba.njit(cache=True, nogil=True)
def condense_into_fluid(c, alpha_m, cv, node_drag, mass, residual, fixed, idx, val, mom, vel,
                        res_f, drag_f, sum_r, sum_d):
    """Add one body's condensed terms to the fluid's residual ``res_f`` (rows ``mom``) and
    lumped drag ``drag_f`` (columns ``vel``), both (n_ctrl, k).

    ``cv`` (n n_sub,) the drag's C V per quadrature point, ``node_drag`` (n, d) its sum per
    node, ``mass`` (n, d), ``residual`` (n, d) and ``fixed`` (n, d) the body's; ``idx``, ``val``
    (n n_sub, nloc) the transfer's padded basis; ``sum_r`` (n_ctrl, d) and ``sum_d`` (n_ctrl,)
    scratch.
    """
    n, dim = residual.shape
    m, nloc = idx.shape
    n_sub = m // n
    n_ctrl = res_f.shape[0]
    sum_r[:, :] = 0.0
    for q in range(m):
        p = q // n_sub
        k = c * cv[q]
        # j outside a: each sum_r[row, j] still receives its terms in (q, a) order
        for j in range(dim):
            share = 0.0 if fixed[p, j] else k / (alpha_m * mass[p, j] + c * node_drag[p, j])
            x = share * residual[p, j]
            for a in range(nloc):
                sum_r[idx[q, a], j] += val[q, a] * x
    for row in range(n_ctrl):
        for j in range(dim):
            res_f[row, mom[j]] += sum_r[row, j]
    for j in range(dim):
        sum_d[:] = 0.0
        for q in range(m):
            p = q // n_sub
            k = c * cv[q]
            s = alpha_m * mass[p, j]
            kept = k if fixed[p, j] else k * (s / (s + c * node_drag[p, j]))
            for a in range(nloc):
                sum_d[idx[q, a]] += val[q, a] * kept
        for row in range(n_ctrl):
            drag_f[row, vel[j]] += sum_d[row] / c


@numba.njit(cache=True, nogil=True)
def solid_increments_into(c, alpha_m, cv, node_drag, mass, residual, fixed, idx, val, dv_fluid,
                          vel, out, update):
    """One body's Δv^s into ``out`` (n, d) and the drag's linearised change into ``update``
    (n, d), from the fluid's increment ``dv_fluid`` (n_ctrl, k; its columns ``vel``)."""
    n, dim = residual.shape
    m, nloc = idx.shape
    n_sub = m // n
    for p in range(n):
        for j in range(dim):
            u = 0.0
            for sub in range(n_sub):
                q = p * n_sub + sub
                g = 0.0
                for a in range(nloc):
                    g += val[q, a] * dv_fluid[idx[q, a], vel[j]]
                u += (c * cv[q]) * g
            k_node = c * node_drag[p, j]
            dv = (u - residual[p, j]) / (alpha_m * mass[p, j] + k_node)
            if fixed[p, j]:
                dv = 0.0
            out[p, j] = dv
            update[p, j] = u - k_node * dv


@numba.njit(cache=True, nogil=True)
def drag_into(c, weight, volumes, fractions, inside, idx, val, fluid_state, vel, v_solid, cv,
              v_fluid, drag_q, force, node_drag):
    """The drag of one body at its quadrature points q = P n_sub + j: ``cv`` (m,) = C V_P w_j
    with C_P = c ``weight``[P] (0 outside the fluid), ``v_fluid`` (m, d) = Π v^f (columns
    ``vel`` of ``fluid_state``), ``drag_q`` (m, d) = C V (Π v^f − v^s_P), its sum per node
    ``force`` (n, d), and Σ_j C V_P w_j per node in every column of ``node_drag`` (n, d), summed
    as numpy sums a row (the drag's lumped derivative)."""
    n, dim = v_solid.shape
    m, nloc = idx.shape
    n_sub = m // n
    for p in range(n):
        cv_node = (c * weight[p]) * volumes[p]
        for j in range(dim):
            force[p, j] = 0.0
        for sub in range(n_sub):
            q = p * n_sub + sub
            w = cv_node * fractions[sub] if inside[q] else 0.0
            cv[q] = w
            for j in range(dim):
                g = 0.0
                for a in range(nloc):
                    g += val[q, a] * fluid_state[idx[q, a], vel[j]]
                v_fluid[q, j] = g
                f = (g - v_solid[p, j]) * w
                drag_q[q, j] = f
                force[p, j] += f
        total = 0.0 + pairwise_sum(cv, p * n_sub, n_sub)
        for j in range(dim):
            node_drag[p, j] = total


@numba.njit(cache=True, nogil=True)
def body_residual_into(mass, acceleration, internal, force, fixed, out):
    """A body's residual ``out`` = m a − F^int − f (n, d), 0 on its ``fixed`` rows."""
    n, dim = out.shape
    for p in range(n):
        for j in range(dim):
            r = mass[p, j] * acceleration[p, j]
            r -= internal[p, j]
            r -= force[p, j]
            out[p, j] = 0.0 if fixed[p, j] else r


@numba.njit(cache=True, nogil=True)
def distribute_add_into(idx, val, values, rows, sums, out):
    """``out[:, rows[j]] += (Πᵀ values)[:, j % k]`` for values (m, k): Πᵀ into ``sums``
    (n_ctrl, k) from zero, point by point (``PointTransfer.distribute``), then added."""
    m, nloc = idx.shape
    k = values.shape[1]
    sums[:, :] = 0.0
    for q in range(m):
        for a in range(nloc):
            row = idx[q, a]
            w = val[q, a]
            for j in range(k):
                sums[row, j] += w * values[q, j]
    for row in range(out.shape[0]):
        for j in range(rows.shape[0]):
            out[row, rows[j]] += sums[row, j % k]


@numba.njit(cache=True, nogil=True)
def kinetic_rows_into(sums, state, vel, energy_row, res_f):
    """``res_f[:, energy_row] += Σ_j sums[:, j] state[:, vel[j]]``: the momentum the coupling
    adds to each control point's rows (``sums`` (n_ctrl, d)) times the point's velocity, the
    kinetic energy that momentum carries (``energy_exchange = "kinetic_lumped"``)."""
    dim = sums.shape[1]
    for row in range(res_f.shape[0]):
        power = 0.0
        for j in range(dim):
            power += sums[row, j] * state[row, vel[j]]
        res_f[row, energy_row] += power


@numba.njit(cache=True, nogil=True)
def kinetic_tangent_into(drag, state, vel, energy_row, out):
    """The drag's ∂R/∂Y as dense blocks ``out`` (n_ctrl, k, k): the lumped ``drag`` (n_ctrl,
    k) on the diagonal, and in the energy row v_j × drag[:, vel[j]] under each velocity column,
    the derivative of :func:`kinetic_rows_into`'s term at fixed velocity factor, so the
    linearised update leaves the temperature to the fluid as the evaluated one does."""
    n, k = drag.shape
    for row in range(n):
        for a in range(k):
            for b in range(k):
                out[row, a, b] = 0.0
            out[row, a, a] = drag[row, a]
        for j in range(vel.shape[0]):
            out[row, energy_row, vel[j]] += state[row, vel[j]] * drag[row, vel[j]]


@numba.njit(cache=True, nogil=True)
def dissipation(drag_q, v_fluid, v_solid):
    """Σ_q f_q·(Π v^f_q − v^s_P) = Σ_q C V |Π v^f − v^s|² [W/m]: the drag's dissipation at its
    quadrature points q = P n_sub + j (``drag_q``, ``v_fluid`` (m, d), ``v_solid`` (n, d))."""
    m, dim = drag_q.shape
    n_sub = m // v_solid.shape[0]
    total = 0.0
    for q in range(m):
        p = q // n_sub
        for j in range(dim):
            total += drag_q[q, j] * (v_fluid[q, j] - v_solid[p, j])
    return total


@numba.njit(cache=True, nogil=True)
def add_momentum_change_into(mass, delta, sums, total):
    """``total`` (d,) += Σ_P m_P Δ_P of one body (``mass``, ``delta`` (n, d)): the column sums
    from zero row by row into ``sums`` (d,), numpy's ``(mass * delta).sum(axis=0)``, then
    added (the bodies' sum as Python's ``sum`` forms it from 0)."""
    n, dim = delta.shape
    for j in range(dim):
        sums[j] = 0.0
    for p in range(n):
        for j in range(dim):
            sums[j] += mass[p, j] * delta[p, j]
    for j in range(dim):
        total[j] += sums[j]
