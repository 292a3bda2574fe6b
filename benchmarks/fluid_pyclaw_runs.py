"""PyClaw (classic Clawpack) runs of the fluid verification problems, for the benchmark.

Classic (Lax–Wendroff–LeVeque wave propagation, second order with the MC limiter), with either
Roe's solver with entropy fix (``euler_with_efix_1D`` / ``euler_4wave_2D``) or HLLE.
Every function returns a dict of plain numbers: resolution, L¹ density error against the exact
or reference solution, wall time of ``Controller.run()`` only (no output written), number of
steps and cell updates per second.

Needs the ``bench`` extra (``pip install clawpack``; building it needs a Fortran compiler).
"""

from __future__ import annotations

import time

import numpy as np

from blastfsi.plugins.iga_fluid.exact import GasState, RiemannSolution, toro_cylindrical_explosion

GAMMA = 1.4
SOD_LEFT, SOD_RIGHT = GasState(1.0, 0.0, 1.0), GasState(0.125, 0.0, 0.1)  # Toro test 1 (Sod)
SOD_X0, SOD_T = 0.5, 0.2  # jump position on [0, 1] and final time (Sod 1978)


def _pyclaw():
    from clawpack import pyclaw, riemann  # noqa: F401  (optional dependency)

    return pyclaw, riemann


def _controller(pyclaw, solver, state, domain, t_end):
    claw = pyclaw.Controller()
    claw.tfinal = t_end
    claw.solution = pyclaw.Solution(state, domain)
    claw.solver = solver
    claw.num_output_times = 1
    claw.output_format = None
    claw.keep_copy = False
    claw.verbosity = 0
    return claw


def _set_state(state, rho, mom, p, extra_mom=None):
    state.q[0, ...] = rho
    state.q[1, ...] = mom[0]
    if extra_mom is not None:
        state.q[2, ...] = mom[1]
        ke = 0.5 * (mom[0] ** 2 + mom[1] ** 2) / rho
        state.q[3, ...] = p / (GAMMA - 1.0) + ke
    else:
        state.q[2, ...] = p / (GAMMA - 1.0) + 0.5 * mom[0] ** 2 / rho


def sod(n: int, riemann_solver: str = "roe") -> dict:
    """Sod on [0, 1] with n cells to t = 0.2; L¹ error of density cell averages."""
    pyclaw, riemann = _pyclaw()
    rs = riemann.euler_with_efix_1D if riemann_solver == "roe" else riemann.euler_hlle_1D
    solver = pyclaw.ClawSolver1D(rs)
    solver.kernel_language = "Fortran"
    solver.limiters = pyclaw.limiters.tvd.MC
    solver.bc_lower[0] = solver.bc_upper[0] = pyclaw.BC.extrap
    solver.cfl_desired, solver.cfl_max = 0.9, 1.0
    x = pyclaw.Dimension(0.0, 1.0, n, name="x")
    domain = pyclaw.Domain([x])
    state = pyclaw.State(domain, 3)
    state.problem_data["gamma"] = GAMMA
    state.problem_data["gamma1"] = GAMMA - 1.0
    state.problem_data["efix"] = True
    edges = np.linspace(0.0, 1.0, n + 1)
    # exact cell averages of the initial step (the jump sits on a face for even n)
    frac = np.clip((SOD_X0 - edges[:-1]) / (edges[1:] - edges[:-1]), 0.0, 1.0)
    rho = frac * SOD_LEFT.rho + (1 - frac) * SOD_RIGHT.rho
    p = frac * SOD_LEFT.p + (1 - frac) * SOD_RIGHT.p
    _set_state(state, rho, [np.zeros(n)], p)
    claw = _controller(pyclaw, solver, state, domain, SOD_T)
    t0 = time.perf_counter()
    c0 = time.process_time()
    claw.run()
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    steps = int(solver.status["numsteps"])
    return {"code": f"PyClaw classic {riemann_solver.upper()}+MC", "problem": "sod", "n": n,
            "dofs": n, "l1_rho": sod_cell_error(claw.solution.state.q[0, :]), "wall_s": wall,
            "cpu_s": cpu, "steps": steps, "updates_per_s": n * steps / wall}


def sod_cell_error(rho_cells: np.ndarray) -> float:
    """L¹ error of n density cell averages on [0, 1] against the exact cell averages at t."""
    edges = np.linspace(0.0, 1.0, rho_cells.size + 1)
    ref, _, _ = RiemannSolution.solve(SOD_LEFT, SOD_RIGHT, GAMMA).cell_averages(edges, SOD_T,
                                                                                 SOD_X0)
    return float(np.mean(np.abs(rho_cells - ref)))


def explosion_cell_errors(xc, yc, rho_num, reference_cells: int = 4000) -> tuple[float, float]:
    """(L¹ density error against the radial reference at the cell centres, symmetry error
    between the x-axis and the diagonal) of an n × n quarter grid, arrays indexed [i, j]."""
    n = rho_num.shape[0]
    ref = toro_cylindrical_explosion(reference_cells)
    pts = np.stack([xc.ravel(), yc.ravel()], axis=1)
    rho_ref = ref.at(pts)["rho"].reshape(rho_num.shape)
    # symmetry: density along the x-axis (first row of cells) against the diagonal cells,
    # both interpolated to the same radii r = (i + ½)h·√2 along the diagonal
    diag = np.array([rho_num[i, i] for i in range(n)])
    r_diag = np.hypot(xc[np.arange(n), np.arange(n)], yc[np.arange(n), np.arange(n)])
    axis_at = np.interp(r_diag, xc[:, 0], rho_num[:, 0])
    keep = r_diag <= xc[-1, 0]
    return (float(np.mean(np.abs(rho_num - rho_ref))),
            float(np.mean(np.abs(diag[keep] - axis_at[keep]))))


def explosion(n: int, riemann_solver: str = "roe", reference_cells: int = 4000) -> dict:
    """Toro's cylindrical explosion on the quarter [0, 1]² (walls at x = 0 and y = 0) with
    n × n cells to t = 0.25. L¹ density error against the radial reference (area average over
    the quarter) and the symmetry error between the x-axis and the diagonal."""
    pyclaw, riemann = _pyclaw()
    if riemann_solver == "roe":
        solver = pyclaw.ClawSolver2D(riemann.euler_4wave_2D)
        solver.transverse_waves = 2
    else:
        solver = pyclaw.ClawSolver2D(riemann.euler_hlle_2D)
        solver.transverse_waves = 0
    solver.kernel_language = "Fortran"
    solver.limiters = pyclaw.limiters.tvd.MC
    solver.dimensional_split = False
    solver.cfl_desired, solver.cfl_max = 0.45, 0.5
    solver.bc_lower[0] = solver.bc_lower[1] = pyclaw.BC.wall
    solver.bc_upper[0] = solver.bc_upper[1] = pyclaw.BC.extrap
    x = pyclaw.Dimension(0.0, 1.0, n, name="x")
    y = pyclaw.Dimension(0.0, 1.0, n, name="y")
    domain = pyclaw.Domain([x, y])
    state = pyclaw.State(domain, 4)
    state.problem_data["gamma"] = GAMMA
    state.problem_data["gamma1"] = GAMMA - 1.0
    state.problem_data["efix"] = True
    xc, yc = state.grid.p_centers
    # initial cell averages by 8×8 sub-sampling of the disc r < 0.4
    h = 1.0 / n
    sub = (np.arange(8) + 0.5) / 8 - 0.5
    inside = np.zeros_like(xc)
    for a in sub:
        for b in sub:
            inside += (np.hypot(xc + a * h, yc + b * h) < 0.4)
    inside /= 64.0
    rho = inside * 1.0 + (1 - inside) * 0.125
    p = inside * 1.0 + (1 - inside) * 0.1
    _set_state(state, rho, [np.zeros_like(rho), np.zeros_like(rho)], p, extra_mom=True)
    claw = _controller(pyclaw, solver, state, domain, 0.25)
    t0 = time.perf_counter()
    c0 = time.process_time()
    claw.run()
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    l1, sym = explosion_cell_errors(xc, yc, claw.solution.state.q[0, ...], reference_cells)
    steps = int(solver.status["numsteps"])
    return {"code": f"PyClaw classic {riemann_solver.upper()}+MC", "problem": "explosion",
            "n": n, "dofs": n * n, "l1_rho": l1, "symmetry_l1": sym, "wall_s": wall,
            "cpu_s": cpu, "steps": steps, "updates_per_s": n * n * steps / wall}
