"""Internal-force throughput of the PD solid on 1 and 2 threads, against a STREAM-triad bound.

Measures one ``internal_force_into`` of the correspondence model with the J2 material
(semi-Lagrangian and total-Lagrangian) and of the bond-based PMB model, on square plates of
about 1e4 and 1e5 nodes (δ = 2.5 h, rectangular support: 24 neighbours in the bulk), with 1 and
2 numba threads in the same run. Reports directed bonds per second (i→j and j→i counted apart,
the unit the common PD codes quote), the 2-thread speed-up, and the roofline ratio: the bytes
one evaluation must stream (every per-bond and per-pair array each stage reads or writes, once
per stage; per-point arrays not counted) over its time, against a STREAM triad measured in the
same run on as many threads. Also the load average, the CPU time per wall time (below the
thread count the process was not given its cores), the stages of one evaluation, and the cost
of a parallel region (where the kernels' serial threshold ``PARALLEL_MIN`` should lie).

    python benchmarks/pd_throughput.py --write     # all tables into docs/benchmarks/pd_solid.md
    python benchmarks/pd_throughput.py --accept    # only #17's acceptance row: 1e5 nodes, SL J2
    python benchmarks/pd_throughput.py --quick     # small sizes (a smoke run)
    python benchmarks/pd_throughput.py --profile 316   # stages on 316² nodes, 1 and 2 threads

Run it on a quiet machine (the load average is printed): the 2-thread figures mean nothing
while other processes hold the cores.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import attrs
import numba
import numpy as np
from numba import njit, prange

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.plugins.materials.config import J2Config
from blastfsi.plugins.materials.model import J2Material
from blastfsi.plugins.pd_solid.config import PDSolidConfig
from blastfsi.plugins.pd_solid.model import PDSolid

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

STEEL = dict(density=7850.0, youngs_modulus=200e9, poisson_ratio=0.3)
#: (label, model, update) of the measured force models
MODELS = [("correspondence SL, J2", "correspondence", "semi_lagrangian"),
          ("correspondence TL, J2", "correspondence", "total_lagrangian"),
          ("bond-based PMB", "bond_based", None)]
#: bytes per pair of the J2 update: L (2×2) in; σ̂, V, R (3×3) and ε̄p old in, new out; σ out
J2_PAIR_BYTES = 32 + 2 * (3 * 72 + 8) + 72


@njit(parallel=True, cache=True)
def _triad(a, b, c, s):
    for i in prange(a.shape[0]):
        a[i] = b[i] + s * c[i]


@njit(parallel=True, cache=True)
def _tiny_parallel(a):
    for i in prange(a.shape[0]):
        a[i] += 1.0


def stream_triad(n=20_000_000, repeats=5) -> float:
    """Best-of STREAM triad bandwidth a = b + s c [GB/s] (24 bytes per element)."""
    a, b, c = np.empty(n), np.random.rand(n), np.random.rand(n)
    _triad(a, b, c, 3.0)
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        _triad(a, b, c, 3.0)
        best = min(best, time.perf_counter() - t)
    return 24 * n / best / 1e9


def parallel_region_cost(repeats=2000) -> float:
    """Median cost of one (nearly empty) parallel region on the current threads [µs]."""
    a = np.zeros(64)
    _tiny_parallel(a)
    ts = np.empty(repeats)
    for k in range(repeats):
        t = time.perf_counter()
        _tiny_parallel(a)
        ts[k] = time.perf_counter() - t
    return 1e6 * float(np.median(ts))


def make_solid(n_side: int, model: str, update: str | None = None) -> PDSolid:
    h = 1e-3
    extra = ({"critical_stretch": 0.01} if model == "bond_based" else {"update": update})
    cfg = from_mapping(PDSolidConfig, {
        "geometry": {"shape": "rectangle", "lower": [0, 0], "upper": [n_side * h, n_side * h],
                     "spacing": h},
        "model": model, **extra})
    mat = J2Material(J2Config(**STEEL, yield_stress=400e6, hardening_modulus=1e9))
    s = PDSolid(cfg, mat, None, LEVELS)
    rng = np.random.default_rng(0)
    s.block.qa[0][...] = 1e-4 * h * rng.normal(size=s.block.shape)
    s.block.qa[1][...] = 1.0 * rng.normal(size=s.block.shape)
    return s


def streamed_bytes(s: PDSolid, model: str, update: str | None) -> float:
    """Bytes one evaluation streams: per directed bond (d) and per pair (p), stage by stage.

    Index arrays at their own width; each stage's per-bond/per-pair arrays counted once per
    pass over them; stores counted once (no write-allocate), as STREAM counts them.
    """
    fam = s.fam
    ib, pb, rb = fam.neighbors.itemsize, fam.pair_of.itemsize, fam.reverse.itemsize
    pairs = 2 * fam.pairs.itemsize
    nd, npair = fam.n_directed, fam.n_pairs
    if model == "bond_based":
        return nd * (ib + 1 + 8)                          # neighbour, intact flag, 1/|ξ|
    d = p = 0
    nodal = ib + 16                                       # neighbour, φ_b
    bond_grad = pairs + 32                                # pair ends, G_p out
    force = (8 + ib + pb + 32) + (8 + ib + pb + rb + 16 + 16 + 16)  # N pass, force pass
    # the force's pair pass: pair ends, S in, pair_dir and ω, the six pair terms out
    force_pair = pairs + 32 + 16 + 48
    if update == "total_lagrangian":
        d += 2 * nodal + force
        p += 2 * bond_grad + (32 + 32 + 32 + 8) + force_pair  # + L = Ḟ F⁻¹ and J
        p += 64 + J2_PAIR_BYTES + (72 + 72 + 32) + (32 + 32 + 8 + 32)  # rate, J2, level, Piola
    else:
        d += (ib + pb + 16) + (8 + ib) + (2 * (ib + 8) + 16)  # kernel weights, m, RK weights
        d += nodal + force
        p += 8 + bond_grad + 64 + J2_PAIR_BYTES + (72 + 72 + 32) + force_pair  # damage, G,
        # rate, J2, level, the force's pair pass
    return float(d * nd + p * npair)


def memory_per_node(s: PDSolid) -> float:
    total = 0
    seen = set()

    def add(arr):
        nonlocal total
        if isinstance(arr, np.ndarray) and id(arr) not in seen and arr.base is None:
            seen.add(id(arr))
            total += arr.nbytes

    def fields(obj):
        return [getattr(obj, f.name) for f in attrs.fields(type(obj))]

    for v in list(vars(s).values()) + fields(s.fam) + fields(s.block):
        if isinstance(v, dict):
            for a in v.values():
                add(a)
        elif isinstance(v, list):
            for a in v:
                add(a)
        else:
            add(v)
    return total / s.n


def time_force(s: PDSolid, repeats: int) -> tuple[float, float]:
    """(median wall time, CPU time / wall time) of one internal_force_into."""
    out = np.zeros(s.block.shape)
    s.internal_force_into(0.0, 1e-8, out)          # compile / warm
    walls, cpus = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        s.internal_force_into(0.0, 1e-8, out)
        walls.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    return float(np.median(walls)), float(np.sum(cpus) / np.sum(walls))


def load_average() -> str:
    try:
        return ", ".join(f"{v:.1f}" for v in os.getloadavg())
    except OSError:
        return "?"


def profile(side: int, threads_list) -> str:
    """Wall time (median of 5) and CPU time (min of 5) of each stage of one semi-Lagrangian
    J2 evaluation [ms]."""
    from blastfsi.plugins.pd_solid import kernels as K

    s = make_solid(side, "correspondence", "semi_lagrangian")
    out = np.zeros(s.block.shape)
    s.internal_force_into(0.0, 1e-8, out)
    f = s.forces                                   # the semi-Lagrangian force model
    x, vol = f._x, f._vol_cur

    def grads():
        K.nodal_gradient_into(f._dinc, vol, s._offsets, s._nbr, f._phi, f._g_node)
        K.bond_gradient_into(f._dinc, x, s._pairs, f._g_node, f._grad_pair)
        K.midpoint_rate_into(f._grad_pair, s.alpha_f - 0.5, 1e-8, f._lvel)

    stages = {
        "kernel weights + shape mass": lambda: (
            K.kernel_weights_into(x, s._offsets, s._nbr, s._pair_of, s._damage, s.delta,
                                  s._rect, f._omega0, f._omega),
            K.shape_mass_into(f._omega0, vol, s._offsets, s._nbr, f._m)),
        "RK weights (5×5 Cholesky per point)": lambda: K.rk_gradient_weights_into(
            x, vol, s._offsets, s._nbr, f._omega, s.delta, 2, f._tol, f._phi, f._rank_cur),
        "increment gradients + midpoint rate": grads,
        "material (plugins/materials J2)": lambda: s.material.update_stress_into(
            f._lvel, 1e-8, f._hist_old, f._hist_new, f._cauchy, **f._planar),
        "level stress": lambda: K.level_stress_into(f._cauchy_old, f._cauchy, s.alpha_f,
                                                    f._stress),
        "bond force": lambda: K.bond_force_into(f._stress, x, vol, s._offsets, s._nbr,
                                                s._pair_of, s._rev, f._omega, f._m, f._phi,
                                                s._pairs, s._pair_dir, f._pair_work,
                                                f._n_work, out),
        "whole internal_force_into": lambda: s.internal_force_into(0.0, 1e-8, out),
    }
    rows = {}
    for nt in threads_list:
        numba.set_num_threads(nt)
        s.internal_force_into(0.0, 1e-8, out)
        for name, stage in stages.items():
            stage()
            ts, cs = [], []
            for _ in range(5):
                t0, c0 = time.perf_counter(), time.process_time()
                stage()
                ts.append(time.perf_counter() - t0)
                cs.append(time.process_time() - c0)
            # under load the CPU time (min of 5) is the figure that compares between runs
            rows.setdefault(name, []).extend([1e3 * float(np.median(ts)), 1e3 * min(cs)])
    lines = [f"Stages at {s.n} nodes ({s.fam.n_directed} directed bonds), load average "
             f"{load_average()} (`python benchmarks/pd_throughput.py --profile {side}`):", "",
             "| stage | " + " | ".join(f"{nt} thr: wall [ms] | {nt} thr: CPU [ms]"
                                      for nt in threads_list) + " |",
             "|---|" + "---|---|" * len(threads_list)]
    lines += [f"| {k} | " + " | ".join(f"{v:.1f}" for v in vals) + " |"
              for k, vals in rows.items()]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="write docs/benchmarks/pd_solid.md")
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--accept", action="store_true",
                    help="only the acceptance row of issue #17 (1e5 nodes, SL J2, 1 and 2 threads)")
    ap.add_argument("--profile", type=int, metavar="SIDE",
                    help="time each stage of the SL J2 evaluation on SIDE² nodes")
    args = ap.parse_args(argv)
    threads = [t for t in (1, 2) if t <= numba.config.NUMBA_NUM_THREADS]
    if args.profile:
        print(profile(args.profile, threads))
        return 0
    sides = [32, 100] if args.quick else [100, 316]
    models = MODELS
    if args.accept:
        sides, models = [316], MODELS[:1]
    load_before = load_average()
    bw, region = {}, {}
    for nt in threads:
        numba.set_num_threads(nt)
        bw[nt] = stream_triad()
        region[nt] = parallel_region_cost()
    rows, mem = [], {}
    for label, model, update in models:
        for side in sides:
            s = make_solid(side, model, update)
            mem[(label, s.n)] = memory_per_node(s)
            nbytes = streamed_bytes(s, model, update)
            per = {}
            for nt in threads:
                numba.set_num_threads(nt)
                per[nt] = time_force(s, 5 if model == "correspondence" else 20)
            rows.append((label, s.n, s.fam.n_directed, nbytes, per))
            del s
    numba.set_num_threads(threads[-1])
    slopes = {}
    if not args.accept:
        for label, model, update in (MODELS[0], MODELS[2]):
            ns, ts = [], []
            for side in ([25, 50, 100] if args.quick else [50, 100, 200, 316]):
                s = make_solid(side, model, update)
                ns.append(s.n)
                ts.append(time_force(s, 3 if model == "correspondence" else 10)[0])
                del s
            slopes[label] = (ns, ts, float(np.polyfit(np.log(ns), np.log(ts), 1)[0]))

    lines = [f"Machine: {platform.machine()} {platform.processor() or ''} — "
             f"{os.cpu_count()} cores visible, Python {platform.python_version()}, numba "
             f"{numba.__version__} ({numba.threading_layer()} threads), numpy {np.__version__}. "
             f"Load average (1, 5, 15 min) {load_before} before the run, {load_average()} after. "
             f"Command: `python benchmarks/pd_throughput.py"
             f"{' --quick' if args.quick else ''}{' --accept' if args.accept else ''}`.", ""]
    lines += ["| threads | " + " | ".join(str(nt) for nt in threads) + " |",
              "|---|" + "---|" * len(threads),
              "| STREAM triad [GB/s] | " + " | ".join(f"{bw[nt]:.1f}" for nt in threads) + " |",
              "| one parallel region [µs] | " + " | ".join(f"{region[nt]:.1f}" for nt in threads)
              + " |", ""]
    hdr = "| model | nodes | "
    for nt in threads:
        hdr += f"{nt} thr: ms | M dir. bonds/s | CPU/wall | "
    hdr += ("2 thr / 1 thr | MB streamed | roofline ratio (2 thr) | memory / node [kB] |"
            if len(threads) > 1 else "MB streamed | roofline ratio | memory / node [kB] |")
    lines += [hdr, "|---|---|" + "---|---|---|" * len(threads) + "---|" * (
        4 if len(threads) > 1 else 3)]
    for label, n, nd, nbytes, per in rows:
        cells = f"| {label} | {n} | "
        for nt in threads:
            t, load = per[nt]
            cells += f"{t * 1e3:.1f} | {nd / t / 1e6:.1f} | {load:.2f} | "
        last = threads[-1]
        t_last = per[last][0]
        if len(threads) > 1:
            cells += f"{per[threads[0]][0] / t_last:.2f} | "
        cells += (f"{nbytes / 1e6:.0f} | {nbytes / t_last / 1e9 / bw[last]:.2f} | "
                  f"{mem[(label, n)] / 1e3:.2f} |")
        lines.append(cells)
    starved = sum(per[nt][1] < 0.8 * nt for *_, per in rows for nt in threads)
    if starved:
        lines += ["", f"**Under load: in {starved} of {len(rows) * len(threads)} measurements "
                  "the process got less than 0.8 CPU-seconds per wall second and thread "
                  "(CPU/wall column). These figures, the 2/1 ratio above all, do not measure "
                  "the kernels; rerun on a quiet machine.**"]
    if slopes:
        lines += ["", f"| model | nodes | time / force eval [ms] ({threads[-1]} threads) | "
                  "log–log slope |", "|---|---|---|---|"]
        for label, (ns, ts, slope) in slopes.items():
            lines.append(f"| {label} | {', '.join(map(str, ns))} | "
                         f"{', '.join(f'{t * 1e3:.2f}' for t in ts)} | {slope:.2f} |")
    text = "\n".join(lines)
    print(text)
    if args.write:
        path = Path(__file__).resolve().parents[1] / "docs" / "benchmarks" / "pd_solid.md"
        header = path.read_text().split("<!-- results -->")[0] if path.exists() else ""
        path.write_text(header + "<!-- results -->\n" + text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
