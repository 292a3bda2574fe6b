"""Per-step time of the README demo outside the numba kernels (the Python around them).

Runs the demo scene (coarse chamber, PD bar, penalty; no field snapshots) for ``--warm`` steps
to compile, then ``--steps`` steps of the run's loop twice on one thread (from its 10th step
on, so the run's one-time start and finish are not in it; ``--whole-run``: whole runs, as the
tables before session 5): once plainly (CPU and wall time per step) and once under cProfile,
whose own-time entries are split into numba kernels (every dispatcher of a loaded blastfsi
module) and the rest. The profiler adds its own cost per Python call, so "outside the
kernels" is an upper bound of the plain run's; the plain CPU per step less the kernels'
profiled time is the other estimate. Prints one markdown row; ``--label`` names it (run it
on two trees to compare them).

    python benchmarks/step_overhead.py [--steps 300] [--label this tree] [--whole-run] [--top N]
        [--library-flush]
    python benchmarks/step_overhead.py --pieces [--repeat 200] [--latest]
        # the pieces issue 17 replaced: old array form against the new loops, in one process
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import cProfile
import gc
import pstats
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba.core.registry import CPUDispatcher

import blastfsi.core.outputs as outputs
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation

SCENE = Path(__file__).resolve().parents[1] / "examples" / "chamber_detonation.toml"
#: issue 17's acceptance: the demo's step outside the numba kernels [ms of CPU]
GOAL_MS = 1.0


def kernel_codes() -> set[tuple[str, int, str]]:
    """(file, first line, name) of every numba dispatcher of blastfsi: those at module level
    and those compiled on first use inside a function (core/linalg.py, core/step_kernels.py,
    the integrator's rate rule), found among the live objects."""
    codes = set()
    for obj in gc.get_objects():
        if isinstance(obj, CPUDispatcher):
            code = obj.py_func.__code__
            if obj.py_func.__module__.startswith("blastfsi"):
                codes.add((code.co_filename, code.co_firstlineno, code.co_name))
    return codes


def simulation(tmp: str, tag: str, steps: int) -> Simulation:
    scene = Scene.from_toml(SCENE, ["output.fields_at=[]", f"time.max_steps={steps}"])
    return Simulation(scene, run_dir=f"{tmp}/{tag}")


def _best_cpu(call, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        c0 = time.process_time()
        call()
        best = min(best, time.process_time() - c0)
    return best


class _Product:
    """``A @ x`` as a call (a transfer's product in place of a matrix)."""

    def __init__(self, apply):
        self.apply = apply

    def __matmul__(self, x):
        return self.apply(x)


def pieces(tmp: str, repeat: int, latest_only: bool = False) -> None:
    """The pieces of the step this issue replaced, old array form against the new loops, on the
    demo's own arrays after 50 steps, in turn in one process (CPU, best of ``repeat``): the
    ratio and the saving per step survive a loaded machine that the totals above do not."""
    from blastfsi.coupling import penalty_kernels as PK
    from blastfsi.coupling import reference as PR

    sim = simulation(tmp, "pieces", 50)
    sim.run()
    sy, fluid = sim.system, sim.system.background
    tr, solid, levels = sy.transfers[0], sy.stepped[0], sy.levels
    # the twins' Π products as the step had them before (PointTransfer's numba products, not
    # the twins' scipy matrices): the "before" column is the old code's cost
    PR._transfer = lambda idx, val, n: (_Product(tr.interpolate), _Product(tr.distribute))
    c, am, dt = levels.alpha_f * levels.gamma * sim.dt, levels.alpha_m, sim.dt
    mom, vel = sy._mom_vel
    res_f, drag_f = fluid.block.residual.copy(), sy._fluid_drag.copy()
    dv = np.zeros(fluid.block.shape)
    out, upd = np.empty(solid.block.shape), np.empty(solid.block.shape)
    args = (c, am, sy._cv[0], sy._solid_drag[0], sy._solid_mass[0], solid.block.residual,
            solid.block.fixed, tr.idx, tr.val)
    drag = (sy._penalty_scale(0, dt), sy._penalty_weight(0), solid.volumes, sy._fractions,
            tr.inside, tr.idx, tr.val, fluid.block.qa[0], vel, solid.block.qa[1],
            np.empty_like(sy._cv[0]), np.empty_like(sy._fluid_velocity[0]),
            np.empty_like(sy._drag_q[0]), np.empty(solid.block.shape),
            np.empty(solid.block.shape))
    sums = sy._condense_sums
    sides = fluid._sides

    def bincount_reaction():  # the array form add_reaction had
        taken = np.take(fluid.block.residual.ravel(), sides._flat)
        sides.reaction.ravel()[...] += np.bincount(sides._key, weights=taken,
                                                   minlength=sides.reaction.size)

    cases = [
        ("condensed solve, per pass", 3,
         lambda: (PR.condense_into_fluid(*args, mom, vel, res_f, drag_f),
                  PR.solid_increments_into(*args, dv, vel, out, upd)),
         lambda: (PK.condense_into_fluid(*args, mom, vel, res_f, drag_f, *sums),
                  PK.solid_increments_into(*args, dv, vel, out, upd))),
        ("drag at the points and its distribution, per pass", 3,
         lambda: (PR.drag_into(*drag), PR.distribute_add_into(tr.idx, tr.val, drag[-3], mom,
                                                              res_f),
                  PR.distribute_add_into(tr.idx, tr.val, drag[-5][:, None], vel, drag_f)),
         lambda: (PK.drag_into(*drag), PK.distribute_add_into(tr.idx, tr.val, drag[-3], mom,
                                                              sums[0], res_f),
                  PK.distribute_add_into(tr.idx, tr.val, drag[-5][:, None], vel, sums[0],
                                         drag_f))),
        ("side reactions, per constraint (9 a step)", 9, bincount_reaction,
         lambda: sides.add_reaction(fluid.block.residual)),
    ]
    cases += _session5_cases(sim) + _session6_cases(sim)
    if latest_only:
        cases = []
    cases += _session8_cases(sim, tmp)
    if latest_only:
        cases = []
    cases += _session11_cases(sim)
    print("| piece | before [µs] | after [µs] | before / after | saved per step [µs] |")
    print("|---|---|---|---|---|")
    for label, per_step, old, new in cases:
        old(), new()                                      # compile
        t_old = t_new = float("inf")
        for _ in range(repeat):
            t_old, t_new = min(t_old, _best_cpu(old, 1)), min(t_new, _best_cpu(new, 1))
        saved = 3 * t_old - t_new if per_step is None else per_step * (t_old - t_new)
        print(f"| {label} | {1e6 * t_old:.1f} | {1e6 * t_new:.1f} | {t_old / t_new:.2f} | "
              f"{1e6 * saved:.0f} |", flush=True)
    print(f"load average {os.getloadavg()[0]:.1f}", file=sys.stderr)


#: steps of the measured run before its window opens (its start: outputs opened, step 0 written)
_SKIP = 10


def _in_the_loop(sim: Simulation, steps: int, prof: cProfile.Profile | None = None):
    """CPU and wall time [s] of ``steps`` steps of the run's loop (step, outputs due, series
    rows), from step ``_SKIP`` on: the run's one-time start and finish (outputs opened, final
    checkpoint, CSV export) are left out; ``prof`` profiles that window only."""
    marks = {}

    def mark(s: Simulation) -> None:
        if s.step_index in (_SKIP, _SKIP + steps):
            if prof is not None:
                (prof.enable if s.step_index == _SKIP else prof.disable)()
            marks[s.step_index] = (time.process_time(), time.perf_counter())

    sim.on_step = mark
    sim.run()
    (c0, w0), (c1, w1) = marks[_SKIP], marks[_SKIP + steps]
    return c1 - c0, w1 - w0


def _session5_cases(sim: Simulation) -> list:
    """Session 5's pieces: (label, calls per step, the former numpy form, the new call)."""
    from blastfsi.core.blocks import Tangent
    from blastfsi.core.linalg import lhs_coefficients, solve_blocks_into, solve_lumped_into
    from blastfsi.core.step_kernels import alpha_levels_into, update_into
    from blastfsi.plugins.iga_fluid import kernels as K
    from blastfsi.plugins.iga_fluid.budget import column_sums_into

    sy, fluid, levels, dt = sim.system, sim.system.background, sim.system.levels, sim.dt
    gas, sides, y = fluid.gas, fluid._sides, fluid.block.q[0]

    def old_integrals():  # interpolation, gas table, five numpy sums at every call
        K.interpolate_qp_into(y, fluid.elem_ctrl, fluid.elem_tab, fluid.tab_N, fluid._yq)
        gas.thermo_into(fluid._yq[:, 0], fluid._yq[:, 3], fluid._thermo_q)
        th, u1, u2 = fluid._thermo_q, fluid._yq[:, 1], fluid._yq[:, 2]
        wr = fluid.qp_weights * th[:, K.RHO]
        etot = th[:, K.E_INT] + 0.5 * (u1 * u1 + u2 * u2)
        return {"mass": float(wr.sum()), "momentum_x": float((wr * u1).sum()),
                "momentum_y": float((wr * u2).sum()), "energy": float((wr * etot).sum()),
                "momentum_magnitude": float((wr * np.hypot(u1, u2)).sum())}

    def new_integrals():  # accept_step's added loop on its own interpolation, then the read
        fluid._remember_totals(y, fluid._yk, fluid._thermo_k)
        return fluid.integrals()

    b = sides._bounds
    per_side = [(sides._idx[b[s]:b[s + 1]].copy(), sides._val[b[s]:b[s + 1]].copy(),
                 sides._normals[b[s]:b[s + 1]].copy(), sides._weights[b[s]:b[s + 1]].copy(),
                 np.empty((b[s + 1] - b[s], 4)), np.empty((b[s + 1] - b[s], K.N_THERMO)))
                for s in range(len(b) - 1)]

    def old_fluxes():  # each side on its own: interpolation, gas table, products, dots
        for s, (idx, val, nrm, w, ys, th) in enumerate(per_side):
            K.interpolate_points_into(sides._y_flux, idx, val, ys)
            gas.thermo_into(ys[:, 0], ys[:, 3], th)
            rho = th[:, K.RHO]
            wu = w * (ys[:, 1] * nrm[:, 0] + ys[:, 2] * nrm[:, 1])
            e_tot = th[:, K.E_INT] + 0.5 * (ys[:, 1] ** 2 + ys[:, 2] ** 2)
            sides._flux[s] = (wu @ rho, wu @ (rho * ys[:, 1]) + w @ (ys[:, 0] * nrm[:, 0]),
                              wu @ (rho * ys[:, 2]) + w @ (ys[:, 0] * nrm[:, 1]),
                              wu @ (rho * e_tot + ys[:, 0]))

    def new_fluxes():
        sides._flux_due = True
        return sides.flux

    block = fluid.block
    tangent = Tangent(by_order=[sy._fluid_drag, fluid._mass])
    lhs, rhs, delta, work = np.empty(block.shape + (4,)), np.empty(block.shape), \
        np.empty(block.shape), {}
    diag = np.arange(4)

    def old_solve():  # the dense LHS by fancy indexing and temporaries, then the solve
        c0, c1 = lhs_coefficients(block.order, dt, levels)
        lhs[...] = 0.0
        lhs[:, diag, diag] += c0 * sy._fluid_drag
        lhs[...] += c1 * fluid._mass
        np.negative(block.residual, out=rhs)
        solve_blocks_into(lhs, rhs, block.fixed, delta)

    res, col = block.residual, np.empty(4)
    blocks = [(b.q, [a.copy() for a in b.q], [np.empty_like(a) for a in b.q],
               np.full(b.shape, 1e-9)) for b in sy.blocks]   # updates on copies: q is only read

    def old_levels_update():  # per pass: the α-levels, the update, the finiteness checks
        for q, old, qa, d in blocks:
            k = len(q) - 1
            for i in range(k + 1):
                np.subtract(q[i], old[i], out=qa[i])
                qa[i] *= levels.alpha_m if i == k else levels.alpha_f
                qa[i] += old[i]
            old[k] += d
            old[k - 1] += (levels.gamma * dt) * d
            if k == 2:
                old[0] += (levels.beta * dt * dt) * d
        return all(np.isfinite(d).all() for *_, d in blocks)

    def new_levels_update():
        for q, old, qa, d in blocks:
            alpha_levels_into(q, old, qa, levels.alpha_f, levels.alpha_m)
            update_into(old, d, dt, levels.gamma, levels.beta)

    return [
        ("budget totals ∫U (integrals), per step", 1, old_integrals, new_integrals),
        ("side integrals ∮F·n, 4 sides, per step", 1, old_fluxes, new_fluxes),
        ("fluid's lumped LHS and solve, per pass", 3, old_solve,
         lambda: solve_lumped_into(block, tangent, dt, levels, delta, work)),
        ("residual's column sums (defect), per pass", 3, lambda: res.sum(axis=0),
         lambda: column_sums_into(res, col)),
        ("α-levels and update of fluid and bar, per pass", 3, old_levels_update,
         new_levels_update),
    ]


def _session6_cases(sim: Simulation) -> list:
    """Session 6's pieces: (label, calls per step, the former numpy form, the new call)."""
    from blastfsi.core import debug
    from blastfsi.core.step_kernels import predict, predict_into
    from blastfsi.coupling.penalty_kernels import body_residual_into, drag_into
    from blastfsi.plugins.pd_solid import kernels as PDK

    sy, fluid, levels, dt = sim.system, sim.system.background, sim.system.levels, sim.dt
    tr, solid = sy.transfers[0], sy.stepped[0]
    block, n = solid.block, solid.block.shape[0]
    internal, force, res = sy._internal[0], np.empty(block.shape), np.empty(block.shape)
    node_drag = np.empty(block.shape)
    scale, weight = sy._penalty_scale(0, dt), sy._penalty_weight(0)

    def drag(c, w):  # the drag loop both forms call (the old one is its C_P V_P argument less)
        drag_into(c, w, solid.volumes, sy._fractions, tr.inside, tr.idx, tr.val,
                  fluid.block.qa[0], sy._mom_vel[1], block.qa[1], sy._cv[0],
                  sy._fluid_velocity[0], sy._drag_q[0], force, node_drag)

    def old_body():  # C_P by np.ones, C_P V_P, then the residual and node sums by numpy
        cv_p = scale * np.ones(n) * solid.volumes
        drag(scale, weight)
        np.multiply(sy._solid_mass[0], block.qa[2], out=res)
        np.subtract(res, internal, out=res)
        np.subtract(res, force, out=res)
        res[block.fixed] = 0.0
        node_drag[...] = sy._cv[0].reshape(n, -1).sum(axis=1)[:, None]
        return cv_p

    def new_body():
        drag(sy._penalty_scale(0, dt), sy._penalty_weight(0))
        body_residual_into(sy._solid_mass[0], block.qa[2], internal, force, block.fixed, res)

    forces = solid.forces
    hist = [forces._hist_old, forces._hist_new]
    cauchy = [forces._cauchy_old, forces._cauchy]

    def old_commit():  # the committed history and stress copied from the trial buffers
        for key, new in hist[1].items():
            np.copyto(hist[0][key], new)
        np.copyto(cauchy[0], cauchy[1])

    def new_commit():  # swapped (twice here, so that the body keeps its buffers)
        for _ in range(2):
            forces._hist_old, forces._hist_new = forces._hist_new, forces._hist_old
            forces._cauchy_old, forces._cauchy = forces._cauchy, forces._cauchy_old

    blocks = [([a.copy() for a in b.q], [a.copy() for a in b.q]) for b in sy.blocks]

    def old_predict():
        for q, old in blocks:
            predict(q, old, dt, levels.gamma, levels.beta)

    def new_predict():
        for q, old in blocks:
            predict_into(q, old, dt, levels.gamma, levels.beta)

    x, vol, dinc = np.empty((n, 2)), np.empty(n), np.empty((n, 2))
    local, d_n, jac = solid.local_positions, solid._d_n, forces.jac

    def old_configuration():  # np.add, np.multiply, np.subtract, *=
        np.add(local, block.qa[0], out=x)
        np.multiply(jac, solid.volumes, out=vol)
        np.subtract(block.qa[0], d_n, out=dinc)
        np.multiply(dinc, 1.0 / solid.alpha_f, out=dinc)

    def new_configuration():
        PDK.current_configuration_into(local, block.qa[0], jac, solid.volumes, x, vol)
        PDK.increment_into(block.qa[0], d_n, 1.0 / solid.alpha_f, dinc)

    material = solid.material
    return [
        ("body's C_P V_P, residual and node drag sums (the drag loop in both), per pass", 3,
         old_body, new_body),
        ("commit of the PD history and stress, per step", 1, old_commit, new_commit),
        ("debug switch read by the materials and the PD body (11 a step)", 11, debug.enabled,
         lambda: material._debug),
        ("predictor of fluid and bar, per step", 1, old_predict, new_predict),
        ("PD current configuration and increment, per pass", 3, old_configuration,
         new_configuration),
    ]


def _flush_by_name(writer) -> None:
    """SeriesWriter.flush as it was before session 8: every column's dataset looked up by name,
    its shape asked, its new rows written by ``dataset[a:b] = ...``."""
    rows = writer.table.rows
    for name in writer.table.columns:
        dataset = writer._file[name]
        start = dataset.shape[0]
        if start < rows:
            dataset.resize((rows,))
            dataset[start:rows] = writer.table.column(name, start)
    writer._written = rows
    writer._file.flush()


def _session8_cases(sim: Simulation, tmp: str) -> list:
    """Session 8's pieces: (label, calls per step, the former form, the new call)."""
    from blastfsi.core.series import SeriesTable

    fluid = sim.system.background
    sides, free = fluid._sides, fluid._free
    res = fluid.block.residual.copy()

    def old_constrain():
        sides.add_reaction(res)
        res[...] *= free

    writers = []
    for tag in ("old", "new"):
        table = SeriesTable.from_columns({k: v.copy() for k, v in sim.series.items()})
        writers.append(outputs.SeriesWriter(Path(tmp) / f"series_{tag}.h5", table, {}))
    row = {name: writers[0].table.last(name) for name in writers[0].table.columns}

    def flush(writer, by_name):
        writer.table.append(row)
        (_flush_by_name if by_name else outputs.SeriesWriter.flush)(writer)

    n_columns = len(row)
    return [
        ("fluid constrain (side reactions and fixed rows zeroed), per call (9 a step)", 9,
         old_constrain, lambda: sides.constrain(res, free)),
        (f"series.h5 flush, {n_columns} columns, per flush (one a wall second: ≈ 1 in 50 "
         "steps of a quiet demo)", 1 / 50, lambda: flush(writers[0], True),
         lambda: flush(writers[1], False)),
    ]


def _session11_cases(sim: Simulation) -> list:
    """Session 11's pieces: (label, calls per step, the former numpy form, the new call)."""
    from blastfsi.core.blocks import _first_nonfinite_kernel, first_nonfinite_row
    from blastfsi.core.body_sums import force_sums_into, mass_sums_into
    from blastfsi.coupling import penalty_kernels as PK
    from blastfsi.coupling import reference as PR
    from blastfsi.coupling.transfer import _newly_outside
    from blastfsi.plugins.iga_fluid import limiter_restore as LR
    from blastfsi.plugins.iga_fluid import limiter_sources as LF
    from blastfsi.plugins.iga_fluid import limiter_states as LS
    from blastfsi.plugins.iga_fluid import source_split as SS
    from blastfsi.plugins.iga_fluid.budget import (
        _begin_into,
        _completed_reactions_into,
        _finish_into,
        column_sums_into,
        completed_reactions,
    )

    sy, fluid, levels, dt = sim.system, sim.system.background, sim.system.levels, sim.dt
    lim, gas, block = fluid._lim, fluid.gas, fluid.block
    y, fixed, sourced = block.q[0], block.fixed, lim["sourced"].copy()
    rows = lim["source_rows"].copy()
    coupling_y, r_fluid = lim["coupling_y"].copy(), lim["r_fluid"].copy()
    u_own, u_high, exempt = lim["u_own"].copy(), lim["u_high"].copy(), lim["exempt"].copy()
    a, b, buffer, diff, part = (w.copy() for w in lim["split_work"])
    lhs, delta = sy._work["lhs"], sim.integrator._delta[block.name]
    scale = levels.gamma * dt

    def old_own():  # IGAFluid._exempt_sources before: gathers, masks and temporaries
        np.copyto(exempt, sourced)
        at = np.nonzero(sourced)[0]
        own = np.empty((at.size, 4))
        LS.conservative_into(y[at] - coupling_y[at], gas.R, gas.cv, own)
        u_own[at] = own
        points = LF.inadmissible(u_own) & LF.inadmissible(u_high) & sourced
        return points.any()

    def new_own():
        np.copyto(exempt, sourced)
        return SS.own_part_into(y, coupling_y, rows, gas.R, gas.cv, diff, part, u_own, u_high,
                                exempt)

    def old_split():  # split_source_increment before: the solve on fancy-indexed copies
        at = np.nonzero(sourced)[0]
        own = np.linalg.solve(lhs[at], -r_fluid[at][..., None])[..., 0]
        own[fixed[at]] = 0.0
        coupling_y[at] += scale * (delta[at] - own)

    def new_split():
        SS.gather_system_into(lhs, r_fluid, rows, a, b)
        own = np.linalg.solve(a[:rows.size], b[:rows.size])
        SS.add_coupling_part_into(own, delta, fixed, rows, scale, coupling_y)

    marked = np.empty_like(sourced)

    def old_mark():
        np.copyto(marked, sourced)
        return bool(sourced.any())

    def new_mark():  # now also the rows, which the two pieces above no longer look up
        np.copyto(marked, sourced)
        return buffer[:LR.rows_of_into(sourced, buffer)].size > 0

    masses = sy._solid_mass
    deltas = [sim.integrator._delta[s.block.name] for s in sy.stepped]
    bodies, sums = np.zeros(2), np.zeros(2)

    def new_bodies():
        bodies[:] = 0.0
        for m, d in zip(masses, deltas):
            PK.add_momentum_change_into(m, d, sums, bodies)
        return scale * bodies

    sides = fluid._sides
    completed = np.empty(16)
    reaction = sides.reaction.reshape(-1)
    args = (y, sides._y_eval, fluid._mass, sides._node, sides._col, sides._key,
            levels.gamma * dt, levels.alpha_m)
    tr = sy.transfers[0]
    inside, reported = tr.inside, tr._reported
    below = lim["below"].copy()
    solid = sy.solids[0]
    force, velocity, masses_p = sy.fsi_force[0], solid.block.q[1], solid.masses
    scratch, total = np.empty(velocity.size), np.empty(2)

    def old_sums():  # accept_step's force total and power, budget_totals' mass and energy
        return (force.sum(axis=0), float(np.sum(force * velocity)), masses_p.sum(),
                0.5 * np.sum(masses_p[:, None] * velocity * velocity))

    def new_sums():
        return (force_sums_into(force, velocity, scratch, total),
                mass_sums_into(masses_p, velocity, scratch))

    res, inertia = block.residual, fluid._inertia_sum

    def old_begin_finish():
        np.copyto(sides._y_eval, block.q[0])
        np.copyto(sides._y_flux, block.qa[0])
        sides.reaction[...] = 0.0
        sides.farfield[...] = 0.0
        column_sums_into(res, sides._residual_sum)
        np.copyto(sides._inertia, inertia)

    def new_begin_finish():
        _begin_into(block.q[0], block.qa[0], sides._y_eval, sides._y_flux, sides.reaction,
                    sides.farfield)
        _finish_into(res, inertia, sides._residual_sum, sides._inertia)

    kappa = fluid.config.stabilization.limiter_bound
    return [
        ("source points' own part (the limiter's exempt points), per limiting (3 a step)", 3,
         old_own, new_own),
        ("coupling's part of the update at the source points (its 4 × 4 solves), per pass", 3,
         old_split, new_split),
        ("source points marked (now with their rows), per pass", 3, old_mark, new_mark),
        ("bodies' momentum change Σ m Δv, per pass", 3,
         lambda: scale * PR.bodies_momentum_change(masses, deltas), new_bodies),
        ("side reactions completed by α_m M̃ Δ (rates), per step", 1,
         lambda: completed_reactions(*args, reaction),
         lambda: _completed_reactions_into(*args, reaction, sides._sums, completed)),
        ("transfer's test for newly outside points, per pass", 3,
         lambda: bool((~inside & ~reported).any()), lambda: _newly_outside(inside, reported)),
        ("source points' floor test at the accepted step, per step", 1,
         lambda: LF.below_floor(u_high, lim["u_n"], kappa, sourced, below),
         lambda: SS.below_floor_into(u_high, lim["u_n"], kappa, sourced, below)),
        ("body's finiteness check (displacement, velocity), per step", 1,
         lambda: [first_nonfinite_row(a) for a in solid.block.q[:2]],
         lambda: [_first_nonfinite_kernel()(a) for a in solid.block.q[:2]]),
        ("body's force total and power, mass and kinetic energy, per step", 1, old_sums,
         new_sums),
        ("side budget's begin and finish, per pass", 3, old_begin_finish, new_begin_finish),
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--warm", type=int, default=50)
    ap.add_argument("--label", default="this tree")
    ap.add_argument("--whole-run", action="store_true",
                    help="time whole runs of --steps steps, their start and finish included "
                         "(the tables before session 5)")
    ap.add_argument("--pieces", action="store_true",
                    help="only the replaced pieces, old against new in one process")
    ap.add_argument("--repeat", type=int, default=200, help="rounds of --pieces")
    ap.add_argument("--latest", action="store_true",
                    help="with --pieces: only the latest session's pieces")
    ap.add_argument("--top", type=int, default=0,
                    help="also list the N largest own times outside the kernels [µs a step]")
    ap.add_argument("--library-flush", action="store_true",
                    help="flush series.h5 as the library does (once a wall second)")
    args = ap.parse_args()
    if not args.library_flush:
        # series.h5 is flushed once a wall second has passed (core/outputs.py): on a loaded
        # machine that is every row, on a quiet one every few dozen steps. Flushed at the end
        # only by default, so that the load does not decide how much output time a step carries
        outputs.SERIES_FLUSH_SECONDS = float("inf")
    if args.pieces:
        with tempfile.TemporaryDirectory() as tmp:
            pieces(tmp, args.repeat, args.latest)
        return
    with tempfile.TemporaryDirectory() as tmp:
        simulation(tmp, "warm", args.warm).run()
        if args.whole_run:
            sim = simulation(tmp, "plain", args.steps)
            cpu, wall = time.process_time(), time.perf_counter()
            sim.run()
            cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
            sim = simulation(tmp, "profiled", args.steps)
            prof = cProfile.Profile(time.process_time)  # CPU time: the load does not count
            prof.enable()
            sim.run()
            prof.disable()
        else:
            cpu, wall = _in_the_loop(simulation(tmp, "plain", _SKIP + args.steps), args.steps)
            prof = cProfile.Profile(time.process_time)  # CPU time: the load does not count
            _in_the_loop(simulation(tmp, "profiled", _SKIP + args.steps), args.steps, prof)
    stats = pstats.Stats(prof).stats
    kernels = kernel_codes()
    in_kernels = sum(v[2] for k, v in stats.items() if k in kernels)
    total = sum(v[2] for v in stats.values())
    n = args.steps
    ms = 1e3 / n
    print(f"load average {os.getloadavg()[0]:.1f}; CPU/wall of the plain run "
          f"{cpu / wall:.2f}", file=sys.stderr)
    print("| tree | CPU per step [ms] | wall per step [ms] | kernels (profiled) [ms] | "
          "outside, profiled [ms] | outside, plain CPU − kernels [ms] |")
    print("|---|---|---|---|---|---|")
    print(f"| {args.label} | {cpu * ms:.2f} | {wall * ms:.2f} | {in_kernels * ms:.2f} | "
          f"{(total - in_kernels) * ms:.2f} | {(cpu - in_kernels) * ms:.2f} |")
    outside = (cpu - in_kernels) * ms
    print(f"\nissue 17's goal, outside the kernels <= {GOAL_MS:g} ms a step (plain CPU - "
          f"kernels): {'met' if outside <= GOAL_MS else 'not met'} ({outside:.2f} ms)")
    if args.top:
        print("\n| own time [µs/step] | calls/step | function |\n|---|---|---|")
        outside = sorted(((v[2], v[1], k) for k, v in stats.items() if k not in kernels),
                         reverse=True)
        for own, calls, (file, line, name) in outside[:args.top]:
            where = f"{Path(file).parent.name}/{Path(file).name}:{line}" if line else file
            print(f"| {own * 1e6 / n:.0f} | {calls / n:.1f} | {where}({name}) |")


if __name__ == "__main__":
    main()
