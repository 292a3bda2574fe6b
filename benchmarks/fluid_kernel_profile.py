"""Where a corrector pass of the IGA fluid spends its time: each kernel timed in isolation.

    python benchmarks/fluid_kernel_profile.py [--elements 40] [--baseline REV]
    python benchmarks/fluid_kernel_profile.py --accept      # the acceptance row (issue 17)

State: Toro's cylindrical explosion (benchmarks/fluid_problems.py) run to t = 0.1, so that SUPG
and DC work on a real shock. The arguments of the last residual call are captured and each
kernel is called again on them: the residual with every τ × DC option, and the other kernels
of a pass (interpolation to the quadrature points, gas table, conservative rate). Times are the
best of ``--repeat`` calls, as CPU time on 1 thread (robust to the other jobs on a shared
machine) and as wall time on 1 and 2 threads. ``--baseline REV`` times the residual kernel of
git revision REV (its kernels.py and tau_kernels.py, under runs/fluid_kernel_profile/) against
this tree's on the same state, each in its own process, the processes in turn for two rounds
(two copies of the kernel module in one process time 1.3–2× apart: docs/benchmarks/fluid.md
§8), CPU time of one thread, with the largest difference of their outputs relative to each
column's largest entry. ``--accept`` prints only the acceptance row: the default residual
(direct τ, YZβ, conservative inertia), CPU ns per quadrature point on one thread, against the
goal of 150. Prints markdown tables.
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
import json
import pathlib
import pickle
import platform
import subprocess
import sys
import tempfile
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
    runs = []
    kw = fp.last_residual_arguments(lambda: runs.append(fp.run(fp.explosion_config(n), t_end)))
    return runs[0].fluid, kw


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


def load_module(path: str, name: str = "baseline_kernels"):
    # a module of the fluid's package, so that its relative imports (.tau_kernels) resolve
    spec = importlib.util.spec_from_file_location(f"blastfsi.plugins.iga_fluid.{name}", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod                 # numba's cache refers to kernels by module name
    spec.loader.exec_module(mod)
    return mod


def baseline_module(rev: str):
    """The residual kernel of git revision ``rev``: its kernels.py and tau_kernels.py written
    under runs/fluid_kernel_profile/ (ignored by git; numba's cache stays beside them) as
    modules of their own names, the kernels importing that revision's τ."""
    root = pathlib.Path(__file__).resolve().parents[1]
    sha = subprocess.run(["git", "rev-parse", "--short", rev], cwd=root, check=True,
                         capture_output=True, text=True).stdout.strip()
    where = root / "runs" / "fluid_kernel_profile" / sha
    where.mkdir(parents=True, exist_ok=True)
    files = {}
    for name in ("kernels", "tau_kernels"):
        text = subprocess.run(["git", "show", f"{sha}:plugins/iga_fluid/{name}.py"], cwd=root,
                              check=True, capture_output=True, text=True).stdout
        text = text.replace("from .tau_kernels import", f"from .tau_kernels_{sha} import")
        files[name] = where / f"{name}_{sha}.py"
        if not files[name].exists() or files[name].read_text() != text:
            files[name].write_text(text)
    load_module(str(files["tau_kernels"]), f"tau_kernels_{sha}")
    return load_module(str(files["kernels"]), f"kernels_{sha}")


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


CASES = [o + ("conservative",) for o in OPTIONS] + [OPTIONS[0] + ("quasi-linear",)]


def child(which: str, state: str, repeat: int) -> None:
    """One process of ``--baseline``: this tree's (``which`` = "new") or the revision's kernel
    on the pickled state, every case; the times (JSON line) and the outputs (npz beside)."""
    mod = K if which == "new" else baseline_module(which)
    with open(state, "rb") as f:
        kw = pickle.load(f)
    kw["tables"] = K.SplineTables(*kw["tables"])
    numba.set_num_threads(1)
    times, outs = {}, {}
    for tau_name, tau, dc_name, dc, inertia in CASES:
        opt = K.ResidualOptions(*kw["opt"])._replace(tau_kind=tau, dc_kind=dc,
                                                    use_inertia=inertia == "conservative")
        out = {k: np.empty_like(kw[k]) for k in ("out_r", "out_m", "out_nu")}
        c = arguments_for(mod, {**kw, "opt": opt, **out})
        key = f"{tau_name}/{dc_name}/{inertia}"
        times[key] = best_time(lambda c=c: mod.fluid_residual_into(**c), repeat,
                               time.process_time)
        outs.update({f"{key}/{k}": v for k, v in out.items()})
    np.savez(f"{state}.{which.replace('/', '_')}.npz", **outs)
    print(json.dumps(times))


def alternating(rev: str, kw: dict, repeat: int, nqp: int) -> None:
    """This tree's and ``rev``'s residual, each in its own process, in turn for two rounds
    (CPU time of one thread, best of ``repeat`` calls; the best of the rounds is printed)."""
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="fluid_kernel_profile_"))
    state = tmp / "state.pkl"
    with open(state, "wb") as f:
        pickle.dump({**kw, "tables": tuple(kw["tables"]), "opt": tuple(kw["opt"])}, f)
    best = {}
    for _ in range(2):
        for which in ("new", rev):
            run = subprocess.run([sys.executable, __file__, "--child", which, "--state",
                                  str(state), "--repeat", str(repeat)], check=True,
                                 capture_output=True, text=True)
            for key, t in json.loads(run.stdout.strip().splitlines()[-1]).items():
                best[which, key] = min(best.get((which, key), np.inf), t)
    new = np.load(f"{state}.new.npz")
    old = np.load(f"{state}.{rev.replace('/', '_')}.npz")
    print()
    print(f"| τ | DC | inertia | {rev} [ns/qp] | this tree [ns/qp] | {rev} / this | "
          "largest difference (out_r, out_m, out_nu), relative to the column's largest |")
    print("|---|---|---|---|---|---|---|")
    for tau_name, _, dc_name, _, inertia in CASES:
        key = f"{tau_name}/{dc_name}/{inertia}"
        diffs = []
        for k in ("out_r", "out_m", "out_nu"):
            a, b = new[f"{key}/{k}"], old[f"{key}/{k}"]
            scale = np.abs(b).max(axis=0)
            diffs.append(float(np.max(np.abs(a - b) / np.where(scale == 0, 1.0, scale))))
        t_old, t_new = best[rev, key], best["new", key]
        print(f"| {tau_name} | {dc_name} | {inertia} | {1e9 * t_old / nqp:.0f} | "
              f"{1e9 * t_new / nqp:.0f} | {t_old / t_new:.2f} | "
              + ", ".join(f"{d:.1e}" for d in diffs) + " |", flush=True)


def accept(kw: dict, repeat: int, nqp: int) -> None:
    """The acceptance row: the default residual, CPU time of one thread per quadrature point."""
    opt = kw["opt"]._replace(tau_kind=K.TAU_DIRECT, dc_kind=K.DC_YZB, use_inertia=True)
    numba.set_num_threads(1)
    t = best_time(lambda: K.fluid_residual_into(**{**kw, "opt": opt}), repeat,
                  time.process_time)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    ns = 1e9 * t / nqp
    print("| residual (direct τ, YZβ, conservative inertia), CPU 1 thread | goal | met |")
    print("|---|---|---|")
    print(f"| {ns:.0f} ns per quadrature point | ≤ 150 | {'yes' if ns <= 150 else 'no'} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--elements", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--baseline", help="a git revision whose residual kernel to time too")
    ap.add_argument("--accept", action="store_true", help="only the acceptance row")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--state", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child, args.state, args.repeat)
        return
    fluid, kw = captured_state(args.elements)
    nqp = fluid.nel * fluid.nq
    print(f"{args.elements}² explosion at t = 0.1: {fluid.n_ctrl} control points, {nqp} "
          f"quadrature points; machine {platform.machine()}, Python "
          f"{platform.python_version()}, numba {numba.__version__} "
          f"({numba.threading_layer() if hasattr(numba, 'threading_layer') else '?'} layer); "
          f"load average {os.getloadavg()[0]:.1f} at start")
    print()
    if args.accept:
        accept(kw, args.repeat, nqp)
        print(f"\nload average {os.getloadavg()[0]:.1f} at the end")
        return
    print("| kernel | τ | DC | CPU 1 thr. [ms] | wall 1 thr. [ms] | wall 2 thr. [ms] | "
          "CPU ns per quadrature point |")
    print("|---|---|---|---|---|---|---|")
    for tau_name, tau, dc_name, dc in OPTIONS:
        call_kw = {**kw, "opt": kw["opt"]._replace(tau_kind=tau, dc_kind=dc)}
        t = timings(lambda c=call_kw: K.fluid_residual_into(**c), args.repeat)
        print(f"| fluid_residual_into | {tau_name} | {dc_name} | {1e3 * t[0]:.2f} | "
              f"{1e3 * t[1]:.2f} | {1e3 * t[2]:.2f} | {1e9 * t[0] / nqp:.0f} |", flush=True)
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
        alternating(args.baseline, kw, args.repeat, nqp)
    print(f"\nload average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
