"""Where one explicit step of the finite-volume fluid spends its time, kernel by kernel.

Each kernel of a MUSCL–Hancock step (``plugins/fv_fluid/kernels.py``) is timed alone on the
state of a run part-way (Sod on the 1-D strip at t = 0.1, Toro's explosion at t = 0.1), as the
least mean time of several rounds of repeated calls; then the whole step as the benchmark
against PyClaw measures it (``benchmarks/fluid_vs_pyclaw.py``: the time loop of a full run,
the integrator's step, the budget, the stable step and the checks, per step), and PyClaw's
step at the same cells in the same process. Per cell: nanoseconds per cell and step.

With ``--baseline REV`` the step's one call (``explicit_target_into``) is also timed against
the kernels module of git revision REV (loaded from ``git show``, its own work arrays), on the
same states, alternated round by round: a same-process ratio, which the load shifts less than
two separate runs.

Run: ``NUMBA_NUM_THREADS=1 python benchmarks/fv_step_profile.py [--baseline REV]`` (a few
minutes); writes ``docs/benchmarks/fluid_vs_pyclaw_fv_profile.md`` (``--no-write``: print only).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import importlib.util
import pathlib
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fluid_problems as fp  # noqa: E402
import fluid_pyclaw_runs as pc  # noqa: E402
from fluid_vs_pyclaw import write_keeping_reading  # noqa: E402

from blastfsi.plugins.fv_fluid import kernels as K  # noqa: E402

DOC = pathlib.Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / \
    "fluid_vs_pyclaw_fv_profile.md"
OPTIONS = {"cfl": 0.9, "limiter": "superbee"}      # the benchmark's configuration


def _least(fn, calls: int, rounds: int = 5) -> float:
    """Least mean time [s] of ``calls`` calls over ``rounds`` rounds (after one warm call)."""
    fn()
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def _fluid(problem: str, n: int):
    kw = {"solver": "fv", "passes": 1, "fv_options": OPTIONS}
    cfg = fp.sod_config(n, ny=1) if problem == "sod" else fp.explosion_config(n)
    return fp.run(cfg, 0.1, **kw).fluid


def kernel_rows(problem: str, n: int, calls: int) -> list[tuple[str, float]]:
    """(kernel, least time [s]) of each kernel of one MUSCL–Hancock step on the state of a
    run at t = 0.1, then the step's one call and the pass after it."""
    f = _fluid(problem, n)
    y = f.block.q[0].copy()
    dt = f.stable_dt().dt
    w, wc, sx, sy, xs, ys, flag, fx, fy, rates, _, second = f._work
    u, out = np.empty_like(y), np.empty_like(y)
    K.conservative_from_y_into(y, f.gas_r, f.gamma, u)
    lx, ly = dt / f.dx, dt / f.dy
    g, bc, ext, wall, lim = f.gamma, f._bc, f._ext, f._walled, f._limiter
    step_rates = np.zeros((4, 4))
    jobs = (
        ("primitive_into (W from U)", lambda: K.primitive_into(u, g, w)),
        ("limited_slopes_into", lambda: K.limited_slopes_into(w, f.nx, f.ny, bc, lim, wall, sx,
                                                              sy)),
        ("hancock_predict_into", lambda: K.hancock_predict_into(w, sx, sy, lx, ly, g, wc, flag)),
        ("face_states_into", lambda: K.face_states_into(wc, sx, sy, wall, xs, ys)),
        ("face_fluxes_into (HLLC)", lambda: K.face_fluxes_into(w, sx, sy, xs, ys, flag, f.nx,
                                                               f.ny, g, bc, ext, wall, fx, fy)),
        ("flux_update_into", lambda: K.flux_update_into(u, fx, fy, f.nx, f.ny, lx, ly, wall,
                                                        out)),
        ("flag_bad_cells", lambda: K.flag_bad_cells(out, g, flag)),
        ("side_rates_into", lambda: K.side_rates_into(fx, fy, f.nx, f.ny, f.dx, f.dy, wall,
                                                      rates)),
        ("y_from_conservative_into (Y*)", lambda: K.y_from_conservative_into(out, f.gas_r, g,
                                                                             second)),
        ("= explicit_target_into (one call)", lambda: K.explicit_target_into(
            y, dt, f._hancock, f.nx, f.ny, f.dx, f.dy, f.gas_r, g, bc, ext, wall, lim, 32,
            f._work, True, u, out, second, step_rates)),
        ("state_summary_into (after the step)", lambda: K.state_summary_into(
            y, f.gas_r, g, f.volume, *f._inv_spacing, u, f._summary_totals, f._summary_rate,
            f._summary_bad)),
    )
    flag[:] = 0
    return [(name, _least(fn, calls)) for name, fn in jobs]


def _kernels_at(rev: str):
    """The module ``plugins/fv_fluid/kernels.py`` of git revision ``rev``."""
    src = subprocess.run(["git", "show", f"{rev}:plugins/fv_fluid/kernels.py"], check=True,
                         capture_output=True, text=True, cwd=DOC.parents[2]).stdout
    path = pathlib.Path(tempfile.mkdtemp()) / "kernels_baseline.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("kernels_baseline", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _step_args(mod, f, y, dt) -> tuple:
    """The arguments of ``mod.explicit_target_into`` for fluid f at state y (own arrays)."""
    u = np.empty_like(y)
    mod.conservative_from_y_into(y, f.gas_r, f.gamma, u)
    return (y, dt, f._hancock, f.nx, f.ny, f.dx, f.dy, f.gas_r, f.gamma, f._bc, f._ext,
            f._walled, f._limiter, 32, mod.empty_work(y.shape[0], f.nx, f.ny), True, u,
            np.empty_like(y), np.empty_like(y), np.zeros((4, 4)))


def baseline_rows(base, cases, rounds: int = 7) -> list[tuple]:
    """(problem, cells, limiter, baseline [s], this tree [s]) of ``explicit_target_into`` on
    the state at t = 0.1, each the least mean over ``rounds`` alternated rounds; the two
    results are checked equal bit for bit first."""
    out = []
    for problem, n, limiter in cases:
        kw = {"solver": "fv", "passes": 1, "fv_options": {**OPTIONS, "limiter": limiter}}
        cfg = fp.sod_config(n, ny=1) if problem == "sod" else fp.explosion_config(n)
        f = fp.run(cfg, 0.1, **kw).fluid
        y = f.block.q[0].copy()
        dt = f.stable_dt().dt

        runs = [(mod, _step_args(mod, f, y, dt)) for mod in (base, K)]
        for mod, a in runs:
            mod.explicit_target_into(*a)
        (_, a0), (_, a1) = runs
        assert a0[-2].tobytes() == a1[-2].tobytes() and a0[-1].tobytes() == a1[-1].tobytes()
        calls = max(5, 200_000 // y.shape[0])
        best = [np.inf, np.inf]
        for _ in range(rounds):
            for k, (mod, a) in enumerate(runs):
                t0 = time.perf_counter()
                for _ in range(calls):
                    mod.explicit_target_into(*a)
                best[k] = min(best[k], (time.perf_counter() - t0) / calls)
        out.append((problem, n, limiter, *best))
    return out


def step_rows(n: int, repeats: int) -> dict:
    """Per step [s], least over ``repeats`` full Sod runs of each code, alternated."""
    kw = {"solver": "fv", "passes": 1, "fv_options": OPTIONS}
    ours, theirs = [], []
    for _ in range(repeats):
        r = fp.sod(n, ny=1, **kw)
        ours.append((r.wall_s / r.steps, r.cpu_s / r.steps))
        p = pc.sod(n)
        theirs.append((p["wall_s"] / p["steps"], p["cpu_s"] / p["steps"]))
    return {"ours": tuple(min(x) for x in zip(*ours)),
            "pyclaw": tuple(min(x) for x in zip(*theirs))}


def _kernel_table(title: str, rows, cells: int) -> str:
    head = (f"**{title}** ({cells} cells)\n\n| kernel | µs per call | ns per cell |\n"
            "|---|---|---|")
    body = [f"| {name} | {t * 1e6:.1f} | {t / cells * 1e9:.1f} |" for name, t in rows]
    return head + "\n" + "\n".join(body)


def main(argv=None) -> str:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cells", type=int, default=3200, help="Sod cells (the strip)")
    ap.add_argument("--explosion", type=int, default=100, help="explosion cells per side")
    ap.add_argument("--repeats", type=int, default=3, help="full Sod runs of each code")
    ap.add_argument("--baseline", default=None, help="git revision to time the step against")
    ap.add_argument("--no-write", action="store_true")
    args = ap.parse_args(argv)
    import numba

    numba.set_num_threads(1)
    t_start = time.perf_counter()
    fp.sod(10, ny=1, solver="fv", passes=1, fv_options=OPTIONS)     # compile outside timings
    load0 = os.getloadavg()
    sod = kernel_rows("sod", args.cells, 200)
    blast = kernel_rows("explosion", args.explosion, 20)
    steps = step_rows(args.cells, args.repeats)
    base = []
    if args.baseline:
        base = baseline_rows(_kernels_at(args.baseline),
                             (("sod", args.cells, "superbee"), ("sod", 400, "superbee"),
                              ("explosion", args.explosion, "superbee"),
                              ("explosion", args.explosion, "mc")))
    load1 = os.getloadavg()
    rev = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True,
                         text=True, cwd=DOC.parents[2]).stdout.strip()
    n = args.cells
    (ow, oc), (tw, tc) = steps["ours"], steps["pyclaw"]
    text = f"""# The FV fluid's step, kernel by kernel

Command: `NUMBA_NUM_THREADS={numba.config.NUMBA_NUM_THREADS} python benchmarks/fv_step_profile.py\
{f" --baseline {args.baseline}" if args.baseline else ""}`
(total {time.perf_counter() - t_start:.0f} s). Tree: `{rev}`. Machine: 2-core CI-class x86-64
(AVX2), Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}.
Load average (1, 5, 15 min) {load0[0]:.1f}, {load0[1]:.1f}, {load0[2]:.1f} before and
{load1[0]:.1f}, {load1[1]:.1f}, {load1[2]:.1f} after (the 2 cores are shared): single times are
noisy, the rows of one table were taken minutes apart at most.

Configuration: MUSCL–Hancock, superbee, CFL 0.9, 1 thread (the benchmark's). Each kernel is
timed alone on the state of a run at t = 0.1, its least mean time over 5 rounds of repeated
calls. The rows above "=" are the parts of `explicit_target_into` (the step's one call, which
also clears the fallback flags and sums the sides' rates).

{_kernel_table("Sod, the 1-D strip", sod, n)}

{_kernel_table("Explosion, 2-D", blast, args.explosion ** 2)}

**The whole step** (the time loop of a full Sod run to t = 0.2 divided by its steps, the least
of {args.repeats} runs of each code, alternated; as in `fluid_vs_pyclaw.py`), {n} cells:

| code | wall µs per step | CPU µs per step | wall ns per cell update |
|---|---|---|---|
| blastfsi FV (Hancock, superbee, CFL 0.9, 1 thr.) | {ow * 1e6:.0f} | {oc * 1e6:.0f} | \
{ow / n * 1e9:.0f} |
| PyClaw classic Roe + MC | {tw * 1e6:.0f} | {tc * 1e6:.0f} | {tw / n * 1e9:.0f} |
"""
    if base:
        rows = "\n".join(
            f"| {p} | {c if p == 'sod' else f'{c}²'} | {lim} | {b * 1e6:.1f} | {t * 1e6:.1f} | "
            f"{t / b:.2f} |" for p, c, lim, b, t in base)
        text += f"""
**The step's one call against revision `{args.baseline}`** (`--baseline`; the same state, the
results equal bit for bit, the least mean of 7 alternated rounds):

| problem | cells | limiter | {args.baseline} µs | this tree µs | ratio |
|---|---|---|---|---|---|
{rows}
"""
    if not args.no_write:
        text = write_keeping_reading(DOC, text)
    print(text)
    return text


if __name__ == "__main__":
    main()
