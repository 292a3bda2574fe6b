"""Where study runs execute: local worker processes, or the workers of a Dask cluster.

Each yields the result records of its tasks as they finish, in completion order.
"""

from __future__ import annotations

import ctypes
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
import uuid
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from blastfsi.core.errors import SceneError

from .runner import RunTask, failed, run_task, single_thread_numba

log = logging.getLogger(__name__)

POOL_RESTARTS = 2  # new pools after a worker process died (OOM killer, signal), then give up
PR_SET_PDEATHSIG = 1  # prctl option (linux/prctl.h): a signal for this process when its parent dies
WATCH_INTERVAL = 0.5  # s between looks at the parent where prctl is not available


def die_with_parent(parent_pid: int) -> None:
    """End this worker process when the study process that started it dies.

    A pool's workers otherwise outlive a killed parent: they finish the queue and then block
    for ever. On Linux the kernel sends SIGKILL at the parent's death (``PR_SET_PDEATHSIG``);
    elsewhere a daemon thread watches the parent pid. A run killed this way resumes from its
    checkpoint when the study is run again (its lock dies with it).
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
        if armed:
            if os.getppid() != parent_pid:  # the parent died before prctl took effect
                os._exit(1)
            return
    threading.Thread(target=_watch_parent, args=(parent_pid,), daemon=True,
                     name="blastfsi-parent-watch").start()


def _watch_parent(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(WATCH_INTERVAL)
    os._exit(1)


def _init_worker(parent_pid: int) -> None:
    die_with_parent(parent_pid)
    single_thread_numba()


def local_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes, each with one numba thread, each ending when
    this process ends (:func:`die_with_parent`)."""
    return ProcessPoolExecutor(max_workers=workers,
                               mp_context=multiprocessing.get_context("spawn"),
                               initializer=_init_worker, initargs=(os.getpid(),))


def local_results(tasks: list[RunTask], workers: int):
    """Run the tasks in ``workers`` processes of this machine, one numba thread each.

    The processes are spawned, not forked, so each sets NUMBA_NUM_THREADS before it imports
    numba; they die with this process. A worker that dies breaks the pool: its unfinished tasks
    go to a new pool (they resume from their checkpoints), up to POOL_RESTARTS times.
    """
    pending = list(tasks)
    for _ in range(POOL_RESTARTS + 1):
        broken = []
        with local_pool(min(workers, len(pending)) or 1) as pool:
            futures = {pool.submit(run_task, task): task for task in pending}
            for future in as_completed(futures):
                try:
                    yield future.result()
                except BrokenProcessPool:
                    broken.append(futures[future])
        if not broken:
            return
        log.warning("a worker process died; %d unfinished runs go to a new pool", len(broken))
        pending = broken
    for task in pending:
        yield failed(task, "error", f"worker processes died {POOL_RESTARTS + 1} times while "
                     "this run was unfinished (out of memory?); rerun the study to resume it")


def require_dask():
    """The ``distributed`` module, or a SceneError that says how to install it."""
    try:
        import distributed
    except ImportError:
        raise SceneError("--scheduler", "needs Dask, an optional extra of blastfsi",
                         hint="pip install 'blastfsi[dask]'") from None
    return distributed


def dask_results(tasks: list[RunTask], address: str):
    """Run the tasks on the Dask cluster whose scheduler is at ``address``.

    Dask gives the task of a worker that died to another worker; ``run_task`` resumes or redoes
    it in place, so it is neither lost nor duplicated. Workers need this package and the study
    directory at the same path (a shared file system).
    """
    distributed = require_dask()
    try:
        client = distributed.Client(address, timeout="20s")
    except (OSError, TimeoutError) as err:
        raise SceneError("--scheduler", f"cannot reach the Dask scheduler: {err}", value=address,
                         hint="start `dask scheduler`, give its tcp://host:port") from None
    with client:
        token = uuid.uuid4().hex[:8]  # keys unique to this invocation on a shared cluster
        futures = {client.submit(run_task, task, key=f"blastfsi-{task.slug}-{token}"): task
                   for task in tasks}
        for future in distributed.as_completed(futures):
            try:
                yield future.result()
            except Exception as err:  # a task Dask gave up on (KilledWorker, lost data)
                yield failed(futures[future], "error", f"{type(err).__name__}: {err}")
