"""Checkpoint state of a component: what it expects to find, checked before anything is written.

A component's ``state_dict`` returns ``{key: array | float}``; its ``load_state_dict`` gets back
what a checkpoint file (or a caller) holds: numpy arrays, and numpy scalars (shape ``()``) for
the floats. :func:`load_state_into` takes the arrays the state fills (their shapes and dtypes are
the expectation) and the names of the float scalars, checks the whole state first and raises
:class:`~blastfsi.core.errors.CheckpointError` naming the key, what was expected and what was
found; only then does it copy. So a checkpoint of another scene (another grid, another force
model, another material) never half-loads::

    scalars = load_state_into(state, {"q0": block.q[0], "damage": self._damage}, "PD body 'bar'",
                              scalars=("stress_work",))
    self.stress_work = scalars["stress_work"]

The key names are the checkpoint format: renaming one breaks old checkpoints.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np

from .errors import CheckpointError

#: what a float scalar of a state is once written and read back (h5py: a 0-d float64 dataset)
SCALAR = ((), np.dtype(np.float64))


def prefixed(prefix: str, arrays: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """``arrays`` under ``prefix/key`` (a material's history as ``history/eqps``, ...)."""
    return {f"{prefix}/{key}": arr for key, arr in arrays.items()}


def copies(arrays: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A state to hand out: a copy of every array (the caller may keep or write it)."""
    return {key: arr.copy() for key, arr in arrays.items()}


def check_state(state: Mapping, expected: Mapping[str, tuple], owner: str,
                exact: bool = True) -> None:
    """Raise CheckpointError unless ``state`` holds every key of ``expected`` ({key: (shape,
    dtype)}) with that shape and dtype; with ``exact``, also if it holds a key not expected.

    ``owner`` names the component in the message (``"PD body 'bar'"``).
    """
    for key, (shape, dtype) in expected.items():
        want = f"shape {tuple(shape)}, dtype {np.dtype(dtype)}"
        if key not in state:
            raise CheckpointError(f"{owner}: the checkpoint state lacks {key!r} (expected "
                                  f"{want}); it was written by another scene or version")
        found = np.asarray(state[key])
        if found.shape != tuple(shape):
            raise CheckpointError(f"{owner}: checkpoint entry {key!r} has shape {found.shape}, "
                                  f"expected {tuple(shape)}; restart with the scene that wrote "
                                  "it (same geometry, resolution and model)")
        if found.dtype != np.dtype(dtype):
            raise CheckpointError(f"{owner}: checkpoint entry {key!r} has dtype {found.dtype}, "
                                  f"expected {np.dtype(dtype)}")
    if exact:
        extra = sorted(set(state) - set(expected))
        if extra:
            raise CheckpointError(f"{owner}: the checkpoint state holds {extra[0]!r}, which "
                                  f"this component does not keep ({len(extra)} unexpected "
                                  "entries); it was written by another scene")


def load_state_into(state: Mapping, arrays: Mapping[str, np.ndarray], owner: str,
                    scalars: Iterable[str] = (), exact: bool = True) -> dict[str, float]:
    """Check ``state`` (:func:`check_state`) against the ``arrays`` it fills ({key: array}, the
    array's shape and dtype expected) and the float ``scalars``, then copy every array in place
    and return the scalars as Python floats."""
    scalars = tuple(scalars)
    expected = {key: (arr.shape, arr.dtype) for key, arr in arrays.items()}
    expected.update(dict.fromkeys(scalars, SCALAR))
    check_state(state, expected, owner, exact)
    for key, arr in arrays.items():
        np.copyto(arr, state[key])
    return {key: float(state[key]) for key in scalars}
