"""The run driver: build a scene's parts, step them, write outputs, stop cleanly on failure.

Flow of one step (see ``docs/architecture.md``): choose Δt (fixed, or the safety factor times the
smallest stable limit, the governing one logged), ``integrator.step(system, t, Δt)`` (predictor,
corrector passes calling ``system.evaluate``, ``system.accept_step``), ``system.check`` (the first
non-finite or non-physical value stops the run with step, time, place and the stable Δt), then
the outputs that are due.
"""

from __future__ import annotations

import json
import logging
import time as wallclock
from pathlib import Path

import numpy as np

from .blocks import DtLimit
from .config import to_mapping
from .errors import BlastFSIError, InstabilityError, SceneError
from .fields_output import FieldWriter
from .integrator import GeneralizedAlpha, NonFiniteIncrement
from .interfaces import ForegroundSolid, System
from .memory import peak_rss_mib
from .outputs import (
    SeriesWriter,
    latest_checkpoint,
    read_checkpoint,
    read_checkpoint_run_record,
    write_checkpoint,
    write_json,
)
from .registry import Registry, get_registry
from .scene import OutputConfig, Scene, TimeConfig
from .system import UncoupledSystem

log = logging.getLogger(__name__)


def build_parts(scene: Scene, registry: Registry | None = None):
    """Build (background, {body name: solid}, system) for a scene."""
    registry = registry or get_registry()
    background = None
    if scene.background is not None:
        background = registry.build("background", scene.background.type, scene.background.config,
                                    scene.time, path="background.type")
    solids: dict[str, ForegroundSolid] = {}
    for i, body in enumerate(scene.bodies):
        material = registry.build("material", body.material.type, body.material.config,
                                  path=f"bodies[{i}].material.type")
        damage = None
        if body.damage is not None:
            damage = registry.build("damage", body.damage.type, body.damage.config,
                                    path=f"bodies[{i}].damage.type")
        solid = registry.build("solid", body.solid.type, body.solid.config, material, damage,
                               scene.time, path=f"bodies[{i}].solid.type")
        solid.block.name = body.name
        solids[body.name] = solid
    if scene.coupling is not None:
        coupling = registry.build("coupling", scene.coupling.type, scene.coupling.config,
                                  scene.time, path="coupling.type")
        system = coupling.build_system(background, list(solids.values()))
    else:
        system = UncoupledSystem(background, list(solids.values()), list(solids),
                                 rho_inf=scene.time.rho_inf)
    return background, solids, system


def resolved_scene(scene: Scene) -> dict:
    return to_mapping(scene) | {"source": None}


class Simulation:
    """A scene being run. Build with a :class:`Scene`; call :meth:`run`.

    ``run_dir`` (default ``scene.output.directory`` or ``runs/<name>``) receives every output;
    ``None`` with ``write=False`` runs in memory only (tests, studies that read results directly).
    """

    def __init__(self, scene: Scene, run_dir=None, write: bool = True,
                 registry: Registry | None = None):
        background, solids, system = build_parts(scene, registry)
        self._setup(system, scene.time, scene.output, scene.name, run_dir, write,
                    background, solids, resolved_scene(scene))
        self.scene = scene

    @classmethod
    def for_system(cls, system: System, time: TimeConfig, output: OutputConfig | None = None,
                   name: str = "system", run_dir=None, write: bool = True) -> Simulation:
        """Drive an already built :class:`System` (ODE verification, custom compositions)."""
        sim = cls.__new__(cls)
        sim._setup(system, time, output or OutputConfig(), name, run_dir, write, None, {},
                   {"name": name})
        sim.scene = None
        return sim

    def _setup(self, system, time, output, name, run_dir, write, background, solids, resolved):
        self.system, self.background, self.solids = system, background, solids
        self.time_config, self.output_config, self.resolved = time, output, resolved
        self.integrator = GeneralizedAlpha(time.rho_inf, time.passes)
        self.t = 0.0
        self.step_index = 0
        self.dt_limit: DtLimit | None = None
        self.write = write
        self.run_dir = None
        if write:
            self.run_dir = Path(run_dir or output.directory or Path("runs") / name)
            self.run_dir.mkdir(parents=True, exist_ok=True)
        self._series: SeriesWriter | None = None
        self._fields: FieldWriter | None = None
        self._field_times = sorted(set(output.fields_at))
        self._probe_points = (np.array([p.point for p in output.probes], float)
                              if output.probes else None)
        self.wall_time = 0.0  # seconds stepped, over every segment of a restarted run
        self._earlier_peak_rss_mib = 0.0  # the peak memory of the segments before a restart
        self._segment_start: float | None = None
        self._earlier_segments = 0  # the segments before a restart
        self._segment_first_step = 0
        self._last_series_step = self._last_fields_step = -1

    # -- state --------------------------------------------------------------------------------

    def state_dict(self) -> dict:
        return self.system.state_dict()

    def checkpoint(self, path=None) -> Path:
        path = path or (self.run_dir / "checkpoints" / f"ckpt_{self.step_index:08d}.h5")
        if self._series is not None:
            self._series.flush_h5()
        return write_checkpoint(path, self.state_dict(), self.step_index, self.t,
                                json.dumps(self.resolved, default=str), self.run_record())

    def restore(self, path=None) -> None:
        """Load a checkpoint (the newest in the run directory by default) to resume from it."""
        if path is None:
            path = latest_checkpoint(self.run_dir)
            if path is None:
                raise SceneError("", f"no checkpoint in {self.run_dir / 'checkpoints'}")
        state, step, t, _ = read_checkpoint(path)
        record = read_checkpoint_run_record(path)
        if not record:
            log.warning("%s predates run records: the wall time and peak memory of run.json "
                        "count from this restart only", path)
        self.wall_time = float(record.get("wall_time_s", 0.0))
        self._earlier_peak_rss_mib = float(record.get("peak_rss_mib", 0.0))
        self._earlier_segments = int(record.get("segments", 0))
        self._segment_first_step = step
        self.system.load_state_dict(state)
        self.step_index, self.t = step, t
        self._last_series_step = self._last_fields_step = step
        self._field_times = [ft for ft in self._field_times if ft > t]
        log.info("restarted from %s at step %d, t = %.6g s", path, step, t)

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
            if self.step_index % self.time_config.check_every == 0:
                self.system.check(self.step_index, self.t, dt)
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

    def done(self) -> bool:
        end = self.time_config
        if end.max_steps is not None and self.step_index >= end.max_steps:
            return True
        return self.t >= end.end * (1 - 1e-12)

    def series_row(self) -> dict[str, float]:
        row = {"step": float(self.step_index), "time": self.t,
               "dt": float(self.dt_limit.dt) if self.dt_limit else np.nan}
        if self._probe_points is not None:
            for probe, point in zip(self.output_config.probes, self._probe_points):
                row[probe.name] = float(self.background.probe(probe.field, point[None])[0])
        row.update(self.system.integrals())
        return row

    # -- the loop -----------------------------------------------------------------------------

    def run(self, progress: bool = False) -> Simulation:
        """Run to the end time; every output written before a failure is kept."""
        out = self.output_config
        handler = self._open_outputs()
        bar = _progress(self.time_config.end, self.t, progress, out.progress_every)
        self._segment_start = wallclock.perf_counter()
        status = "error"
        try:
            if self.step_index == 0:
                self._write_due(force_fields=True)
            while not self.done():
                dt = self.advance()
                bar.update(dt)
                if bar.enabled:
                    bar.set_postfix_str(f"step {self.step_index}, dt {dt:.3g} s"
                                        + (f" ({self.dt_limit.reason})" if self.dt_limit else ""))
                self._write_due()
            self._write_due(force_fields=True, final=True)
            status = "done"
        except InstabilityError as err:
            status = "unstable"
            self._record_failure(err)
            raise
        except BlastFSIError as err:
            self._record_failure(err)
            raise
        finally:
            self.wall_time = self._elapsed()
            self._segment_start = None
            bar.close()
            self._close_outputs(handler)
            self._write_run_record(status)
        return self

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

    def _write_run_record(self, status: str) -> None:
        """``run.json``: how the run ended, its steps, wall time and peak memory (this process's
        peak RSS: the run's, for a process that ran only it, as ``blastfsi run`` does), summed
        and maximised over the segments of a restarted run."""
        if self.write:
            write_json(self.run_dir / "run.json", {
                "status": status, "steps": self.step_index, "t": self.t, **self.run_record()})

    def _open_outputs(self):
        if not self.write:
            return None
        resume = self.step_index if self.step_index > 0 else None
        self._series = SeriesWriter(self.run_dir, resume_from_step=resume)
        if self.output_config.fields:
            self._fields = FieldWriter(self.run_dir, suffix=f"_from{self.step_index}"
                                       if resume else "")
        write_json(self.run_dir / "resolved.json", self.resolved)
        handler = logging.FileHandler(self.run_dir / "log.txt")
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        logging.getLogger("blastfsi").addHandler(handler)
        return handler

    def _close_outputs(self, handler) -> None:
        if self._series is not None:
            self._series.close()
        if self._fields is not None:
            self._fields.close()
        if handler is not None:
            logging.getLogger("blastfsi").removeHandler(handler)
            handler.close()

    def _write_due(self, force_fields: bool = False, final: bool = False) -> None:
        if not self.write:
            return
        out = self.output_config
        if (final or self.step_index % out.series_every == 0) and \
                self._last_series_step != self.step_index:
            self._series.append(self.series_row())
            self._last_series_step = self.step_index
        fields_due = force_fields
        while self._field_times and self.t >= self._field_times[0] * (1 - 1e-12):
            self._field_times.pop(0)
            fields_due = True
        if fields_due and self._fields is not None and self._last_fields_step != self.step_index:
            self._fields.write(self.step_index, self.t, self.background, self.solids)
            self._last_fields_step = self.step_index
        if (out.checkpoint_every and self.step_index > 0
                and (self.step_index % out.checkpoint_every == 0 or final)):
            self.checkpoint()

    def _record_failure(self, err: Exception) -> None:
        log.error("run stopped: %s", err)
        if self.write:
            (self.run_dir / "failure.txt").write_text(f"{type(err).__name__}: {err}\n")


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

