"""Where study runs execute: local worker processes, or the workers of a Dask cluster.

Each yields the result records of its tasks as they finish, in completion order.
"""

from __future__ import annotations

import logging
import multiprocessing
import uuid
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from ..errors import SceneError
from .runner import RunTask, failed, run_task, single_thread_numba

log = logging.getLogger(__name__)

POOL_RESTARTS = 2  # new pools after a worker process died (OOM killer, signal), then give up


def local_results(tasks: list[RunTask], workers: int):
    """Run the tasks in ``workers`` processes of this machine, one numba thread each.

    The processes are spawned, not forked, so each sets NUMBA_NUM_THREADS before it imports
    numba. A worker that dies breaks the pool: its unfinished tasks go to a new pool (they resume
    from their checkpoints), up to POOL_RESTARTS times.
    """
    pending = list(tasks)
    for _ in range(POOL_RESTARTS + 1):
        broken = []
        with ProcessPoolExecutor(max_workers=min(workers, len(pending)) or 1,
                                 mp_context=multiprocessing.get_context("spawn"),
                                 initializer=single_thread_numba) as pool:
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
