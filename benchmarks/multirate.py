"""Multi-rate against single-rate penalty stepping, in one process: QoIs, budget and wall time.

Each case runs twice: single-rate at the scene's step dt (the bodies' stable step), and
multi-rate with ``time.dt = N dt`` and ``time.solid_substeps = N`` (the bodies still step at dt,
the fluid at N dt). Reported per case: wall and CPU time of each and their ratios (with one
numba thread the CPU time is the load-independent one on a shared machine), the bodies' QoIs at
the end (centre-of-mass displacement, momentum, kinetic energy, mass loss where there is damage),
the vibration energy KE − |p|²/2M averaged over the run's last third, and each probe's peak,
with the relative difference, the largest per-step momentum imbalance relative to the budget's
scale, and the largest |Σ m Δv − fsi impulse| relative to the impulse (a free body: round-off in
both).

Cases: ``example:NAME`` (``examples/NAME.toml`` at its coarse level: penalty in every shipped
example), ``budget`` (``tests/coupling/test_momentum_budget.py``'s
blast-loaded free plate, ``blastfsi.tools.scenes.blast_plate_scene``, 300 steps of 40 ns),
``piston`` (``benchmarks/free_piston.py``'s slab into near-vacuum, penalty, level 0, at its
0.4 h_s/c_p step; the fluid's CFL step is only ~3× that, so give it a small N). ``CASE@N``
sets N for one case (default ``--substeps``).

Run: ``python benchmarks/multirate.py [--cases example:chamber_detonation,budget] [--substeps 8]
[--end T] [--out docs/benchmarks/multirate.md]``; without ``--out`` the table is only printed.

``--stability`` instead measures the stable sub-step: a steel plate (``tools.scenes.plate_scene``,
h = 1 mm, launched at 5 m/s into still air; the drag's transient and the plate's internal
modes both excited) for ``--sub-steps`` (default 1200) sub-steps of δ = f × the plate's stable
estimate (``--factors``), single-rate
(N = 1: everything at δ) and with N sub-steps per fluid step (``--stability-substeps``), for
β = 1 … 1e4 (``--betas``). A run is stable
when it ends finite with every point's speed below 2 × its initial 5.1 m/s (the drag only
removes kinetic energy from the plate: a growing mode is the only way above).
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import attrs
import numpy as np

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
from blastfsi.tools.scenes import blast_plate_scene

ROOT = Path(__file__).resolve().parent.parent


def case_scene(case: str, end: float | None) -> Scene:
    if case == "piston":
        sys.path.insert(0, str(ROOT / "benchmarks"))
        from free_piston import CASES, scene

        return scene(CASES["piston"], "penalty", 0, 1e-4, "mid", {})
    if case == "budget":
        return blast_plate_scene({"type": "penalty"}, dt=4e-8, steps=300)
    name = case.split(":", 1)[1]
    overrides = [f"time.end={end!r}", "output.fields_at=[]"] if end is not None else []
    scene = Scene.from_toml(ROOT / "examples" / f"{name}.toml", overrides=overrides)
    if scene.coupling is None or scene.coupling.type not in ("penalty", "damaged_penalty"):
        raise SystemExit(f"{case}: its coupling is not a penalty one")
    return attrs.evolve(scene, output=attrs.evolve(scene.output, fields=False))


def run(scene: Scene, substeps: int) -> dict:
    time_config = scene.time
    if substeps > 1:
        time_config = attrs.evolve(time_config, dt=time_config.dt * substeps,
                                   solid_substeps=substeps)
    sim = Simulation(attrs.evolve(scene, time=time_config), write=False)
    start, cpu = time.perf_counter(), time.process_time()
    sim.run(handle_signals=False)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    series = sim.series
    out = {"wall": wall, "cpu": cpu, "steps": sim.step_index}
    scale = series["budget_momentum_scale"][1:]
    out["imbalance"] = max(np.nanmax(np.abs(series[f"budget_momentum_{a}_step_imbalance"][1:])
                                     / scale) for a in "xy")
    qoi, impulse_error = {}, 0.0
    for body in sim.solids:
        for key in ("com_x", "com_y"):
            column = series[f"{body}_{key}"]
            qoi[f"{body} Δ{key}"] = column[-1] - column[0]
        for key in ("momentum_x", "momentum_y", "kinetic_energy", "mass_loss"):
            if f"{body}_{key}" in series:
                qoi[f"{body} {key}"] = series[f"{body}_{key}"][-1]
        qoi[f"{body} vibration KE, last third (mean)"] = _vibration(series, body, sim)
        # relative to the largest impulse of any axis (a symmetric scene's y impulse is
        # round-off, no scale)
        ref = max(max(np.abs(series[f"{body}_fsi_impulse_{a}"]).max() for a in "xy"), 1e-300)
        for a in "xy":
            change = series[f"{body}_momentum_{a}"] - series[f"{body}_momentum_{a}"][0]
            impulse = series[f"{body}_fsi_impulse_{a}"]
            impulse_error = max(impulse_error, np.abs(change - impulse).max() / ref)
    for probe in scene.output.probes:
        qoi[f"{probe.name} peak"] = float(np.max(series[probe.name]))
    out["qoi"], out["impulse_error"] = qoi, impulse_error
    return out


def _vibration(series, body: str, sim) -> float:
    """The body's kinetic energy less its centre of mass's, KE − |p|²/2M (vibration and
    rotation), averaged over the last third of the run's rows: the measure of a vibration that
    the coupling pumps (docs/benchmarks/multirate.md)."""
    vibration = vibration_series(series, body, sim)
    return float(np.mean(vibration[2 * len(vibration) // 3:]))


def vibration_series(series, body: str, sim) -> np.ndarray:
    """The body's KE − |p|²/2M per series row."""
    mass = float(sim.solids[body].masses.sum())
    p2 = series[f"{body}_momentum_x"] ** 2 + series[f"{body}_momentum_y"] ** 2
    return series[f"{body}_kinetic_energy"] - p2 / (2.0 * mass)


def stability(betas=(1.0, 10.0, 100.0, 1e4), substeps=(1, 4, 16),
              factors=(1.0, 1.5, 2.0), sub_steps=1200) -> str:
    from blastfsi.core.errors import BlastFSIError
    from blastfsi.tools.scenes import plate_scene

    probe = Simulation(plate_scene({"type": "penalty"}), write=False)
    limit = probe.solids["plate"].stable_dt().dt
    lines = [f"Plate's stable estimate δ_s = {limit:.3g} s (0.35 h/c_p); "
             f"{sub_steps} sub-steps of δ = f δ_s each run.", "",
             "| β | N | " + " | ".join(f"f = {f:g}" for f in factors) + " |",
             "|---|---|" + "---|" * len(factors)]
    for beta in betas:
        for n in substeps:
            cells = []
            for f in factors:
                delta = f * limit
                scene = plate_scene({"type": "penalty", "beta": beta}, velocity=(5.0, 1.0),
                                    dt=n * delta, end=sub_steps * delta)
                if n > 1:
                    scene = attrs.evolve(scene, time=attrs.evolve(scene.time, solid_substeps=n))
                sim = Simulation(scene, write=False)
                try:
                    sim.run(handle_signals=False)
                    v = sim.solids["plate"].block.q[1]
                    speed = float(np.sqrt((v * v).sum(axis=1)).max())
                    ok = np.isfinite(speed) and speed < 2 * np.hypot(5.0, 1.0)
                    cells.append(f"stable ({speed:.2f} m/s)" if ok else
                                 f"grows ({speed:.3g} m/s)")
                except BlastFSIError as err:
                    cells.append(f"stops at step {getattr(err, 'step', '?')}")
            lines.append(f"| {beta:g} | {n} | " + " | ".join(cells) + " |")
            print(lines[-1], flush=True)
    return "\n".join(lines)


def resolution(runs, sub_steps=800, delta=6e-8) -> str:
    """Where the sub-steps' growth starts in the ratio fluid element size / body spacing: the
    plate of :func:`stability` (h = 1 mm, launched at (5, 1) m/s, β = 1) under a 40 mm fluid of
    E × E elements, ``sub_steps`` sub-steps of ``delta`` (≈ its stable step), at N sub-steps
    per fluid step; ``runs`` is a sequence of (E, N). Reported: C = c_p N δ / h_f (the
    warning's measure, coupling/multirate.py), the vibration KE − |p|²/2M averaged over the
    run's first and last quarter and their ratio (> 1: a mode grows)."""
    from blastfsi.tools.scenes import plate_scene

    lines = ["| h_f / h_s | E | N | C = c_p Δt / h_f | vibration, 1st quarter [J/m] | "
             "4th quarter [J/m] | 4th / 1st | CPU [s] |", "|---|---|---|---|---|---|---|---|"]
    for elements, n in runs:
        scene = plate_scene({"type": "penalty"}, velocity=(5.0, 1.0), dt=n * delta,
                            end=sub_steps * delta, elements=(elements, elements))
        if n > 1:
            scene = attrs.evolve(scene, time=attrs.evolve(scene.time, solid_substeps=n))
        sim = Simulation(scene, write=False)
        cpu = time.process_time()
        sim.run(handle_signals=False)
        cpu = time.process_time() - cpu
        vibration = vibration_series(sim.series, "plate", sim)[1:]
        quarter = len(vibration) // 4
        first, last = np.mean(vibration[:quarter]), np.mean(vibration[-quarter:])
        plate, h_fluid = sim.solids["plate"], sim.system.background.h_min
        courant = plate.wave_speed() * n * delta / h_fluid
        lines.append(f"| {h_fluid / plate.spacing:.2f} | {elements} | {n} | {courant:.2f} | "
                     f"{first:.2e} | {last:.2e} | "
                     f"{last / first:.2f} | {cpu:.1f} |")
        print(lines[-1], flush=True)
    return "\n".join(lines)


def _floats(text: str) -> tuple[float, ...]:
    return tuple(float(v) for v in text.split(","))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--stability", action="store_true")
    ap.add_argument("--betas", default="1,10,100,1e4", help="--stability: the β swept")
    ap.add_argument("--stability-substeps", default="1,4,16", help="--stability: the N swept")
    ap.add_argument("--factors", default="1,1.5,2", help="--stability: δ / the plate's limit")
    ap.add_argument("--sub-steps", type=int, default=1200, help="--stability: run length")
    ap.add_argument("--resolution", default=None,
                    help="E@N,...: the plate under E x E fluid elements at N sub-steps")
    ap.add_argument("--cases", default="example:chamber_detonation,budget")
    ap.add_argument("--substeps", type=int, default=8)
    ap.add_argument("--end", type=float, default=None, help="end time of the example cases")
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    if args.stability:
        print(stability(_floats(args.betas), tuple(int(n) for n in _floats(
            args.stability_substeps)), _floats(args.factors), args.sub_steps))
        return
    if args.resolution:
        print(resolution([tuple(int(v) for v in spec.split("@"))
                          for spec in args.resolution.split(",")], args.sub_steps))
        return
    lines = ["| case | N | steps single / multi | wall single [s] | wall multi [s] | ratio | "
             "CPU single [s] | CPU multi [s] | CPU ratio | "
             "max step imbalance single / multi | impulse vs Σ m Δv single / multi |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    qoi_lines = ["| case | N | QoI | single-rate | multi-rate | relative difference |",
                 "|---|---|---|---|---|---|"]
    for spec in args.cases.split(","):
        case, _, n = spec.partition("@")
        n = int(n) if n else args.substeps
        scene = case_scene(case, args.end)
        single, multi = run(scene, 1), run(scene, n)
        lines.append(f"| {case} | {n} | {single['steps']} / {multi['steps']} | "
                     f"{single['wall']:.1f} | {multi['wall']:.1f} | "
                     f"{single['wall'] / multi['wall']:.2f} | {single['cpu']:.1f} | "
                     f"{multi['cpu']:.1f} | {single['cpu'] / multi['cpu']:.2f} | "
                     f"{single['imbalance']:.2e} / "
                     f"{multi['imbalance']:.2e} | {single['impulse_error']:.1e} / "
                     f"{multi['impulse_error']:.1e} |")
        for key, value in single["qoi"].items():
            other = multi["qoi"][key]
            rel = abs(other - value) / abs(value) if value != 0 else float("nan")
            qoi_lines.append(f"| {case} | {n} | {key} | {value:.6g} | {other:.6g} | {rel:.2%} |")
        print("\n".join(lines[-1:] + qoi_lines[-len(single['qoi']):]), flush=True)
    command = "python benchmarks/multirate.py " + " ".join(
        f"--{k.replace('_', '-')} {v}" for k, v in vars(args).items()
        if v is not None and k not in ("out", "stability", "resolution", "betas",
                                       "stability_substeps", "factors", "sub_steps"))
    text = "\n".join([
        "# Multi-rate penalty stepping against single-rate", "",
        f"Command: `{command}` (machine: {platform.machine()}, Python "
        f"{platform.python_version()}, NUMBA_NUM_THREADS as set; the 2-core machine shared with "
        "other jobs: wall times are noisy, the ratios are from one process).",
        "Single-rate steps everything at the scene's dt; multi-rate steps the fluid at N dt and "
        "the bodies in N sub-steps of dt (`time.solid_substeps = N`, coupling/multirate.py).", "",
        *lines, "", *qoi_lines, ""])
    print(text)
    if args.out:
        Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
