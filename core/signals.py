"""Stop a run at the end of a step on SIGINT or SIGTERM, so its last state can be checkpointed.

The first signal only asks for the stop (the step in progress finishes: its state is consistent);
a second one of either kind stops at once by raising :class:`Interrupted`. Handlers can be set in
the main thread only; elsewhere (a thread of a Dask worker) signals keep their usual effect.
"""

from __future__ import annotations

import logging
import signal
import threading

log = logging.getLogger(__name__)

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Interrupted(KeyboardInterrupt):
    """Raised where a second signal found the run (SIGTERM's equivalent of Ctrl-C too)."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def raise_interrupted(signum, _frame):
    """A handler that turns the signal into :class:`Interrupted` (the CLI's SIGTERM handler
    before a run starts, so an early SIGTERM also ends with a message and exit status)."""
    raise Interrupted(signum)


class StopOnSignal:
    """Context manager: while inside, ``signum`` is set by the first SIGINT/SIGTERM."""

    def __init__(self, enabled: bool = True):
        self.enabled = enabled and threading.current_thread() is threading.main_thread()
        self.signum: int | None = None
        self._previous: dict[int, object] = {}

    def __enter__(self) -> StopOnSignal:
        if self.enabled:
            for sig in SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def _handle(self, signum, _frame):
        if self.signum is not None:
            raise Interrupted(signum)
        self.signum = signum
        log.warning("%s received: stopping after this step (again to stop at once)",
                    signal.Signals(signum).name)

    def __exit__(self, *exc) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()
