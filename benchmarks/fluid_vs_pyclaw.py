"""blastfsi's IGA and FV fluids against PyClaw (classic Clawpack) in the same run: L¹ error vs
wall time.

Problems: Sod (t = 0.2; ours on a strip of 2 elements with slip walls, PyClaw 1D) and Toro's
cylindrical explosion (t = 0.25, quarter [0, 1]² with walls on the axes, both codes), errors
against the exact Riemann solution and the 6000-cell radial reference
(``plugins/iga_fluid/exact.py``). Writes ``docs/benchmarks/fluid_vs_pyclaw.md``.

Measured: L¹ density error, wall time of the time loop only (numba compiled beforehand by a
warm-up run; PyClaw's Fortran is compiled at install), throughput — ours in control-point
updates per second per corrector pass, PyClaw in cell updates per second (one stage per
step) — the error ratio at equal wall time (our error over PyClaw's, PyClaw's error
interpolated log-log at our wall time), and a cProfile of one of our runs.

Ours runs with the solver's defaults on 1 and on 2 numba threads, and with the scalar τ (the
speed option) on 2 threads; PyClaw is serial. The finite-volume fluid (``fv_fluid``,
MUSCL–Hancock at CFL 0.9 of its unsplit sum, MC or superbee, 1 or 2 threads; Sod on a strip of
one cell between slip walls) is measured like PyClaw: L¹ of its density cell averages against
exact cell averages (Sod) or the reference at the cell centres (explosion), throughput in cell
updates per second per thread. The runs of
one problem go in round-robin order (ours, PyClaw, ours, …) so that both codes see the same
background load; the load average before and after is written down.

Run: ``python benchmarks/fluid_vs_pyclaw.py`` (about 5 minutes on 2 cores); ``--quick`` for
a smoke run; ``--no-write`` to print only; ``--fv-only [--threads N]`` for the FV fluid alone
(``NUMBA_NUM_THREADS=1`` and ``=2``: ``docs/benchmarks/fluid_vs_pyclaw_fv*.md``).
"""

from __future__ import annotations

import os

# numpy's threaded OpenBLAS turns the solver's per-step np.dot integrals (1e4 entries) into
# ~90 ms on a loaded 2-core machine instead of ~1 ms (measured; docs/benchmarks/fluid.md):
# one BLAS thread, set before numpy loads, for both codes
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import cProfile
import io
import itertools
import pathlib
import platform
import pstats
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fluid_problems as fp  # noqa: E402
import fluid_pyclaw_runs as pc  # noqa: E402

DOC = pathlib.Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "fluid_vs_pyclaw.md"
MARKER = "<!-- reading: kept when the script rewrites the tables above -->"


# our variants: label, stabilization keywords, numba threads
VARIANTS = (("defaults", {}, 1), ("defaults", {}, 2), ("scalar τ", {"tau": "scalar"}, 2))
#: finite-volume variants: label, FVFluidConfig keywords, numba threads (MUSCL–Hancock, the
#: plugin's default scheme; MC is its default limiter, superbee the benchmark's configuration,
#: one for every resolution of both problems)
FV_VARIANTS = (("Hancock, MC, CFL 0.9", {"cfl": 0.9}, 1),
               ("Hancock, superbee, CFL 0.9", {"cfl": 0.9, "limiter": "superbee"}, 1),
               ("Hancock, superbee, CFL 0.9", {"cfl": 0.9, "limiter": "superbee"}, 2))
FV_DOC = DOC.with_name("fluid_vs_pyclaw_fv.md")


def _fv(problem: str, n: int, variant: tuple) -> dict:
    import numba

    label, options, threads = variant
    numba.set_num_threads(threads)
    kw = {"solver": "fv", "passes": 1, "fv_options": options}
    run = fp.sod(n, ny=1, **kw) if problem == "sod" else fp.explosion(n, **kw)
    rho = run.fluid.cell_conservative()[:, 0]
    if problem == "sod":
        l1, sym = pc.sod_cell_error(rho), None
    else:
        c = run.fluid.control_points
        grid = (n, n)                      # cells i + n j → arrays [i, j]
        l1, sym = pc.explosion_cell_errors(c[:, 0].reshape(grid).T, c[:, 1].reshape(grid).T,
                                           rho.reshape(grid).T)
    return {"code": f"blastfsi FV MUSCL–HLLC ({label}, {threads} thr.)", "problem": problem,
            "n": n,
            "dofs": run.n_ctrl, "l1_rho": l1, "wall_s": run.wall_s, "steps": run.steps,
            "updates_per_s": run.n_ctrl * run.steps / run.wall_s / threads, "symmetry_l1": sym,
            "cpu_s": run.cpu_s}


def _ours(problem: str, n: int, variant: tuple) -> dict:
    import numba

    from blastfsi.plugins.iga_fluid.config import Stabilization

    label, stab, threads = variant
    numba.set_num_threads(threads)
    kw = {"stabilization": Stabilization(**stab)} if stab else {}
    run = fp.sod(n, **kw) if problem == "sod" else fp.explosion(n, **kw)
    return {"code": f"blastfsi IGA p=2 ({label}, 3 passes, {threads} thr.)", "problem": problem,
            "n": n,
            "dofs": run.n_ctrl, "l1_rho": run.errors["l1_rho"], "wall_s": run.wall_s,
            "steps": run.steps, "updates_per_s": run.updates_per_pass_per_s,
            "symmetry_l1": run.errors.get("symmetry_l1"), "cpu_s": run.cpu_s}


def _equal_time_ratio(ours: list[dict], theirs: list[dict], key: str = "wall_s") -> list[tuple]:
    """(n, our error, PyClaw error at our time, ratio) by log-log interpolation; None where our
    time is outside PyClaw's measured range. ``key``: "wall_s" or "cpu_s"."""
    tw = np.log([r[key] for r in theirs])
    te = np.log([r["l1_rho"] for r in theirs])
    order = np.argsort(tw)
    tw, te = tw[order], te[order]
    out = []
    for r in ours:
        lw = np.log(r[key])
        if lw < tw[0] or lw > tw[-1]:
            out.append((r["n"], r["l1_rho"], None, None))
            continue
        e = float(np.exp(np.interp(lw, tw, te)))
        out.append((r["n"], r["l1_rho"], e, r["l1_rho"] / e))
    return out


def _profile(problem: str, n: int, top: int = 12, **kw) -> str:
    import numba

    numba.set_num_threads(1)
    prof = cProfile.Profile()
    prof.enable()
    fp.sod(n, **kw) if problem == "sod" else fp.explosion(n, **kw)
    prof.disable()
    s = io.StringIO()
    pstats.Stats(prof, stream=s).strip_dirs().sort_stats("tottime").print_stats(top)
    lines = [ln for ln in s.getvalue().splitlines() if ln.strip()]
    start = next(i for i, ln in enumerate(lines) if ln.lstrip().startswith("ncalls"))
    return "\n".join(lines[start:start + top + 1])


def _table(rows: list[dict], repeats: int) -> str:
    rule = (f"Timing rule (both codes): every run {repeats} times, the rounds interleaved; wall "
            f"and CPU each the least of the {repeats} (throughput from the least wall time); "
            "steps and L¹ are the same in every repeat.\n\n")
    best = f", best of {repeats}" if repeats > 1 else ""
    head = (rule + "| code | problem | resolution | unknown points | steps | L¹(ρ) | "
            f"wall [s{best}] | CPU [s{best}] | throughput [updates/s] | symmetry L¹ |\n"
            "|---|---|---|---|---|---|---|---|---|---|")
    body = []
    for r in rows:
        sym = "" if r.get("symmetry_l1") is None else f"{r['symmetry_l1']:.2e}"
        res = f"{r['n']}" if r["problem"] == "sod" else f"{r['n']}²"
        body.append(f"| {r['code']} | {r['problem']} | {res} | {r['dofs']} | {r['steps']} | "
                    f"{r['l1_rho']:.3e} | {r['wall_s']:.3g} | {r['cpu_s']:.3g} | "
                    f"{r['updates_per_s']:.3g} | {sym} |")
    return head + "\n" + "\n".join(body)


def _ratio_table(problem: str, ratios: dict, clock: str = "wall") -> str:
    head = (f"| {problem}: our variant | our resolution | our L¹ | PyClaw L¹ at our {clock} time "
            "| ratio |\n|---|---|---|---|---|")
    body = []
    for code, rows in ratios.items():
        for n, ours, theirs, ratio in rows:
            if theirs is None:
                body.append(f"| {code} | {n} | {ours:.3e} | outside PyClaw's measured "
                            f"{clock}-time range | |")
            else:
                body.append(f"| {code} | {n} | {ours:.3e} | {theirs:.3e} | {ratio:.2f} |")
    return head + "\n" + "\n".join(body)


def _fits(variant: tuple, threads: int | None) -> bool:
    """Whether a variant runs here: numba has its threads (NUMBA_NUM_THREADS), and it has
    exactly ``threads`` of them where given."""
    import numba

    n = variant[2]
    return n <= numba.config.NUMBA_NUM_THREADS and (threads is None or n == threads)


def _best(runs: list[dict]) -> dict:
    """One row from the repeats of a run: its least wall time and its least CPU time (each
    over the repeats; the same rule for both codes), throughput from the least wall time.
    The repeats must agree in steps and error (both codes are deterministic)."""
    first = runs[0]
    assert all(r["steps"] == first["steps"] and r["l1_rho"] == first["l1_rho"] for r in runs), \
        f"repeats of {first['code']} at {first['n']} differ"
    best = dict(first)
    best["wall_s"] = min(r["wall_s"] for r in runs)
    best["cpu_s"] = min(r["cpu_s"] for r in runs)
    best["updates_per_s"] = max(r["updates_per_s"] for r in runs)
    return best


def _interleaved(problem: str, ours_n, theirs_n, fv_n=(), threads=None, repeats=1):
    """Run our variants and PyClaw's resolutions in round-robin order (same load for both),
    the whole round ``repeats`` times; each row is the best of its repeats (:func:`_best`)."""
    runner = pc.sod if problem == "sod" else pc.explosion
    variants = [v for v in VARIANTS if _fits(v, threads)]
    fv_variants = [v for v in FV_VARIANTS if _fits(v, threads)]
    ours_jobs = [(_ours, n, v) for n in ours_n for v in variants]
    ours_jobs += [(_fv, n, v) for n in fv_n for v in fv_variants]
    ours = [[] for _ in ours_jobs]
    theirs = [[] for _ in theirs_n]
    for _ in range(repeats):
        for k, (job, n_theirs) in enumerate(itertools.zip_longest(ours_jobs, theirs_n)):
            if job is not None:
                ours[k].append(job[0](problem, *job[1:]))
            if n_theirs is not None:
                theirs[k].append(runner(n_theirs))
    return [_best(r) for r in ours], [_best(r) for r in theirs]


def main(argv=None) -> str:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="small resolutions only")
    ap.add_argument("--no-write", action="store_true", help="print, do not write the doc")
    ap.add_argument("--fv-only", action="store_true",
                    help="the FV fluid and PyClaw only (no IGA runs): docs/benchmarks/"
                         "fluid_vs_pyclaw_fv.md")
    ap.add_argument("--threads", type=int, default=None,
                    help="only the variants on this many numba threads (with --fv-only and "
                         "more than 1: docs/benchmarks/fluid_vs_pyclaw_fv_<N>threads.md)")
    ap.add_argument("--repeats", type=int, default=5,
                    help="rounds of every run of both codes; a row is its best round (least "
                         "wall and least CPU time): PyClaw's small runs take a few ms")
    args = ap.parse_args(argv)
    if args.quick:
        res = {"sod": ((25, 50), (50, 100), (50, 100)),
               "explosion": ((10, 20), (25, 50), (25, 50))}
    elif args.fv_only:
        # PyClaw's range spans the FV runs' times: its coarsest runs are cheaper than the FV
        # fluid's coarsest (25, 50 cells; 10², 12²), its finest dearer than the FV's finest
        res = {"sod": ((), (25, 50, 100, 200, 400, 800, 1600, 3200, 6400),
                       (100, 200, 400, 800, 1600, 3200)),
               "explosion": ((), (10, 12, 16, 25, 50, 100, 200), (25, 50, 100, 200))}
    else:
        res = {"sod": ((50, 100, 200, 400), (100, 400, 1600, 3200, 6400, 12800),
                       (100, 200, 400, 800, 1600, 3200)),
               "explosion": ((25, 50, 100), (25, 50, 100, 200, 400), (25, 50, 100, 200))}
    if args.fv_only:                     # no IGA runs
        res = {k: ((),) + v[1:] for k, v in res.items()}
    t_start = time.perf_counter()
    # warm-up: compile numba kernels and build the cached radial reference outside timings
    w0 = time.perf_counter()
    if not args.fv_only:
        fp.sod(10)
        fp.explosion(4)
    for threads in sorted({v[2] for v in FV_VARIANTS}):
        import numba

        if threads <= numba.config.NUMBA_NUM_THREADS:
            numba.set_num_threads(threads)
            fp.sod(10, ny=1, solver="fv", passes=1)
            fp.explosion(4, solver="fv", passes=1)
    warm = time.perf_counter() - w0
    rows, ratios = [], {}
    load0 = os.getloadavg()
    for problem in ("sod", "explosion"):
        ours_n, theirs_n, fv_n = res[problem]
        ours, theirs = _interleaved(problem, ours_n, theirs_n, fv_n, args.threads,
                                    args.repeats)
        rows += ours + theirs
        codes = dict.fromkeys(r["code"] for r in ours)
        for key in ("wall_s", "cpu_s"):
            ratios[problem, key] = {c: _equal_time_ratio([r for r in ours if r["code"] == c],
                                                         theirs, key) for c in codes}
    load1 = os.getloadavg()
    prof_problem, prof_n = ("explosion", 20) if args.quick else ("explosion", 50)
    fv_kw = {"solver": "fv", "passes": 1, "fv_options": FV_VARIANTS[1][1]}
    profile = _profile(prof_problem, prof_n, **(fv_kw if args.fv_only else {}))
    prof_label = f"FV {FV_VARIANTS[1][0]}" if args.fv_only else "defaults"
    total = time.perf_counter() - t_start
    import subprocess

    from blastfsi.plugins.iga_fluid.config import Stabilization
    rev = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True,
                         text=True, cwd=DOC.parents[2]).stdout.strip()
    cmd = ("python benchmarks/fluid_vs_pyclaw.py" + (" --quick" if args.quick else "")
           + (" --fv-only" if args.fv_only else "")
           + (f" --threads {args.threads}" if args.threads else "")
           + (f" --repeats {args.repeats}" if args.repeats != 5 else ""))
    import numba

    cmd = f"NUMBA_NUM_THREADS={numba.config.NUMBA_NUM_THREADS} {cmd}"
    machine = (f"2-core CI-class x86-64 machine, Python {platform.python_version()}, "
               f"numpy {np.__version__}")
    try:
        import clawpack
        claw_version = clawpack.__version__
    except Exception:  # pragma: no cover
        claw_version = "?"
    text = f"""# blastfsi IGA and FV fluids vs PyClaw

Command: `{cmd}` (total {total:.0f} s, numba warm-up {warm:.1f} s excluded from the timings).
Tree: `{rev}`; our stabilization (the solver's defaults at the time): `{Stabilization()}`.
Machine: {machine}; PyClaw {claw_version} (classic, Fortran kernels, built with gfortran 12).
Load: the 2 cores are shared with other engineers' jobs (niced simulations); load average
(1, 5, 15 min) {load0[0]:.1f}, {load0[1]:.1f}, {load0[2]:.1f} before and {load1[0]:.1f}, \
{load1[1]:.1f}, {load1[2]:.1f} after: wall times carry ±30 % noise. Both codes ran in the same
process, interleaved run by run; PyClaw is serial, ours ran on 1 and on 2 numba threads
(labelled "thr.").

Set-up. Sod: t = 0.2, jump at x = 0.5 on [0, 1]; ours on a strip of 2 elements across (slip
walls), p = 2, CFL 0.5, generalized-α ρ∞ = 0.5 with 3 corrector passes, the solver's default
stabilization (above); PyClaw 1D, Roe with entropy fix, MC limiter, CFL 0.9. Explosion: quarter
[0, 1]², walls on x = 0 and y = 0, outflow elsewhere, t = 0.25; PyClaw 2D Roe (4-wave,
transverse corrections), MC, CFL 0.45 (unsplit). L¹ of density: ours on 1000+ centre-line
points (Sod) or 4 × 4 Gauss points per element (explosion); PyClaw on its cell centres (Sod:
against exact cell averages). Resolution: elements per unit length (ours), cells (PyClaw).
"Unknown points": control points (ours, (n + 2)·(n_y + 2)) or cells. Throughput: ours in
control-point updates per second per corrector pass (n_ctrl · steps · 3 / wall), PyClaw in cell
updates per second (n_cells · steps / wall).

The FV fluid (`fv_fluid`): MUSCL in (ρ, u, v, p) with MC, HLLC, SSP-RK2, unsplit, one
generalized-α pass (exact for it), 1 numba thread, CFL 0.5 or 0.9 of Δt Σ_d (|u_d| + c)/Δx_d
(≈ 0.25 or 0.45 per direction in 2D, PyClaw's measure); Sod on [0, 1] × one cell between slip
walls (a 1-D strip: its CFL counts x only). Its errors are measured as PyClaw's (cell averages
against exact cell averages for Sod, cell centres against the reference for the explosion), its
throughput in cell updates per second per thread (n_cells · steps / wall; a step is two
flux sweeps).

## Error and cost

{_table(rows, args.repeats)}

## Error ratio at equal wall time (ours / PyClaw; < 1 means ours is more accurate for the time)

{_ratio_table("Sod", ratios["sod", "wall_s"])}

{_ratio_table("explosion", ratios["explosion", "wall_s"])}

## Error ratio at equal CPU time (all threads' CPU seconds; less sensitive to the load)

{_ratio_table("Sod", ratios["sod", "cpu_s"], "CPU")}

{_ratio_table("explosion", ratios["explosion", "cpu_s"], "CPU")}

## Where our time goes (cProfile, {prof_problem} {prof_n}², {prof_label}, 1 thread, by own time)

```
{profile}
```
"""
    if args.fv_only:
        text = _fv_page(text, cmd, total, warm, rev, machine, claw_version, load0, load1)
    doc = FV_DOC if args.fv_only else DOC
    if args.fv_only and args.threads and args.threads > 1:
        doc = FV_DOC.with_name(f"{FV_DOC.stem}_{args.threads}threads.md")
    if not args.no_write:
        text = write_keeping_reading(doc, text)
    print(text)
    return text


def write_keeping_reading(doc: pathlib.Path, text: str) -> str:
    """Write ``text`` to ``doc``, keeping the hand-written reading of the numbers already there
    (everything from :data:`MARKER` on); returns what was written."""
    doc.parent.mkdir(parents=True, exist_ok=True)
    if doc.exists() and MARKER in doc.read_text():
        old = doc.read_text()
        text = text + "\n" + old[old.index(MARKER):]
    doc.write_text(text)
    return text


def _fv_page(text, cmd, total, warm, rev, machine, claw_version, load0, load1) -> str:
    """The ``--fv-only`` page: the FV fluid's set-up in place of the IGA fluid's, the tables."""
    tables = text[text.index("## Error and cost"):]
    return f"""# blastfsi FV fluid vs PyClaw

Command: `{cmd}` (total {total:.0f} s, numba warm-up {warm:.1f} s excluded from the timings).
Tree: `{rev}`. Machine: {machine}; PyClaw {claw_version} (classic, Fortran kernels).
Load: the 2 cores are shared with other engineers' jobs; load average (1, 5, 15 min)
{load0[0]:.1f}, {load0[1]:.1f}, {load0[2]:.1f} before and {load1[0]:.1f}, {load1[1]:.1f}, \
{load1[2]:.1f} after: wall times are noisy, and a 2-thread row waits for a second core that is
rarely free. Both codes ran in the same process, interleaved run by run; PyClaw is serial.
The IGA fluid's rows are in [fluid_vs_pyclaw.md](fluid_vs_pyclaw.md).

Set-up. Sod: t = 0.2, jump at x = 0.5 on [0, 1]; PyClaw 1D, Roe with entropy fix, MC, CFL 0.9;
the FV fluid on [0, 1] × one cell between slip walls (a 1-D strip: no flux and no CFL limit
across it). Explosion: quarter [0, 1]², walls on x = 0 and y = 0, outflow elsewhere, t = 0.25;
PyClaw 2D Roe (4-wave, transverse corrections), MC, CFL 0.45 (unsplit). The FV fluid
(`fv_fluid`): MUSCL in (ρ, u, v, p), HLLC, MUSCL–Hancock (one flux sweep per step), unsplit,
CFL of Δt Σ_d (|u_d| + c)/Δx_d (0.9 ≈ 0.45 per direction in 2D, PyClaw's measure); one
configuration for every resolution of both problems (the rows name it). Errors as PyClaw's: L¹
of density cell averages against exact cell averages (Sod) or against the radial reference at
the cell centres (explosion). Throughput: cell updates per second per thread (n_cells · steps /
wall / threads). Wall time: the time loop of the framework as a scene runs it: the
integrator's step of a lone explicit background (the block set to the explicit update, no
corrector passes; `core/integrator.py`), the budget, the stable step and the checks.

{tables}"""


if __name__ == "__main__":
    main()
