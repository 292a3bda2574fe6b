"""Where a corrector pass of the IGA fluid spends its time: each kernel timed in isolation.

    python benchmarks/fluid_kernel_profile.py [--elements 40] [--baseline OLD_KERNELS.py]

State: Toro's cylindrical explosion (benchmarks/fluid_problems.py) run to t = 0.1, so that SUPG
and DC work on a real shock. The arguments of the last residual call are captured and each
kernel is called again on them: the residual with every τ × DC option, and the other kernels
of a pass (interpolation to the quadrature points, gas table, conservative rate). Times are the
best of ``--repeat`` calls, as CPU time on 1 thread (robust to the other jobs on a shared
machine) and as wall time on 1 and 2 threads. ``--baseline`` times the residual of another
kernels.py (e.g. ``git show REV:plugins/iga_fluid/kernels.py > old.py``) on the same state,
and then both kernels again, calls interleaved in one process (CPU time, best of ``--repeat``
pairs: the ratio survives a loaded machine), with whether their outputs are equal bit for bit.
Prints markdown tables.
"""

from __future__ import annotations

import os

# numpy's threaded OpenBLAS turns the solver's per-step np.dot integrals (1e4 entries) into
# ~90 ms on a loaded 2-core machine instead of ~1 ms (measured; docs/benchmarks/fluid.md):
# one BLAS thread, set before numpy loads, for both codes
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import importlib.util
import inspect
import pathlib
import platform
import sys
import time

import numba
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fluid_problems as fp  # noqa: E402

from blastfsi.plugins.iga_fluid import kernels as K  # noqa: E402

OPTIONS = (("direct", K.TAU_DIRECT, "yzb", K.DC_YZB), ("direct", K.TAU_DIRECT, "none", K.DC_NONE),
           ("scalar", K.TAU_SCALAR, "yzb", K.DC_YZB), ("scalar", K.TAU_SCALAR, "none", K.DC_NONE),
           ("none", K.TAU_NONE, "yzb", K.DC_YZB), ("none", K.TAU_NONE, "none", K.DC_NONE))


def captured_state(n: int, t_end: float = 0.1):
    """(fluid, keyword arguments of its last residual kernel call) after running to t_end."""
    names = list(inspect.signature(K.fluid_residual_into.py_func).parameters)
    seen = {}
    kernel = K.fluid_residual_into

    def record(*args):
        seen.update(zip(names, args))
        return kernel(*args)

    K.fluid_residual_into = record
    try:
        run = fp.run(fp.explosion_config(n), t_end)
    finally:
        K.fluid_residual_into = kernel
    return run.fluid, {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in seen.items()}


def best_time(call, repeat: int, clock) -> float:
    call()                                               # compile / warm caches
    best = np.inf
    for _ in range(repeat):
        t0 = clock()
        call()
        best = min(best, clock() - t0)
    return best


def timings(call, repeat: int) -> tuple[float, float, float]:
    """(CPU 1 thread, wall 1 thread, wall 2 threads) in seconds."""
    out = []
    for threads, clock in ((1, time.process_time), (1, time.perf_counter),
                           (2, time.perf_counter)):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        out.append(best_time(call, repeat, clock))
    return tuple(out)


def load_module(path: str):
    # a module of the fluid's package, so that its relative imports (.tau_kernels) resolve
    spec = importlib.util.spec_from_file_location("blastfsi.plugins.iga_fluid.baseline_kernels",
                                                  path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod                 # numba's cache refers to kernels by module name
    spec.loader.exec_module(mod)
    return mod


def flat_arguments(kw: dict) -> dict:
    """The keyword arguments of the residual kernel before its tables and options were bundled
    (a ``--baseline`` from before that change)."""
    flat = {k: v for k, v in kw.items() if k not in ("tables", "opt")}
    flat.update(kw["tables"]._asdict())
    opt = kw["opt"]._asdict()
    opt["dc_const"] = opt.pop("yzb_scale") if opt["dc_kind"] == K.DC_YZB else opt["c_dc"]
    opt.pop("c_dc", None)
    flat.update(opt)
    return flat


def arguments_for(mod, kw: dict) -> dict:
    """``kw`` as ``mod``'s residual kernel takes them: flat for a kernel from before the
    bundles; without the per-point DC and SUPG weights for one from before those (the weights
    of the captured state are all 1, which the weighted kernel computes bit for bit as none)."""
    params = inspect.signature(mod.fluid_residual_into.py_func).parameters
    if "opt" not in params:
        kw = flat_arguments(kw)
    return {k: v for k, v in kw.items() if k in params}


def interleaved(old, kw: dict, repeat: int, nqp: int) -> None:
    """Old and new residual on the same arguments, one call of each in turn (CPU time, 1
    thread), for every τ × DC option under the conservative inertia and the default one under
    the quasi-linear inertia; whether out_r, out_m and out_nu are equal bit for bit."""
    numba.set_num_threads(1)
    print()
    print("| τ | DC | inertia | old [ns/qp] | new [ns/qp] | old / new | bitwise equal |")
    print("|---|---|---|---|---|---|---|")
    cases = [o + ("conservative",) for o in OPTIONS] + [OPTIONS[0] + ("quasi-linear",)]
    for tau_name, tau, dc_name, dc, inertia in cases:
        opt = kw["opt"]._replace(tau_kind=tau, dc_kind=dc, use_inertia=inertia == "conservative")
        calls = []
        for mod in (old, K):
            c = {**kw, "opt": opt, "out_r": np.empty_like(kw["out_r"]),
                 "out_m": np.empty_like(kw["out_m"]), "out_nu": np.empty_like(kw["out_nu"])}
            c = arguments_for(mod, c)
            mod.fluid_residual_into(**c)
            calls.append((mod, c))
        same = all(np.array_equal(calls[0][1][k], calls[1][1][k])
                   for k in ("out_r", "out_m", "out_nu"))
        best = [np.inf, np.inf]
        for _ in range(repeat):
            for i, (mod, c) in enumerate(calls):
                t0 = time.process_time()
                mod.fluid_residual_into(**c)
                best[i] = min(best[i], time.process_time() - t0)
        print(f"| {tau_name} | {dc_name} | {inertia} | {1e9 * best[0] / nqp:.0f} | "
              f"{1e9 * best[1] / nqp:.0f} | {best[0] / best[1]:.2f} | {same} |", flush=True)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--baseline", help="another kernels.py whose residual to time too")
    args = ap.parse_args()
    fluid, kw = captured_state(args.elements)
    nqp = fluid.nel * fluid.nq
    print(f"{args.elements}² explosion at t = 0.1: {fluid.n_ctrl} control points, {nqp} "
          f"quadrature points; machine {platform.machine()}, Python "
          f"{platform.python_version()}, numba {numba.__version__} "
          f"({numba.threading_layer() if hasattr(numba, 'threading_layer') else '?'} layer); "
          f"load average {os.getloadavg()[0]:.1f} at start")
    print()
    print("| kernel | τ | DC | CPU 1 thr. [ms] | wall 1 thr. [ms] | wall 2 thr. [ms] | "
          "CPU ns per quadrature point |")
    print("|---|---|---|---|---|---|---|")
    modules = [("fluid_residual_into", K)]
    if args.baseline:
        modules.append((f"fluid_residual_into ({pathlib.Path(args.baseline).name})",
                        load_module(args.baseline)))
    for label, mod in modules:
        for tau_name, tau, dc_name, dc in OPTIONS:
            call_kw = arguments_for(mod, {**kw, "opt": kw["opt"]._replace(tau_kind=tau,
                                                                           dc_kind=dc)})
            t = timings(lambda m=mod, c=call_kw: m.fluid_residual_into(**c), args.repeat)
            print(f"| {label} | {tau_name} | {dc_name} | {1e3 * t[0]:.2f} | {1e3 * t[1]:.2f} | "
                  f"{1e3 * t[2]:.2f} | {1e9 * t[0] / nqp:.0f} |", flush=True)
    yq = np.empty((nqp, 4))
    th = np.empty((nqp, K.N_THERMO))
    u, rate = np.empty((nqp, 4)), np.empty((nqp, 4))
    gas = fluid.gas
    y = kw["ystate"]
    others = (("interpolate_qp_into", lambda: K.interpolate_qp_into(
                  y, fluid.elem_ctrl, fluid.elem_tab, fluid.tab_N, yq)),
              ("ideal_gas_thermo_into", lambda: gas.thermo_into(yq[:, 0], yq[:, 3], th)),
              ("conservative_rate_into", lambda: K.conservative_rate_into(
                  yq, th, fluid._u_n, fluid._udot_n, kw["opt"].dt, 0.6, 0.7, u, rate)))
    K.interpolate_qp_into(y, fluid.elem_ctrl, fluid.elem_tab, fluid.tab_N, yq)
    for label, call in others:
        t = timings(call, args.repeat)
        print(f"| {label} | | | {1e3 * t[0]:.3f} | {1e3 * t[1]:.3f} | {1e3 * t[2]:.3f} | "
              f"{1e9 * t[0] / nqp:.0f} |", flush=True)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    if args.baseline:
        interleaved(modules[1][1], kw, args.repeat, nqp)
    print(f"\nload average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
