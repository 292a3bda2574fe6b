"""One study run in its own directory, safe to repeat: after a crash, a kill or a redone task.

The run directory is a ``blastfsi run`` directory (scene copy, resolved.json, series, fields,
checkpoints) plus ``done.json``, written last by temporary file and rename: a directory with it is
finished and never run again. Without it the run resumes from its newest checkpoint when its
``resolved.json`` matches the scene, else it starts over in a clean directory. A lock file
beside the directory keeps two processes (a task Dask redid while the first still ran) apart.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import logging
import os
import shutil
import socket
import sys
import time
from pathlib import Path

import attrs

from blastfsi.core.errors import (
    CheckpointError,
    InstabilityError,
    PluginError,
    RunInterrupted,
    SceneError,
    TimeStepError,
)
from blastfsi.core.memory import peak_rss_mib, reset_peak_rss
from blastfsi.core.outputs import latest_checkpoint, read_series, write_json
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation, resolved_scene

from .qoi import Qoi

log = logging.getLogger(__name__)

DONE, RUNNING = "done.json", "running.json"
RESTART_HINT = "run the study again to resume it"
BAD_INPUT = (SceneError, PluginError, TimeStepError)


@attrs.frozen
class RunTask:
    """Everything a worker process needs for one run (plain data, so it pickles)."""

    slug: str
    run_dir: str
    scene_path: str
    variants: tuple[str, ...]
    overrides: tuple[str, ...]
    qois: dict[str, Qoi]

    def scene(self) -> Scene:
        return Scene.from_toml(self.scene_path, self.overrides, variants=self.variants)


def single_thread_numba() -> None:
    """One numba thread per run: set before numba is imported, or lowered if it already is."""
    if "numba" in sys.modules:
        import numba

        numba.set_num_threads(1)
    else:
        os.environ["NUMBA_NUM_THREADS"] = "1"


def run_task(task: RunTask) -> dict:
    """Run (or resume, or skip if finished) one task; returns its result record, never raises
    for a run that fails: the failure is the record's status and message."""
    single_thread_numba()
    run_dir = Path(task.run_dir)
    run_dir.parent.mkdir(parents=True, exist_ok=True)
    with _exclusive(run_dir.parent / f".{run_dir.name}.lock"):
        try:
            scene = task.scene()
        except BAD_INPUT as err:
            return failed(task, "bad_input", str(err))
        return finished_result(task, scene) or _attempt(task, scene, run_dir)


def finished_result(task: RunTask, scene: Scene) -> dict | None:
    """The record of a finished run of this scene, QoIs taken afresh from its series; None if
    the directory holds no finished run, or one of a different scene (recomputed then)."""
    run_dir = Path(task.run_dir)
    record = _read_json(run_dir / DONE)
    if record is None:
        return None
    if not same_scene(_read_json(run_dir / "resolved.json"), _resolved(scene)):
        log.warning("%s: its scene changed since it finished; running it again", task.slug)
        return None
    try:
        qois = _evaluate(task, scene, read_series(run_dir))
    except SceneError as err:
        return {**record, "status": "bad_input", "message": str(err), "qois": {}}
    return {**record, "qois": qois, "skipped": True}


def failed(task: RunTask, status: str, message: str, measured: dict | None = None) -> dict:
    """The record of a run that did not finish (``measured``: its wall time and peak memory)."""
    return {"run": task.slug, "status": status, "message": (message.splitlines() or [""])[0],
            "qois": {}, **(measured or {}), "pid": os.getpid(), "host": socket.gethostname()}


def _attempt(task: RunTask, scene: Scene, run_dir: Path) -> dict:
    reset_peak_rss()
    start = time.perf_counter()
    earlier = None  # the wall time and peak memory of the segments before this one
    try:
        sim = _prepare(task, scene, run_dir)
        resumed_from = sim.step_index
        earlier = sim.run_record()
        write_json(run_dir / RUNNING, {"pid": os.getpid(), "host": socket.gethostname()})
        _check_qois(task, scene, list(sim.series_row()))  # before a step is taken
        sim.run(handle_signals=False)  # a pool ends its workers by SIGTERM: they must die then
        qois = _evaluate(task, scene, read_series(run_dir))
    except RunInterrupted:  # the study was stopped: this run resumes when it is run again
        raise
    except InstabilityError as err:
        return failed(task, "unstable", str(err), _measured(start, earlier))
    except BAD_INPUT as err:
        return failed(task, "bad_input", str(err), _measured(start, earlier))
    except Exception as err:  # a bug in one run must not end the study: record it, go on
        log.exception("%s: run failed", task.slug)
        return failed(task, "error", f"{type(err).__name__}: {err}", _measured(start, earlier))
    finally:
        (run_dir / RUNNING).unlink(missing_ok=True)
    import numba

    record = {"run": task.slug, "status": "done", "message": "", "qois": qois,
              **_measured(start, earlier), "steps": sim.step_index, "t_end": sim.t,
              "resumed_from_step": resumed_from,
              "variants": list(task.variants), "overrides": list(task.overrides),
              "pid": os.getpid(), "host": socket.gethostname(),
              "numba_threads": numba.get_num_threads()}
    write_json(run_dir / DONE, record)
    return record


def _measured(start: float, earlier: dict | None = None) -> dict:
    """Wall time since ``start`` and peak memory, with those of a resumed run's earlier segments."""
    earlier = earlier or {"wall_time_s": 0.0, "peak_rss_mib": 0.0}
    return {"wall_time_s": time.perf_counter() - start + earlier["wall_time_s"],
            "peak_rss_mib": max(peak_rss_mib(), earlier["peak_rss_mib"])}


def _prepare(task: RunTask, scene: Scene, run_dir: Path) -> Simulation:
    """A simulation resumed from the newest checkpoint of this scene, or a fresh one in a clean
    directory (a partial run's rows and fields must not mix with the new ones)."""
    if latest_checkpoint(run_dir) is not None and \
            same_scene(_read_json(run_dir / "resolved.json"), _resolved(scene)):
        sim = Simulation(scene, run_dir=run_dir)
        sim.restart_hint = RESTART_HINT
        try:
            sim.restore()
            return sim
        except CheckpointError as err:
            log.warning("%s: cannot resume (%s); starting over", task.slug, err)
    shutil.rmtree(run_dir, ignore_errors=True)
    sim = Simulation(scene, run_dir=run_dir, scene_file=task.scene_path)
    sim.restart_hint = RESTART_HINT
    sim.claim_run_dir()  # before running.json joins it
    return sim


def _check_qois(task: RunTask, scene: Scene, columns: list[str]) -> None:
    for name, qoi in task.qois.items():
        qoi.check(name, columns, scene.time.end)


def _evaluate(task: RunTask, scene: Scene, series) -> dict[str, float]:
    _check_qois(task, scene, list(series))
    return {name: qoi.evaluate(series) for name, qoi in task.qois.items()}


def _resolved(scene: Scene):
    """The scene as its run directory's resolved.json holds it (JSON types)."""
    return json.loads(json.dumps(resolved_scene(scene), default=str))


#: keys of resolved.json that describe the scene file, not the run: the names of the variants
#: the file offers (adding one to the file must not make its finished runs stale)
_NOT_THE_RUN = ("variants",)


def same_scene(stored, current) -> bool:
    """Whether a run directory's resolved.json (``stored``) is a run of ``current``."""
    if not isinstance(stored, dict):
        return False
    return ({k: v for k, v in stored.items() if k not in _NOT_THE_RUN}
            == {k: v for k, v in current.items() if k not in _NOT_THE_RUN})


def _read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


@contextlib.contextmanager
def _exclusive(lock_path: Path):
    """Hold an exclusive lock on ``lock_path`` (released by the OS if the process dies)."""
    with open(lock_path, "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)
