"""The run driver: build a scene's parts, step them, write outputs, stop cleanly on failure.

Flow of one step (see ``docs/architecture.md``): choose Δt (fixed, or the safety factor times the
smallest stable limit, the governing one logged), ``integrator.step(system, t, Δt)`` (predictor,
corrector passes calling ``system.evaluate``, ``system.accept_step``), ``system.check`` (the first
non-finite or non-physical value stops the run with step, time, place and the stable Δt; every
``check_every`` steps, and always at the last step and before a checkpoint), then the outputs
that are due, then the ``on_step`` callback.

How a run ends, and what it leaves (``run.json``'s ``status``): ``done``; ``unstable`` (with
``failure.txt``); ``interrupted`` by SIGINT or SIGTERM (a final checkpoint, and the command that
resumes it); ``error`` (a full disk, a read-only directory, a bug: ``failure.txt`` says what).
"""

from __future__ import annotations

import json
import logging
import shutil
import signal
import time as wallclock
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from .blocks import DtLimit
from .config import holds_default, to_mapping
from .consistency import check_steps
from .errors import (
    BlastFSIError,
    CheckpointError,
    InstabilityError,
    OutputError,
    RunDirectoryError,
    RunInterrupted,
    SceneError,
    one_line,
)
from .fields_output import FieldWriter
from .integrator import GeneralizedAlpha, NonFiniteIncrement
from .interfaces import BackgroundSolver, ForegroundSolid, System
from .levels import StepLevels
from .memory import peak_rss_mib
from .numba_cache import cache_dir as numba_cache_dir
from .numba_cache import cache_is_cold
from .outputs import (
    SeriesWriter,
    export_csv,
    latest_checkpoint,
    read_checkpoint,
    read_checkpoint_run_record,
    read_checkpoint_series,
    write_checkpoint,
    write_json,
)
from .registry import Registry, get_registry
from .rundir import (
    claim,
    release_space,
    remove_stale_temporaries,
    require_space,
    reserve_space,
    restart_differences,
)
from .scene import LimitsConfig, OutputConfig, Scene, TimeConfig
from .series import SeriesTable
from .signals import Interrupted, StopOnSignal
from .system import UncoupledSystem

log = logging.getLogger(__name__)

_compilation_announced = False


def _announce_compilation() -> None:
    """Say once per process, when numba's cache is cold, that the first steps compile kernels
    (measured: docs/benchmarks/step_overhead.md), so a silent first minute is not taken for a
    hang."""
    global _compilation_announced
    if _compilation_announced:
        return
    _compilation_announced = True
    if cache_is_cold():
        log.warning("compiling the numerical kernels: the first run of this installation "
                    "takes about 2.5 minutes longer (the README demo on 2 cores, measured); later "
                    "runs load them from the cache (%s)", numba_cache_dir())


def integrator_for(time: TimeConfig) -> GeneralizedAlpha:
    """The integrator a scene's ``[time]`` asks for; its ``levels`` build every participant."""
    return GeneralizedAlpha(time.rho_inf, time.passes, time.solid_substeps)


def build_background(name: str, config, levels: StepLevels, registry: Registry | None = None,
                     path: str = "background.type") -> BackgroundSolver:
    """The background ``name`` built from ``config`` as a scene builds it: its nested parts (the
    gas) first, through ``registry`` (default: the process registry), for the integrator's
    ``levels``. Also for scripts and tests that compose a system by hand."""
    registry = registry or get_registry()
    return registry.build("background", name, config, levels,
                          registry.build_nested(config, "background"), path=path)


def build_parts(scene: Scene, registry: Registry | None = None):
    """Build (background, {body name: solid}, system) for a scene, every participant for the
    levels of the scene's integrator (:func:`integrator_for`)."""
    registry = registry or get_registry()
    levels = integrator_for(scene.time).levels
    background = None
    if scene.background is not None:
        background = build_background(scene.background.type, scene.background.config, levels,
                                      registry)
    solids: dict[str, ForegroundSolid] = {}
    for i, body in enumerate(scene.bodies):
        material = registry.build("material", body.material.type, body.material.config,
                                  path=f"bodies[{i}].material.type")
        damage = None
        if body.damage is not None:
            damage = registry.build("damage", body.damage.type, body.damage.config,
                                    path=f"bodies[{i}].damage.type")
        solid = registry.build("solid", body.solid.type, body.solid.config, material, damage,
                               levels, path=f"bodies[{i}].solid.type")
        solid.block.name = body.name
        solids[body.name] = solid
    if scene.coupling is not None:
        coupling = registry.build("coupling", scene.coupling.type, scene.coupling.config,
                                  levels, path="coupling.type")
        system = coupling.build_system(background, list(solids.values()))
    else:
        system = UncoupledSystem(levels, background, list(solids.values()), list(solids))
    return background, solids, system


def resolved_scene(scene: Scene) -> dict:
    return to_mapping(scene) | {"source": None}


def _as_json(data: dict) -> dict:
    """A resolved scene in the JSON types its run directory and checkpoints hold."""
    return json.loads(json.dumps(data, default=str))


#: free space a field snapshot asks for (a coarse example's is about 0.3 MiB)
FIELDS_SPACE = 4 << 20

#: what ``run.json`` tells a Python user to do with an interrupted run (the CLI gives its command)
PYTHON_RESTART_HINT = "resume it with Simulation(scene, run_dir).resume() and .run()"


class Simulation:
    """A scene being run. Build with a :class:`Scene`; call :meth:`run`.

    ``run_dir`` (default ``scene.output.directory`` or ``runs/<name>``) receives every output;
    ``None`` with ``write=False`` runs in memory only (tests, studies that read results directly).
    A new run needs an empty directory; ``overwrite=True`` removes a previous run's outputs
    first (and nothing else). :meth:`resume` (or :meth:`restore`) continues the run a directory
    holds. ``scene_file`` is copied into the directory as ``scene.toml`` when the run starts.

    ``on_step(sim)`` is called after every accepted step, once the step's outputs are written:
    it may read anything (``sim.t``, ``sim.step_index``, ``sim.dt``, ``sim.series``,
    ``sim.state_dict()``) and must not change the state; an exception it raises ends the run
    (``status: error``). ``sim.series`` holds the series rows in memory (also with
    ``write=False``): the same columns and rows as ``series.h5``.
    """

    def __init__(self, scene: Scene, run_dir=None, write: bool = True,
                 registry: Registry | None = None, *, overwrite: bool = False,
                 scene_file=None, on_step: Callable[[Simulation], None] | None = None):
        _announce_compilation()
        background, solids, system = build_parts(scene, registry)
        self._setup(integrator_for(scene.time), system, scene.time, scene.output, scene.name,
                    run_dir, write, background, solids, resolved_scene(scene))
        self.scene, self.limits = scene, scene.limits
        self.overwrite, self.scene_file, self.on_step = overwrite, scene_file, on_step

    @classmethod
    def for_system(cls, system: System, time: TimeConfig, output: OutputConfig | None = None,
                   name: str = "system", run_dir=None, write: bool = True, *,
                   overwrite: bool = False,
                   on_step: Callable[[Simulation], None] | None = None) -> Simulation:
        """Drive an already built :class:`System` (ODE verification, custom compositions) with
        the integrator of ``time`` (:func:`integrator_for`; build its participants with that
        integrator's ``levels``)."""
        sim = cls.__new__(cls)
        sim._setup(integrator_for(time), system, time, output or OutputConfig(), name, run_dir,
                   write, None, {},
                   {"name": name})
        sim.scene, sim.limits = None, LimitsConfig()
        sim.overwrite, sim.scene_file, sim.on_step = overwrite, None, on_step
        return sim

    def _setup(self, integrator, system, time, output, name, run_dir, write, background, solids,
               resolved):
        self.integrator, self.system = integrator, system
        self.background, self.solids = background, solids
        self.time_config, self.output_config, self.resolved = time, output, _as_json(resolved)
        self.t = 0.0
        self.step_index = 0
        self.dt = 0.0  # the step taken last (none yet)
        self.dt_limit: DtLimit | None = None
        self.write = write
        self.run_dir = None
        if write:
            self.run_dir = Path(run_dir or output.directory or Path("runs") / name)
            try:
                self.run_dir.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise OutputError(f"cannot create the run directory {self.run_dir}: "
                                  f"{err.strerror}") from None
        self.series_table = SeriesTable()
        self.restart_hint = PYTHON_RESTART_HINT
        self._resumed = self._claimed = False
        self._series: SeriesWriter | None = None
        self._fields: FieldWriter | None = None
        self._field_times = sorted(set(output.fields_at))
        self._probe_points = (np.array([p.point for p in output.probes], float)
                              if output.probes else None)
        self._probe_fields = {p.name: p.field for p in output.probes}
        self.wall_time = 0.0  # seconds stepped, over every segment of a restarted run
        self._earlier_peak_rss_mib = 0.0  # the peak memory of the segments before a restart
        self._segment_start: float | None = None
        self._earlier_segments = 0  # the segments before a restart
        self._segment_first_step = 0
        self._last_series_step = self._last_fields_step = -1
        self._last_checkpoint_step = self._checked_step = 0
        self._last_checkpoint_wall = 0.0

    @property
    def series(self) -> dict[str, np.ndarray]:
        """The series rows so far, column by column (read-only views)."""
        return self.series_table.as_dict()

    # -- state --------------------------------------------------------------------------------

    def state_dict(self) -> dict:
        return self.system.state_dict()

    def checkpoint(self, path=None) -> Path:
        """Write the state (checked first), the series so far and the run record."""
        self._check_now()
        path = path or (self.run_dir / "checkpoints" / f"ckpt_{self.step_index:08d}.h5")
        state, series = self.state_dict(), self.series
        size = sum(getattr(v, "nbytes", 0) for part in (state, series) for v in part.values())
        require_space(Path(path).parent if Path(path).parent.exists() else self.run_dir,
                      size, f"checkpoint {Path(path).name}")
        written = write_checkpoint(path, state, self.step_index, self.t,
                                   json.dumps(self.resolved), self.run_record(), series)
        self._last_checkpoint_step = self.step_index
        self._last_checkpoint_wall = wallclock.perf_counter()
        return written

    def resume(self, allow_safe_changes: bool = False) -> bool:
        """Continue the run in the run directory: from its newest checkpoint (True), or from the
        start when it stopped before its first one (False; its outputs are then replaced)."""
        if latest_checkpoint(self.run_dir) is not None:
            self.restore(allow_safe_changes=allow_safe_changes)
            return True
        try:
            stored = json.loads((self.run_dir / "resolved.json").read_text())
        except (OSError, ValueError):
            stored = None
        if stored is not None:
            self._refuse_changes(stored, self.run_dir / "resolved.json", allow_safe_changes)
        log.warning("no checkpoint in %s: the run starts again from step 0", self.run_dir)
        self.overwrite = True
        return False

    def restore(self, path=None, allow_safe_changes: bool = False) -> None:
        """Load a checkpoint (the newest in the run directory by default) to resume from it.
        The checkpoint's scene must be this one but for what a restart may change
        (:mod:`.rundir`); ``allow_safe_changes`` admits :data:`.rundir.SAFE_CHANGES` too."""
        if path is None:
            path = latest_checkpoint(self.run_dir)
            if path is None:
                raise SceneError("", f"no checkpoint in {self.run_dir / 'checkpoints'}")
        state, step, t, scene_json = read_checkpoint(path)
        self._refuse_changes(json.loads(scene_json), path, allow_safe_changes)
        series = read_checkpoint_series(path)
        if series is None:
            raise CheckpointError(f"{path} predates the series in checkpoints, so its run cannot "
                                  "resume exactly; start it again with --overwrite")
        record = read_checkpoint_run_record(path)
        self.wall_time = float(record.get("wall_time_s", 0.0))
        self._earlier_peak_rss_mib = float(record.get("peak_rss_mib", 0.0))
        self._earlier_segments = int(record.get("segments", 0))
        self._segment_first_step = step
        self.system.load_state_dict(state)
        self.step_index, self.t = step, t
        self.series_table = SeriesTable.from_columns(series)
        self.dt = self.series_table.last("dt", 0.0)
        self._last_series_step = self._last_fields_step = step
        self._last_checkpoint_step = self._checked_step = step
        self._field_times = [ft for ft in self._field_times if ft > t]
        self._resumed = True
        log.info("restarted from %s at step %d, t = %.6g s", path, step, t)

    def _refuse_changes(self, stored: dict, source, allow_safe_changes: bool) -> None:
        changed = restart_differences(stored, self.resolved, allow_safe_changes,
                                      partial(holds_default, self.scene))
        if changed:
            raise RunDirectoryError(
                f"cannot restart: the scene differs from the one {source} ran in "
                f"{', '.join(changed)}; only output settings, time.end, time.max_steps and "
                "limits may change (start a new run with --overwrite or another -o)")

    # -- stepping -----------------------------------------------------------------------------

    def choose_dt(self) -> float:
        limits = self.system.stable_dt()
        previous = self.dt_limit
        self.dt_limit = min(limits) if limits else None
        if self.dt_limit is not None and (previous is None
                                          or previous.reason != self.dt_limit.reason):
            log.info("step %d: the stable time step is set by %s (%.3g s)", self.step_index,
                     self.dt_limit.reason, self.dt_limit.dt)
        if (self.time_config.dt is not None and self.dt_limit is not None
                and self.time_config.dt > self.dt_limit.dt and previous is None):
            log.warning("the fixed dt %.3g s exceeds the stable estimate %.3g s (%s)",
                        self.time_config.dt, self.dt_limit.dt, self.dt_limit.reason)
        if self.time_config.dt is not None:
            dt = self.time_config.dt
        else:
            if self.dt_limit is None or not np.isfinite(self.dt_limit.dt):
                raise SceneError("time.dt", "no stable-dt estimate is available; set a fixed dt")
            dt = self.time_config.safety * self.dt_limit.dt
        remaining = self.time_config.end - self.t
        return min(dt, remaining)

    def advance(self) -> float:
        """Take one step; returns the Δt used."""
        dt = self.choose_dt()
        if not (dt > 0 and np.isfinite(dt)):
            raise InstabilityError("the time step collapsed", step=self.step_index, time=self.t,
                                   dt=dt, stable_dt=self.dt_limit.dt if self.dt_limit else None)
        try:
            self.integrator.step(self.system, self.t, dt)
            self.step_index += 1
            self.t += dt
            self.dt = dt
            if self.step_index % self.time_config.check_every == 0 or self.done():
                self._check_now()
        except NonFiniteIncrement as bad:
            # the participants' checks locate the first bad value; the pass is the context
            try:
                self.system.check(self.step_index + 1, self.t + dt, dt)
            except InstabilityError as err:
                err = InstabilityError(f"{err.what} (first in corrector pass {bad.pass_index})",
                                       step=err.step, time=err.time, where=err.where,
                                       stable_dt=err.stable_dt, dt=err.dt, hint=err.hint)
                raise self.system.explain_instability(err, dt) from None
            raise InstabilityError(str(bad), step=self.step_index + 1, time=self.t + dt,
                                   dt=dt) from None
        except InstabilityError as err:
            raise self.system.explain_instability(err, dt) from None
        return dt

    def _check_now(self) -> None:
        """Check the current state for admissibility, once per step."""
        if self._checked_step != self.step_index:
            self.system.check(self.step_index, self.t, self.dt)
            self._checked_step = self.step_index

    def done(self) -> bool:
        end = self.time_config
        if end.max_steps is not None and self.step_index >= end.max_steps:
            return True
        return self.t >= end.end * (1 - 1e-12)

    def series_row(self) -> dict[str, float]:
        """The series columns now: ``dt`` is the step taken to this row (0 at step 0),
        ``dt_stable`` the stable-step estimate that step was chosen from (at step 0: at the
        initial state; NaN for a system that gives none)."""
        limit = self.dt_limit
        if limit is None and self.step_index == 0:
            limits = self.system.stable_dt()
            limit = min(limits) if limits else None
        row = {"step": float(self.step_index), "time": self.t, "dt": self.dt,
               "dt_stable": float(limit.dt) if limit else np.nan}
        if self._probe_points is not None:
            for probe, point in zip(self.output_config.probes, self._probe_points):
                row[probe.name] = float(self.background.probe(probe.field, point[None])[0])
        row.update(self.system.integrals())
        return row

    # -- the loop -----------------------------------------------------------------------------

    def run(self, progress: bool = False, handle_signals: bool = True) -> Simulation:
        """Run to the end time; every output written before a failure is kept.

        With ``handle_signals`` (and in the main thread) the first SIGINT or SIGTERM stops the
        run at the end of its step with a final checkpoint and raises :class:`RunInterrupted`;
        a second one stops it at once (:class:`RunInterrupted` too, without a final checkpoint).
        """
        self._refuse_endless()
        with StopOnSignal(handle_signals) as stop:  # from the start: a signal while opening
            self._run(stop, progress)                # the outputs is one at a step's end
        return self

    def _refuse_endless(self) -> None:
        """Refuse a run of more than ``limits.max_steps`` steps before it writes anything: an
        automatic dt is counted here, from the built parts' first stable step (the scene alone
        cannot count it; ``end = 1e30`` would run for ever)."""
        stable = None
        if self.time_config.dt is None:
            limits = self.system.stable_dt()
            stable = min(limits).dt if limits else None
        check_steps(self.time_config, self.limits, stable)

    def _run(self, stop: StopOnSignal, progress: bool) -> None:
        out = self.output_config
        handler = self._open_outputs()
        bar = _progress(self.time_config.end, self.t, progress, out.progress_every)
        self._segment_start = self._last_checkpoint_wall = wallclock.perf_counter()
        status, failure = "error", None
        try:
            if self.step_index == 0 and stop.signum is None:
                self._write_due(force_fields=True)
            while not self.done() and stop.signum is None:
                dt = self.advance()
                bar.update(dt)
                if bar.enabled:
                    bar.set_postfix_str(f"step {self.step_index}, dt {dt:.3g} s" + (
                        f" ({self.dt_limit.reason})" if self.dt_limit else ""))
                self._write_due()
                if self.on_step is not None:
                    self.on_step(self)
            if stop.signum is None:
                self._write_due(force_fields=True, final=True)
                status = "done"
            else:
                if self.write and self.step_index > self._last_checkpoint_step:
                    self.checkpoint()
                status = "interrupted"
                failure = RunInterrupted(self._interrupted_message(stop.signum), stop.signum)
        except InstabilityError as err:
            status, failure = "unstable", err
            raise
        except KeyboardInterrupt as err:  # a second signal, or signals left to the caller
            status = "interrupted"
            signum = err.signum if isinstance(err, Interrupted) else signal.SIGINT
            failure = RunInterrupted(self._interrupted_message(signum), signum)
            raise failure from None
        except BlastFSIError as err:
            failure = err
            raise
        except OSError as err:  # outside a checkpoint: the series, fields or log
            failure = OutputError(f"cannot write the outputs of {self.run_dir}: {one_line(err)}")
            raise failure from None
        except Exception as err:
            failure = err
            raise
        finally:
            self.wall_time = self._elapsed()
            self._segment_start = None
            bar.close()
            failure = self._finish(status, failure, handler) or failure
        if failure is not None:
            raise failure

    def _interrupted_message(self, signum: int) -> str:
        name = signal.Signals(signum).name
        at = f"step {self.step_index}, t = {self.t:.6g} s"
        if not self.write:
            return f"interrupted by {name} at {at}"
        if self._last_checkpoint_step == self.step_index:
            saved = "checkpoint written" if self.step_index else "before its first step"
            return f"interrupted by {name} at {at}, {saved}; {self.restart_hint}"
        return (f"interrupted by {name} at {at} before a final checkpoint; it resumes from "
                f"step {self._last_checkpoint_step}: {self.restart_hint}")

    def _elapsed(self) -> float:
        """Wall time stepped so far, the running segment included."""
        running = (wallclock.perf_counter() - self._segment_start
                   if self._segment_start is not None else 0.0)
        return self.wall_time + running

    def run_record(self) -> dict:
        """Wall time and peak memory over every segment of the run (a restarted run's segments
        each ran in their own process: the peak is the largest of theirs)."""
        return {"wall_time_s": self._elapsed(), "segments": self._segments(),
                "peak_rss_mib": max(peak_rss_mib(), self._earlier_peak_rss_mib)}

    def _segments(self) -> int:
        """Segments of the run: a resumed one that takes no step (a finished run adopted by a
        study, or resumed at its end) is not a new segment."""
        stepped = self.step_index > self._segment_first_step
        return max(1, self._earlier_segments + stepped)

    def _write_run_record(self, status: str, message: str = "") -> None:
        """``run.json``: how the run ended, its steps, wall time and peak memory (this process's
        peak RSS: the run's, for a process that ran only it, as ``blastfsi run`` does), summed
        and maximised over the segments of a restarted run."""
        write_json(self.run_dir / "run.json", {
            "status": status, "steps": self.step_index, "t": self.t, "message": message,
            **self.run_record()})

    def claim_run_dir(self) -> None:
        """Make the run directory this run's (:func:`.rundir.claim`; :meth:`run` does it if no
        one did before), and copy the scene file into it."""
        if self._claimed:
            return
        try:
            claim(self.run_dir, self.overwrite)
            if self.scene_file is not None:
                shutil.copyfile(self.scene_file, self.run_dir / "scene.toml")
        except OSError as err:
            raise OutputError(f"cannot prepare the run directory {self.run_dir}: "
                              f"{one_line(err)}") from None
        self._claimed = True

    def _open_outputs(self):
        """Claim the run directory (or clean it up for a resumed run), then open the series,
        fields and log; ``run.json`` says ``running`` from here on."""
        if not self.write:
            return None
        try:
            if self._resumed:
                for path in remove_stale_temporaries(self.run_dir):
                    log.info("removed %s, left by an earlier segment", path)
                for stale in ("failure.txt", "series.csv"):  # series.csv is exported at the end
                    (self.run_dir / stale).unlink(missing_ok=True)
            else:
                self.claim_run_dir()
            reserve_space(self.run_dir)
            write_json(self.run_dir / "resolved.json", self.resolved)
            self._write_run_record("running")
            self._series = SeriesWriter(self.run_dir / "series.h5", self.series_table,
                                        self._probe_fields)
            if self.output_config.fields:
                self._fields = FieldWriter(self.run_dir, suffix=f"_from{self.step_index}"
                                           if self._resumed else "")
            handler = _QuietFileHandler(self.run_dir / "log.txt")
        except RunDirectoryError:
            raise
        except OSError as err:
            self._finish("error", err, None)
            raise OutputError(f"cannot write the outputs of {self.run_dir}: "
                              f"{one_line(err)}") from None
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        logging.getLogger("blastfsi").addHandler(handler)
        return handler

    def _finish(self, status: str, failure: BaseException | None, handler
                ) -> OutputError | None:
        """Close the outputs and write the final records, whatever failed before: the space
        reserved at the start is given back first, so ``run.json`` and ``failure.txt`` fit on
        a disk the run filled. A record that cannot be written is logged, never raised over
        the failure that ended the run; outputs that cannot be closed turn a run that was
        otherwise done into an error, returned."""
        if failure is not None and not isinstance(failure, RunInterrupted):
            log.error("run stopped: %s", failure)
        if handler is not None:
            logging.getLogger("blastfsi").removeHandler(handler)
            handler.close()
        if not self.write:
            return None
        release_space(self.run_dir)
        late = None
        for closer in (self._series, self._fields):
            try:
                if closer is not None:
                    closer.close()
            except (OSError, BlastFSIError) as err:
                log.error("%s: %s", self.run_dir, err)
                if failure is None and late is None:
                    late = OutputError(f"cannot write the outputs of {self.run_dir}: "
                                       f"{one_line(err)}")
        failure, status = (late, "error") if late is not None else (failure, status)
        message = "" if failure is None else one_line(failure)
        steps = [lambda: self._write_run_record(status, message)]
        if failure is not None and status != "interrupted":
            steps.append(lambda: (self.run_dir / "failure.txt").write_text(
                f"{type(failure).__name__}: {message}\n"))
        if self._series is not None:
            steps.append(lambda: export_csv(self.run_dir))
        self._series = self._fields = None
        for step in steps:
            try:
                step()
            except (OSError, BlastFSIError) as err:
                log.error("%s: %s", self.run_dir, err)
        return late

    def _write_due(self, force_fields: bool = False, final: bool = False) -> None:
        out = self.output_config
        if (final or self.step_index % out.series_every == 0) and \
                self._last_series_step != self.step_index:
            self.series_table.append(self.series_row())
            self._last_series_step = self.step_index
            if self._series is not None:
                require_space(self.run_dir, 8 * len(self.series_table.columns), "the series")
                self._series.sync()
        if not self.write:
            return
        fields_due = force_fields
        while self._field_times and self.t >= self._field_times[0] * (1 - 1e-12):
            self._field_times.pop(0)
            fields_due = True
        if fields_due and self._fields is not None and self._last_fields_step != self.step_index:
            require_space(self.run_dir, FIELDS_SPACE, "the fields")
            self._fields.write(self.step_index, self.t, self.background, self.solids)
            self._last_fields_step = self.step_index
        if self.step_index > 0 and self._last_checkpoint_step != self.step_index and (
                final or (out.checkpoint_every and self.step_index % out.checkpoint_every == 0)
                or (out.checkpoint_wall is not None and wallclock.perf_counter()
                    - self._last_checkpoint_wall >= out.checkpoint_wall)):
            self.checkpoint()


class _QuietFileHandler(logging.FileHandler):
    """The run's log file: a record that cannot be written (a full disk) is dropped, not
    reported with a traceback on stderr."""

    def handleError(self, record):
        pass


class _NoBar:
    enabled = False

    def update(self, _):
        pass

    def set_postfix_str(self, _):
        pass

    def close(self):
        pass


def _progress(total: float, start: float, enabled: bool, mininterval: float):
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    bar = tqdm(total=total, initial=start, unit="s", unit_scale=True, mininterval=mininterval,
               bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} s [{elapsed}<{remaining}]{postfix}")
    bar.enabled = True
    return bar

