"""Run the background's residual on a second thread while the solids compute their forces.

In a coupled pass the background residual and each solid's internal force depend only on their
own unknowns, so they can run at the same time. The numba kernels release the GIL
(``nogil=True``), so two Python threads keep two cores busy; numba's thread count is
thread-local, and each side gets half of it, so the cores are shared, not oversubscribed.

On the coarse chamber detonation (2 cores) a step takes about 11 ms against 14.4 ms on one
thread (docs/benchmarks/coupled_step.md); with one numba thread there is nothing to share and
the work runs in the caller's thread, in the usual order.
"""

from __future__ import annotations

import sys
from concurrent.futures import Future, ThreadPoolExecutor

import numba

#: GIL switch interval [s] while two threads overlap. Each kernel call takes the GIL back on
#: return; at Python's default 5 ms the other thread then waits up to that long for it (measured:
#: 1.4 ms lost per pass on the coarse chamber, half the gain)
SWITCH_INTERVAL = 5e-4


class _Done:
    """A finished call, for the serial path: the same ``result()`` as a Future."""

    def __init__(self, value):
        self._value = value

    def result(self):
        return self._value


class Overlap:
    """``submit(fn, ...)`` starts ``fn`` on the worker thread; ``finish(pending)`` waits for it.

    Between the two the caller runs its own share with half the numba threads; ``finish``
    gives the caller its thread count back. With fewer than 2 numba threads (or
    ``enabled=False``) ``submit`` runs ``fn`` at once, in the caller's thread.
    """

    def __init__(self, enabled: bool = True):
        self.threads = numba.get_num_threads()
        self.enabled = enabled and self.threads >= 2
        self._pool: ThreadPoolExecutor | None = None
        self._caller_threads = self.threads

    def submit(self, fn, *args) -> Future | _Done:
        if not self.enabled:
            return _Done(fn(*args))
        if self._pool is None:  # on first use: a system that never steps starts no thread
            sys.setswitchinterval(min(sys.getswitchinterval(), SWITCH_INTERVAL))
            worker = self.threads // 2
            self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="blastfsi-bg",
                                            initializer=numba.set_num_threads,
                                            initargs=(worker,))
        self._caller_threads = numba.get_num_threads()
        numba.set_num_threads(max(1, self.threads - self.threads // 2))
        return self._pool.submit(fn, *args)

    def finish(self, pending: Future | _Done):
        """The worker's result (its exception, raised here); restores the caller's threads."""
        try:
            return pending.result()
        finally:
            if self.enabled:
                numba.set_num_threads(self._caller_threads)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
