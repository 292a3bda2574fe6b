"""Peridynamic families as CSR bond lists, found with scipy's cKDTree.

Data layout (every kernel in :mod:`.kernels` reads these arrays):

* ``pairs`` (n_pairs, 2) int32 — each unordered bond once, ``pairs[p] = (i, j)`` with i < j.
  Bond history (stress, plastic strain, damage) lives per pair: the bond-level kinematics of
  formulation-notes §c.3 are symmetric in (i, j), so ij and ji share one material point.
* ``offsets`` (n + 1,) int64, ``neighbors`` (n_dir,) int32 — directed bonds of point i are
  ``neighbors[offsets[i]:offsets[i+1]]``, n_dir = 2 n_pairs, in the mirror-canonical order of
  :func:`mirror_canonical_order` (not by index).
* ``pair_of`` (n_dir,) int32 — the pair of each directed bond.
* ``reverse`` (n_dir,) int64 — the directed bond j→i of each i→j.

Support: ``rectangular`` keeps |ξ_k| ≤ δ in every direction k (the paper's), ``circular`` keeps
|ξ| ≤ δ.
"""

from __future__ import annotations

import attrs
import numpy as np
from scipy.spatial import cKDTree

#: a bond with damage at or above this counts as broken
BROKEN = 1.0 - 1e-12
#: a bond at exactly |ξ| = δ (or |ξ_k| = δ) belongs to the family; allow for rounding
_EDGE_RTOL = 1e-12
#: an orientation test within this fraction of its magnitude bound counts as collinear
_CROSS_RTOL = 1e-9
#: bond vectors are compared on a grid of this fraction of δ when ordering (lattice rounding)
_KEY_RTOL = 1e-6


@attrs.frozen(eq=False)
class Families:
    offsets: np.ndarray
    neighbors: np.ndarray
    pair_of: np.ndarray
    reverse: np.ndarray
    pairs: np.ndarray
    delta: float
    support: str

    @property
    def n_points(self) -> int:
        return len(self.offsets) - 1

    @property
    def n_pairs(self) -> int:
        return len(self.pairs)

    @property
    def n_directed(self) -> int:
        return len(self.neighbors)

    def counts(self) -> np.ndarray:
        """Family sizes (n,)."""
        return np.diff(self.offsets)

    def owners(self) -> np.ndarray:
        """The point i of each directed bond i→j (n_dir,)."""
        return np.repeat(np.arange(self.n_points, dtype=np.int32), self.counts())

    def pair_directions(self) -> np.ndarray:
        """The directed bond i→j (i < j) of each pair (n_pairs,) int64."""
        first = self.owners() < self.neighbors
        out = np.empty(self.n_pairs, dtype=np.int64)
        out[self.pair_of[first]] = np.nonzero(first)[0]
        return out


def build_families(positions: np.ndarray, delta: float, support: str = "rectangular") -> Families:
    """Bond lists of every point within the horizon ``delta`` (see the module docstring)."""
    positions = np.ascontiguousarray(positions, dtype=float)
    n = len(positions)
    if support not in ("rectangular", "circular"):
        raise ValueError(f"support must be 'rectangular' or 'circular' (got {support!r})")
    norm = np.inf if support == "rectangular" else 2.0
    tree = cKDTree(positions)
    pairs = tree.query_pairs(delta * (1.0 + _EDGE_RTOL), p=norm, output_type="ndarray")
    pairs = np.sort(pairs.astype(np.int64), axis=1)
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    n_pairs = len(pairs)
    src = np.concatenate([pairs[:, 0], pairs[:, 1]])
    dst = np.concatenate([pairs[:, 1], pairs[:, 0]])
    pid = np.concatenate([np.arange(n_pairs), np.arange(n_pairs)])
    order = mirror_canonical_order(positions, src, dst, delta)
    src, dst, pid = src[order], dst[order], pid[order]
    offsets = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=n), out=offsets[1:])
    # reverse bond: position of (dst, src) in the directed list
    key = src * n + dst
    by_key = np.argsort(key)
    reverse = by_key[np.searchsorted(key[by_key], dst * n + src)].astype(np.int64)
    return Families(offsets=offsets, neighbors=dst.astype(np.int32),
                    pair_of=pid.astype(np.int32), reverse=reverse,
                    pairs=pairs.astype(np.int32), delta=float(delta), support=support)


def mirror_canonical_order(positions, src, dst, delta) -> np.ndarray:
    """The order of the directed bonds src→dst: by point, then by the bond's (ξ₁, |ξ₂|) (on a
    grid of ``_KEY_RTOL``·δ), then the bond towards the line y = 0 first (ξ₂·y_i ≤ 0 before
    ξ₂·y_i > 0).

    Why: every kernel sums a point's bonds in list order, and floating-point sums depend on the
    order. A point i and its mirror image i' about y = 0 then visit mirrored bonds in the same
    order (the same key, and the member of each (ξ₁, ±ξ₂) pair nearer the line first), so each
    of i' 's sums is, term by term, the mirror of i's: with exactly mirrored positions the
    whole state stays bitwise mirrored (negation and sign changes are exact in IEEE
    arithmetic). Sorted by index instead, the mirror reverses the order within each column, and
    the rounding differences grow where a crack branches (docs/verification/fracture.md §B).
    """
    xi = positions[dst] - positions[src]
    grid = _KEY_RTOL * delta
    ax = np.rint(xi[:, 0] / grid).astype(np.int64)
    ay = np.rint(np.abs(xi[:, 1]) / grid).astype(np.int64)
    away = (xi[:, 1] * positions[src, 1] > 0.0) | ((positions[src, 1] == 0.0) & (xi[:, 1] > 0))
    return np.lexsort((dst, away, ay, ax, src))


def bonds_crossing(positions: np.ndarray, pairs: np.ndarray, start, end) -> np.ndarray:
    """Mask (n_pairs,) of bonds whose reference segment crosses the closed segment start–end.

    Used to cut pre-cracks (notches) into a body: those bonds start fully damaged. A bond that
    passes through an end of the segment is cut; one with an end point on the segment's line is
    not. Orientations within a relative ``_CROSS_RTOL`` of zero count as zero, so that a tie (a
    diagonal bond through a notch tip between four nodes) is decided the same way for a bond and
    its mirror image, not by rounding (a symmetric set-up gets a symmetric cut).
    """
    a = np.asarray(start, dtype=float)
    b = np.asarray(end, dtype=float)
    p = positions[pairs[:, 0]]
    q = positions[pairs[:, 1]]

    def orient(u, v, w):
        o = (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - \
            (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])
        # |v − u| |w − u| bounds |o|: below a relative tolerance of it, the sign is rounding's
        size = np.hypot(v[..., 0] - u[..., 0], v[..., 1] - u[..., 1]) * \
            np.hypot(w[..., 0] - u[..., 0], w[..., 1] - u[..., 1])
        return np.where(np.abs(o) <= _CROSS_RTOL * size, 0.0, o)

    o1 = orient(p, q, a)
    o2 = orient(p, q, b)
    o3 = orient(a[None, :], b[None, :], p)
    o4 = orient(a[None, :], b[None, :], q)
    return (o1 * o2 <= 0) & (o3 * o4 < 0)
