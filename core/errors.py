"""Typed errors. Each says what is wrong, the offending value, what is allowed and how to fix it.

The CLI turns every :class:`BlastFSIError` into a one-line message without a traceback.
"""

from __future__ import annotations

import difflib


class BlastFSIError(Exception):
    """Base class of every error the project raises on purpose."""


class SceneError(BlastFSIError, ValueError):
    """A scene (file, overrides or Python-built) is malformed or inconsistent.

    ``path`` is the dotted key path (``"coupling.beta"``), ``value`` the offending value.
    """

    def __init__(self, path: str, message: str, value: object = None, hint: str | None = None):
        self.path = path
        self.message = message
        self.value = value
        self.hint = hint
        text = f"{path}: {message}" if path else message
        if value is not None:
            text += f" (got {value!r})"
        if hint:
            text += f"; {hint}"
        super().__init__(text)

    def under(self, prefix: str) -> SceneError:
        """The same error with its key path read below ``prefix`` (a config validating itself
        raises paths relative to its own table; the caller knows where that table sits)."""
        if not prefix:
            return self
        path = prefix if not self.path else (
            f"{prefix}{self.path}" if self.path.startswith("[") else f"{prefix}.{self.path}")
        return SceneError(path, self.message, self.value, self.hint)


class PluginError(BlastFSIError):
    """A plugin is missing, misnamed, half-written or registered twice."""


class InterfaceError(PluginError, TypeError):
    """A plugin class does not implement its interface (raised when it is built)."""


class InstabilityError(BlastFSIError, FloatingPointError):
    """A run went unstable: a non-finite or non-physical value appeared.

    Carries the step, the time, where (a human-readable location) and the stable time step
    estimate at the failure, so the message says what to change.
    """

    def __init__(self, what: str, *, step: int, time: float, where: str = "",
                 stable_dt: float | None = None, dt: float | None = None, hint: str = ""):
        self.what, self.step, self.time, self.where = what, step, time, where
        self.stable_dt, self.dt, self.hint = stable_dt, dt, hint
        parts = [f"unstable at step {step}, t = {time:.6g} s: {what}"]
        if where:
            parts.append(f"at {where}")
        if dt is not None:
            parts.append(f"dt = {dt:.3g} s")
        if stable_dt is not None:
            parts.append(f"stable dt estimate = {stable_dt:.3g} s")
        if hint:
            parts.append(hint)
        super().__init__("; ".join(parts))


class TimeStepError(BlastFSIError, ValueError):
    """A requested time step violates a stability limit that the method cannot survive."""


class CheckpointError(BlastFSIError, OSError):
    """A checkpoint cannot be written, read, or does not match the scene."""


class RunDirectoryError(BlastFSIError):
    """A run directory cannot be used as asked: it holds another run, or a restart would change
    the scene its checkpoint ran."""


class OutputError(BlastFSIError, OSError):
    """A run's outputs cannot be written or read (a full disk, a read-only directory)."""


class RunInterrupted(BlastFSIError):
    """A run stopped by a signal (SIGINT, SIGTERM) after writing a final checkpoint.

    ``signum`` is the signal; the message says how to resume.
    """

    def __init__(self, message: str, signum: int):
        self.signum = signum
        super().__init__(message)


def one_line(err: BaseException) -> str:
    """An error in one line: an OSError's reason (h5py's carry HDF5's text, without errno),
    else the first line of its message, else its type."""
    text = getattr(err, "strerror", None) or str(err)
    return text.splitlines()[0] if text.strip() else type(err).__name__


def did_you_mean(word: str, allowed) -> str:
    """Return a "did you mean 'x'? allowed: a, b, c" hint for an unknown name."""
    allowed = sorted(str(a) for a in allowed)
    close = difflib.get_close_matches(str(word), allowed, n=1, cutoff=0.6)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return hint + "allowed: " + (", ".join(allowed) if allowed else "(none)")
