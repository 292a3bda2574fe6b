"""Run a study: skip what is finished, run the rest where asked, keep the summary current."""

from __future__ import annotations

import logging
import os
import shutil
from collections.abc import Callable
from pathlib import Path

import attrs

from blastfsi.core.errors import SceneError

from .executors import dask_results, local_results, require_dask
from .runner import BAD_INPUT, RunTask, failed, finished_result
from .spec import Study
from .summary import Summary

log = logging.getLogger(__name__)


@attrs.frozen
class PlannedRun:
    """One run as a dry run shows it: its task and ``done``, ``to run`` or the input error."""

    task: RunTask
    state: str


def tasks(study: Study, directory: Path) -> list[RunTask]:
    return [RunTask(p.slug, str(Path(directory).resolve() / p.slug), str(study.scene_path),
                    p.variants, p.overrides, study.qois) for p in study.points]


def existing_result(task: RunTask) -> dict | None:
    """The record of a finished run of this task, a bad-input record if its scene is invalid,
    or None: it has to run."""
    try:
        return finished_result(task, task.scene())
    except BAD_INPUT as err:
        return failed(task, "bad_input", str(err))


def plan(study: Study, directory) -> list[PlannedRun]:
    """What a run of the study would do, scene by scene, without running anything."""
    planned = []
    for task in tasks(study, directory):
        record = existing_result(task)
        state = ("to run" if record is None else "done" if record["status"] == "done"
                 else f"{record['status']}: {record['message']}")
        planned.append(PlannedRun(task, state))
    return planned


def run_study(study: Study, directory, workers: int | None = None, scheduler: str | None = None,
              on_result: Callable[[dict, int, int], None] | None = None) -> Summary:
    """Run every unfinished point of ``study`` under ``directory``; returns the summary.

    ``workers`` local processes (default: the cores this process may use), or the Dask cluster
    at ``scheduler``. ``on_result(record, finished, total)`` is called once per run as it ends
    (finished ones found on disk first, with ``record["skipped"]``).
    """
    directory = Path(directory)
    workers = usable_cores() if workers is None else workers
    if workers < 1:
        raise SceneError("--workers", "must be at least 1", value=workers)
    if scheduler:
        require_dask()  # before anything is written
    directory.mkdir(parents=True, exist_ok=True)
    copy = directory / "study.toml"
    if not copy.exists() or not copy.samefile(study.path):
        shutil.copyfile(study.path, copy)
    summary = Summary(study, directory)
    todo, count = [], 0

    def report(record, write=True):
        nonlocal count
        count += 1
        summary.record(record)
        if write:
            summary.write()
        if on_result is not None:
            on_result(record, count, len(study.points))

    for task in tasks(study, directory):
        record = existing_result(task)
        if record is None:
            todo.append(task)
        else:
            report(record, write=False)
    summary.write()
    if todo:
        results = (dask_results(todo, scheduler) if scheduler
                   else local_results(todo, workers))
        for record in results:
            report(record)
    log.info("study %s: %d runs, %d failed", study.name, len(study.points),
             len(summary.failed()))
    return summary


def usable_cores() -> int:
    """The cores this process may run on (its affinity mask where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def result_line(record: dict, finished: int, total: int) -> str:
    """One progress line: count, run, status, wall time (or why it failed)."""
    status = "already done" if record.get("skipped") else record["status"]
    line = f"[{finished}/{total}] {record['run']}: {status}"
    if record.get("wall_time_s") is not None:
        line += f" in {record['wall_time_s']:.1f} s, peak {record['peak_rss_mib']:.0f} MiB"
    return line + (f": {record['message']}" if record["message"] else "")
