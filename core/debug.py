"""Debug checks of kernel outputs, switched on by the environment variable ``BLASTFSI_DEBUG=1``.

Kernels trust their inputs (numba does not bounds-check); with the switch on, the integrator
checks the shape and finiteness of every residual and tangent a system returns, so a kernel bug
shows where it happens instead of steps later. CI runs the fast tests with it on.

A wrong shape is always a bug: AssertionError. A non-finite value is reported, not raised: an
unstable run reaches unphysical but finite states (negative pressure) whose residual is NaN,
and the system's own check at the end of the step turns that into the InstabilityError that says
where and what step would do; the debug report (a warning naming block, node, component and
pass) then tells a kernel bug from an instability.
"""

from __future__ import annotations

import os

import numpy as np


def enabled() -> bool:
    return os.environ.get("BLASTFSI_DEBUG", "") not in ("", "0")


def check_block_outputs(block, tangent) -> str | None:
    """Raise AssertionError naming the block when R or the tangent has a wrong shape; return a
    description of the first non-finite value of either (None if all are finite)."""
    n, k = block.shape
    if block.residual.shape != (n, k):
        raise AssertionError(f"block {block.name!r}: residual shape {block.residual.shape}, "
                             f"expected {(n, k)}")
    if len(tangent.by_order) != block.order + 1:
        raise AssertionError(f"block {block.name!r}: tangent needs {block.order + 1} entries")
    for i, part in enumerate(tangent.by_order):
        if part is None:
            continue
        if part.shape not in ((n, k), (n, k, k)):
            raise AssertionError(f"block {block.name!r}: ∂R/∂q[{i}] has shape {part.shape}")
    if not np.all(np.isfinite(block.residual)):
        bad = np.argwhere(~np.isfinite(block.residual))[0]
        return f"block {block.name!r}: non-finite residual at node {bad[0]}, component {bad[1]}"
    for i, part in enumerate(tangent.by_order):
        if part is not None and not np.all(np.isfinite(part)):
            return f"block {block.name!r}: non-finite ∂R/∂q[{i}]"
    return None
