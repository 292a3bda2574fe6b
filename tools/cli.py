"""The ``blastfsi`` command line: run, check, plugins, plot, docs, study.

The CLI owns the terminal: library code logs; here errors of the project's own types become one
line on stderr, never a traceback. Exit status: 0 done; 1 a study with failed runs; 2 bad input
(a scene, an option, a run directory that holds another run or a restart that changes the
scene); 3 a run that went unstable; 4 outputs that cannot be written (a full disk, a read-only
directory); 128 + the signal for a run stopped by one (130 SIGINT, 143 SIGTERM), after a final
checkpoint, with the command that resumes it. Imports are deferred so that ``blastfsi --help``
starts fast.
"""

from __future__ import annotations

import argparse
import logging
import shlex
import signal
import sys
from pathlib import Path

EXIT_RUNS_FAILED, EXIT_INPUT, EXIT_UNSTABLE, EXIT_OUTPUT = 1, 2, 3, 4
EXIT_SIGNAL_BASE = 128  # + the signal's number, as a shell reports a process it ended


class _Version(argparse.Action):
    """``--version``: imports the package only when asked."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, help="print the version and exit")

    def __call__(self, parser, namespace, values, option_string=None):
        from blastfsi import __version__

        print(f"blastfsi {__version__}")
        parser.exit()


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="blastfsi", description="Immersed FSI under air blast: IGA compressible flow, "
        "peridynamic/RKPM solids, swappable couplings.")
    p.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    p.add_argument("--version", action=_Version)
    sub = p.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run a scene file", description="Run a scene to its end time, "
                         "writing the run directory (series, fields, checkpoints, log).")
    run.add_argument("scene", help="scene file (TOML)")
    _scene_options(run)
    run.add_argument("-o", "--out", help="run directory (default: output.directory or runs/NAME)")
    again = run.add_mutually_exclusive_group()
    again.add_argument("--restart", action="store_true",
                       help="resume the run in the run directory from its newest checkpoint "
                       "(from the start if it stopped before its first)")
    again.add_argument("--overwrite", action="store_true",
                       help="replace the run in the run directory (removes its outputs)")
    run.add_argument("--allow-safe-changes", action="store_true",
                     help="let --restart change time.check_every and name (docs/architecture.md)")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument("--plot", action="store_true", help="write figures at the end")

    chk = sub.add_parser("check", help="validate a scene without running it",
                         description="Build and validate a scene; print a summary.")
    chk.add_argument("scene")
    _scene_options(chk)
    chk.add_argument("--build", action="store_true",
                     help="also build every part (solver, solids, coupling) and report sizes")

    plg = sub.add_parser("plugins", help="list registered plugins and their components",
                         description="List every plugin with its package and version.")
    plg.add_argument("--keys", action="store_true", help="also list each component's config keys")

    plot = sub.add_parser("plot", help="plot one run, or compare several",
                          description="Write PNG figures: of one run into RUN_DIR/figures, or "
                          "of several runs (one curve per run) into --out.")
    plot.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
    plot.add_argument("-o", "--out", help="figure directory (default: RUN_DIR/figures for one "
                      "run, ./figures for several)")

    export = sub.add_parser("export", help="write a run's series.csv from its series.h5",
                            description="Write RUN_DIR/series.csv from RUN_DIR/series.h5 (a "
                            "finished run has it already; a killed one does not).")
    export.add_argument("run_dir", metavar="RUN_DIR")

    docs = sub.add_parser("docs", help="print a documentation page that ships with blastfsi",
                          description="Without PAGE: list the pages and where the docs and the "
                          "example scenes are installed. With PAGE (e.g. study, paraview, "
                          "plugins): print it.")
    docs.add_argument("page", nargs="?", help="page name, e.g. study or verification/fluid")

    study = sub.add_parser("study", help="run a matrix of scene variations (blastfsi docs "
                           "study)",
                           description="Run every point of a study file's matrix, each in its own "
                           "run directory, skipping finished ones; keep DIR/summary.csv and .h5.")
    study.add_argument("study", help="study file (TOML)")
    study.add_argument("--workers", type=int, metavar="N",
                       help="local worker processes (default: the cores)")
    study.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on the Dask cluster at ADDRESS instead (needs blastfsi[dask])")
    study.add_argument("--dry-run", action="store_true", help="list the runs; run nothing")
    study.add_argument("-o", "--out", metavar="DIR", help="study directory (default: runs/NAME)")
    return p


def _scene_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--variant", action="append", default=[], metavar="NAME",
                        help="apply the scene file's [variants.NAME] overrides (repeatable, "
                        "in order; before --set)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override a scene value, e.g. --set coupling.beta=3 (repeatable)")


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    args.as_program = argv is None
    logging.basicConfig(level=[logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)],
                        format="%(levelname)s %(name)s: %(message)s")
    from blastfsi.core.errors import BlastFSIError, InstabilityError, OutputError, RunInterrupted
    from blastfsi.core.signals import Interrupted, raise_interrupted

    signal.signal(signal.SIGTERM, raise_interrupted)  # a SIGTERM before a run starts stepping
    try:
        command = {"run": _run, "check": _check, "plugins": _plugins, "plot": _plot,
                   "docs": _docs, "export": _export, "study": _study}
        return command[args.command](args)
    except RunInterrupted as err:
        print(f"blastfsi: {err}", file=sys.stderr)
        return EXIT_SIGNAL_BASE + err.signum
    except InstabilityError as err:
        print(f"blastfsi: {err}", file=sys.stderr)
        return EXIT_UNSTABLE
    except OutputError as err:
        print(f"blastfsi: {err}", file=sys.stderr)
        return EXIT_OUTPUT
    except BlastFSIError as err:
        print(f"blastfsi: {err}", file=sys.stderr)
        return EXIT_INPUT
    except KeyboardInterrupt as err:
        print("blastfsi: interrupted; outputs written so far are kept", file=sys.stderr)
        return EXIT_SIGNAL_BASE + (err.signum if isinstance(err, Interrupted)
                                   else signal.SIGINT)
    except BrokenPipeError:  # the reader went away (``blastfsi check ... | head``): not an error
        sys.stdout = None  # nothing more to flush into the closed pipe at exit
        return 0
    finally:
        if args.as_program:  # the program exits now, its records written
            _ignore_late_signals()


def _ignore_late_signals() -> None:
    """Once a run's records are written its status is decided: a late SIGINT/SIGTERM could only
    turn it into a traceback or a kill, so the program ignores them from then on."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)


def _run(args) -> int:
    from blastfsi.core.scene import Scene
    from blastfsi.core.simulation import Simulation

    scene = Scene.from_toml(args.scene, args.set, variants=args.variant)
    sim = Simulation(scene, run_dir=args.out, overwrite=args.overwrite, scene_file=args.scene)
    sim.restart_hint = f"resume it with: {_restart_command(args, sim.run_dir)}"
    if args.restart:
        sim.resume(allow_safe_changes=args.allow_safe_changes)
    sim.run(progress=not args.no_progress and sys.stderr.isatty())
    if args.as_program:  # done and recorded: from here on only printing and figures remain,
        _ignore_late_signals()   # and the line below may be the last thing a caller waits for
    record = sim.run_record()
    segments = f" over {record['segments']} segments" if record["segments"] > 1 else ""
    print(f"finished {scene.name}: {sim.step_index} steps to t = {sim.t:.6g} s in "
          f"{record['wall_time_s']:.1f} s{segments}, peak memory {record['peak_rss_mib']:.0f} MiB; "
          f"outputs in {sim.run_dir}")
    if args.plot or scene.output.figures:
        from .plotting import plot_run

        for path in plot_run(sim.run_dir):
            print(f"  figure {path}")
    return 0


def _restart_command(args, run_dir: Path) -> str:
    """The command that resumes this run: the same scene, variants and overrides."""
    words = ["blastfsi", "run", args.scene]
    for name in args.variant:
        words += ["--variant", name]
    for override in args.set:
        words += ["--set", override]
    words += ["-o", str(run_dir), "--restart"]
    return shlex.join(words + (["--allow-safe-changes"] if args.allow_safe_changes else []))


def _export(args) -> int:
    from blastfsi.core.outputs import export_csv

    print(export_csv(args.run_dir))
    return 0


def _check(args) -> int:
    for line in check_scene(args.scene, args.set, args.variant, build=args.build):
        print(line)
    return 0


def check_scene(path, overrides=(), variants=(), build: bool = False) -> list[str]:
    """What ``blastfsi check`` does: read and validate the scene whole (every table through its
    config, regions, bodies and probes against the domain, output times, sizes against
    ``[limits]``); with ``build`` also build every part. Returns the summary lines; bad input
    raises a :class:`~.errors.BlastFSIError` naming the key."""
    from blastfsi.core.consistency import estimated_parts
    from blastfsi.core.scene import Scene

    scene = Scene.from_toml(path, overrides, variants=variants)
    lines = [f"scene {scene.name!r} is valid"]
    if scene.variants:
        lines.append(f"  variants: {', '.join(scene.variants)}")
    if scene.background is not None:
        lines.append(f"  background: {scene.background.type}")
    for body in scene.bodies:
        damage = f", damage {body.damage.type}" if body.damage else ""
        lines.append(f"  body {body.name!r}: solid {body.solid.type}, "
                     f"material {body.material.type}{damage}")
    if scene.coupling is not None:
        lines.append(f"  coupling: {scene.coupling.type}")
    t = scene.time
    dt = f"dt = {t.dt:g} s" if t.dt else f"automatic dt (safety {t.safety:g})"
    lines.append(f"  time: end {t.end:g} s, {dt}, rho_inf {t.rho_inf:g}, {t.passes} passes")
    sizes = estimated_parts(scene)
    if sizes:
        lines.append(f"  estimated memory: {sum(b for _, b in sizes) / 2**20:.0f} MiB")
    if build:
        from blastfsi.core.consistency import check_steps
        from blastfsi.core.simulation import build_parts

        background, solids, system = build_parts(scene)
        for block in system.blocks:
            lines.append(f"  block {block.name!r}: order {block.order}, shape {block.shape}")
        limits = system.stable_dt()
        if limits:
            lim = min(limits)
            lines.append(f"  stable dt {lim.dt:.3g} s ({lim.reason})")
            check_steps(t, scene.limits, lim.dt)  # an automatic dt's steps are known only now
    return lines


def _plugins(args) -> int:
    from blastfsi.core.config import field_doc
    from blastfsi.core.registry import KIND_HOOKS, get_registry

    reg = get_registry()
    print("plugins:")
    for info in reg.plugins:
        print(f"  {info.name:<14} {info.distribution} {info.version}  ({info.module})")
    for name, err in reg.failed.items():
        print(f"  {name:<14} FAILED TO LOAD: {err}")
    for kind in KIND_HOOKS:
        comps = reg.components(kind)
        if not comps:
            continue
        print(f"{kind}:")
        for comp in comps:
            owner = reg.owner(kind, comp.name)
            print(f"  {comp.name:<18} {comp.summary}  [{owner.distribution if owner else '?'}]")
            if args.keys:
                for name, tp, default, doc in field_doc(comp.config):
                    print(f"      {name} ({tp}) = {default!r}  {doc}")
    return 0


def _plot(args) -> int:
    from blastfsi.core.errors import SceneError

    from .plotting import plot_runs

    run_dirs = [Path(d) for d in args.run_dirs]
    for run_dir in run_dirs:
        if not (run_dir / "series.h5").exists():
            raise SceneError("run_dir", "not a run directory (no series.h5)", value=str(run_dir))
    if args.out:
        out = Path(args.out)
    else:
        out = run_dirs[0] / "figures" if len(run_dirs) == 1 else Path("figures")
    for path in plot_runs(run_dirs, out):
        print(path)
    return 0


def _docs(args) -> int:
    from blastfsi.core.shipped import doc_page, doc_pages, shipped

    if args.page:
        print(doc_page(args.page).read_text(encoding="utf-8"))
        return 0
    print(f"documentation: {shipped('docs')}")
    print(f"example scenes: {shipped('examples')}")
    for name in doc_pages():
        print(f"  {name}")
    return 0


def _study(args) -> int:
    from .study import load_study, plan, run_study
    from .study.driver import result_line

    study = load_study(args.study)
    out = Path(args.out or Path("runs") / study.name)
    if args.dry_run:
        print(f"study {study.name!r}: {len(study.points)} runs of {study.scene_path} in {out}")
        for item in plan(study, out):
            task = item.task
            options = [*(f"--variant {shlex.quote(v)}" for v in task.variants),
                       *(f"--set {shlex.quote(o)}" for o in task.overrides)]
            print(f"  {task.slug}  [{item.state}]  {' '.join(options)}")
        return 0
    summary = run_study(study, out, workers=args.workers, scheduler=args.scheduler,
                        on_result=lambda record, k, n: print(result_line(record, k, n),
                                                             flush=True))
    failed = summary.failed()
    print(f"{len(study.points)} runs, {len(failed)} failed; summary in {out / 'summary.csv'}")
    return EXIT_RUNS_FAILED if failed else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
