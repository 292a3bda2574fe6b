"""Blocks of unknowns that the time integrator advances, and what a system returns for them.

A :class:`Block` holds the derivatives of one set of nodal unknowns, ``q[0]`` (value), ``q[1]``
(first time derivative) and, for second-order blocks, ``q[2]``. Every array has shape
``(n_nodes, n_components)``: a fluid's Y = (p, u1, u2, T) at control points is an order-1 block of
shape (n_ctrl, 4); a solid's displacement is an order-2 block of shape (n_points, d).

The generalized-α integrator solves for the increment Δ of the highest derivative ``q[order]``
from ``LHS Δ = −R`` with a lumped LHS assembled from the partial derivatives that the system
supplies in a :class:`Tangent`; see ``core/integrator.py``.
"""

from __future__ import annotations

import attrs
import numpy as np


@attrs.define(eq=False)
class Block:
    """One set of unknowns.

    Attributes
    ----------
    name : unique name in the system (``"fluid"``, ``"body:bar"``).
    order : 1 (value, rate) or 2 (value, rate, acceleration).
    q : list of ``order + 1`` arrays (n_nodes, n_components): the state at the current step.
    qa : α-level copies of ``q`` filled by the integrator before each evaluation:
        ``qa[i]`` for ``i < order`` is at ``t_n + α_f Δt``; ``qa[order]`` is at ``t_n + α_m Δt``.
    residual : (n_nodes, n_components) array the system fills at each evaluation.
    fixed : (n_nodes, n_components) bool array; True where the increment of ``q[order]`` is held
        at zero (strongly imposed Dirichlet data such as a slip wall's normal velocity).
    components : component names, for messages and output.
    """

    name: str
    order: int
    q: list
    components: tuple = ()
    fixed: np.ndarray | None = None
    qa: list = attrs.field(init=False)
    residual: np.ndarray = attrs.field(init=False)

    def __attrs_post_init__(self):
        if self.order not in (1, 2):
            raise ValueError(f"block {self.name!r}: order must be 1 or 2 (got {self.order})")
        if len(self.q) != self.order + 1:
            raise ValueError(f"block {self.name!r}: needs {self.order + 1} arrays "
                             f"(got {len(self.q)})")
        shape = self.q[0].shape
        for arr in self.q:
            if arr.shape != shape or arr.ndim != 2:
                raise ValueError(f"block {self.name!r}: every array must have one 2-D shape "
                                 f"{shape}")
        if self.fixed is None:
            self.fixed = np.zeros(shape, dtype=bool)
        self.qa = [np.array(a, dtype=float, copy=True) for a in self.q]
        self.residual = np.zeros(shape)

    @classmethod
    def zeros(cls, name: str, order: int, n_nodes: int, n_components: int, components=()):
        """A block with every derivative zero."""
        q = [np.zeros((n_nodes, n_components)) for _ in range(order + 1)]
        return cls(name=name, order=order, q=q, components=tuple(components))

    @property
    def shape(self) -> tuple:
        return self.q[0].shape

    def state_arrays(self, keys=None) -> dict[str, np.ndarray]:
        """The derivatives under their checkpoint keys (default ``q0``, ``q1``[, ``q2``]): the
        live arrays, for :func:`~blastfsi.core.state.load_state_into` to fill."""
        keys = keys or [f"q{i}" for i in range(self.order + 1)]
        if len(keys) != len(self.q):
            raise ValueError(f"block {self.name!r}: {len(keys)} state keys for "
                             f"{len(self.q)} arrays")
        return dict(zip(keys, self.q))

    def state_dict(self, keys=None) -> dict[str, np.ndarray]:
        """Copies of the derivatives under their checkpoint keys (:meth:`state_arrays`)."""
        return {key: arr.copy() for key, arr in self.state_arrays(keys).items()}

    def reset_levels(self) -> None:
        """The α-level copies back to the state, as when the block was built (after a load)."""
        for src, dst in zip(self.q, self.qa):
            np.copyto(dst, src)


@attrs.define(eq=False)
class Tangent:
    """Partial derivatives of a block's residual, lumped: ``by_order[i] = ∂R/∂q[i]``.

    Each entry is ``None`` (zero), an array (n_nodes, n_components) meaning a diagonal, or an
    array (n_nodes, n_components, n_components) meaning one dense block per node. ``by_order``
    has ``order + 1`` entries; ``by_order[order]`` (the lumped mass) is required.

    The integrator forms ``LHS = α_m ∂R/∂q[order] + α_f γ Δt ∂R/∂q[order−1]
    (+ α_f β Δt² ∂R/∂q[0] for order 2)``. With the mass alone the scheme is explicit; with the
    full linear tangent it is implicit generalized-α.
    """

    by_order: list

    @classmethod
    def mass_only(cls, order: int, mass: np.ndarray) -> Tangent:
        entries = [None] * (order + 1)
        entries[order] = mass
        return cls(by_order=entries)


def check_finite(block: Block, body: str, positions: np.ndarray, step: int, t: float,
                 dt: float, stable_dt: float) -> None:
    """Raise InstabilityError at the first point whose value or rate is not finite."""
    from .errors import InstabilityError

    for name, arr in (("displacement", block.q[0]), ("velocity", block.q[1])):
        i = _first_nonfinite_kernel()(arr)
        if i >= 0:
            raise InstabilityError(
                f"non-finite {name} in {body}", step=step, time=t,
                where=f"point {i} at X = {positions[i]}", stable_dt=stable_dt, dt=dt,
                hint="reduce the time step to the stable estimate or below")


def first_nonfinite_row(arr: np.ndarray) -> int:
    """The first row of ``arr`` (n, k) with a non-finite entry, −1 if none: the numpy twin of
    the loop :func:`check_finite` runs (``_first_nonfinite_kernel``)."""
    bad = ~np.isfinite(arr).all(axis=1)
    return int(np.argmax(bad)) if bad.any() else -1


_FIRST_NONFINITE = None


def _first_nonfinite_kernel():
    """:func:`first_nonfinite_row` as a loop that stops at the first bad row (a body's check
    at every step: numpy's isfinite, all, any and argmax cost ≈ 40 µs a step on the demo's bar,
    docs/benchmarks/step_overhead.md §1g), compiled on first use."""
    global _FIRST_NONFINITE
    if _FIRST_NONFINITE is None:
        import math

        import numba

        @numba.njit(cache=True, nogil=True)
        def first_nonfinite(arr):
            n, k = arr.shape
            for i in range(n):
                for j in range(k):
                    if not math.isfinite(arr[i, j]):
                        return i
            return -1

        _FIRST_NONFINITE = first_nonfinite
    return _FIRST_NONFINITE


@attrs.frozen
class DtLimit:
    """A stable-time-step estimate and the mechanism that sets it (``"fluid CFL"``, ...)."""

    dt: float
    reason: str

    def __lt__(self, other: DtLimit) -> bool:
        return self.dt < other.dt
