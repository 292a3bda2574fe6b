"""Peak resident memory of this process around one run (Linux ``/proc``; ``getrusage`` elsewhere).

Linux keeps the peak RSS (``VmHWM`` in ``/proc/self/status``) per process; writing ``5`` to
``/proc/self/clear_refs`` resets it to the current RSS, so a worker that runs many study runs can
measure each one. Where that is not possible the lifetime peak of the process is reported, which
is an upper bound of the run's.
"""

from __future__ import annotations

import logging
import resource
import sys

log = logging.getLogger(__name__)


def reset_peak_rss() -> bool:
    """Reset this process's peak RSS to its current RSS; False where the OS does not allow it."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        log.warning("cannot reset the peak RSS here; reporting the worker's lifetime peak")
        return False


def peak_rss_mib() -> float:
    """Peak RSS of this process since the last reset (or since it started), in MiB."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0  # the value is in kB
    except OSError:
        pass
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2**20 if sys.platform == "darwin" else peak / 1024.0  # bytes on macOS, else kB
