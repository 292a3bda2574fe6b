"""Config pieces every flow background reads the same way: ``ambient``, ``inflow`` and
``farfield`` states, the initial ``regions`` and the ``boundaries`` kinds. What each boundary kind
imposes is the solver's own (its config module says how)."""

from __future__ import annotations

import collections.abc
from typing import Literal

import attrs
import numpy as np

from blastfsi.core.config import meta, positive
from blastfsi.core.errors import SceneError

BoundaryKind = Literal["slip", "outflow", "farfield", "inflow"]


@attrs.frozen
class GasState:
    """A uniform gas state in primitive variables."""

    p: float = attrs.field(validator=positive, metadata={"doc": "pressure", "units": "Pa"})
    T: float = attrs.field(validator=positive, metadata={"doc": "temperature", "units": "K"})
    u: tuple[float, float] = attrs.field(default=(0.0, 0.0),
                                         metadata={"doc": "velocity", "units": "m/s"})


@attrs.frozen
class Region:
    """A region of the initial state, painted over the ambient state in list order.

    ``shape``: ``"disc"`` (``center``, ``radius``), ``"rectangle"`` (``lower``, ``upper``),
    ``"polygon"`` (``vertices``, even–odd rule) with the state (``p``, ``u``, ``T``), or
    ``"function"``: ``function(x) -> (p, u, T)`` for points x (m, 2), returning p (m,), u (m, 2),
    T (m,) (or broadcastable scalars); a function region covers the whole domain (Python only).
    """

    shape: Literal["disc", "rectangle", "polygon", "function"] = attrs.field(
        metadata={"doc": "region kind"})
    p: float | None = attrs.field(default=None, validator=positive,
                                  metadata={"doc": "pressure", "units": "Pa"})
    T: float | None = attrs.field(default=None, validator=positive,
                                  metadata={"doc": "temperature", "units": "K"})
    u: tuple[float, float] = attrs.field(default=(0.0, 0.0),
                                         metadata={"doc": "velocity", "units": "m/s"})
    center: tuple[float, float] | None = attrs.field(default=None,
                                                     metadata={"doc": "disc centre", "units": "m"})
    radius: float | None = attrs.field(default=None, validator=positive,
                                       metadata={"doc": "disc radius", "units": "m"})
    lower: tuple[float, float] | None = attrs.field(default=None,
                                                    metadata={"doc": "rectangle lower corner",
                                                              "units": "m"})
    upper: tuple[float, float] | None = attrs.field(default=None,
                                                    metadata={"doc": "rectangle upper corner",
                                                              "units": "m"})
    vertices: tuple[tuple[float, float], ...] | None = attrs.field(
        default=None, metadata={"doc": "polygon vertices (x, y)", "units": "m"})
    function: collections.abc.Callable | None = attrs.field(
        default=None, eq=False, metadata={"doc": "f(x) -> (p, u, T) (Python API only)"})

    def __attrs_post_init__(self):
        need = {"disc": ("center", "radius"), "rectangle": ("lower", "upper"),
                "polygon": ("vertices",), "function": ("function",)}[self.shape]
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"a {self.shape} region needs {', '.join(missing)}")
        if self.shape != "function" and (self.p is None or self.T is None):
            raise ValueError(f"a {self.shape} region needs its state p and T")
        if self.shape == "rectangle" and not all(hi > lo for lo, hi in zip(self.lower, self.upper)):
            raise ValueError(f"rectangle upper {self.upper} must exceed lower {self.lower}")
        if self.shape == "polygon" and len(self.vertices) < 3:
            raise ValueError(f"a polygon needs at least 3 vertices (got {len(self.vertices)})")

    def box(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Bounding box (lower, upper) of the region [m]; None for a function region."""
        if self.shape == "disc":
            c = np.asarray(self.center, float)
            return c - self.radius, c + self.radius
        if self.shape == "rectangle":
            return np.asarray(self.lower, float), np.asarray(self.upper, float)
        if self.shape == "polygon":
            v = np.asarray(self.vertices, float)
            return v.min(axis=0), v.max(axis=0)
        return None


def check_regions_in_domain(regions, lower: np.ndarray, upper: np.ndarray) -> None:
    """Refuse a region whose bounding box lies wholly outside the domain: it would paint
    nothing, which is never what the scene meant."""
    for i, region in enumerate(regions):
        box = region.box()
        if box is not None and (np.any(box[1] <= lower) or np.any(box[0] >= upper)):
            raise SceneError(f"regions[{i}]", f"the {region.shape} region lies outside the "
                             f"domain {lower.tolist()}–{upper.tolist()}: it paints nothing",
                             value=[box[0].tolist(), box[1].tolist()],
                             hint="move it into the domain or remove it")


@attrs.frozen
class Boundaries:
    """Boundary kind per side: ``slip`` (wall), ``outflow`` (nothing imposed), ``farfield``
    (the exterior ``farfield`` state enters, outgoing waves leave), ``inflow`` (the ``inflow``
    state outside: supersonic inflow)."""

    left: BoundaryKind = attrs.field(default="outflow", metadata={"doc": "side x = lower[0]"})
    right: BoundaryKind = attrs.field(default="outflow", metadata={"doc": "side x = upper[0]"})
    bottom: BoundaryKind = attrs.field(default="outflow", metadata={"doc": "side y = lower[1]"})
    top: BoundaryKind = attrs.field(default="outflow", metadata={"doc": "side y = upper[1]"})

    def sides(self) -> dict[str, str]:
        return {"left": self.left, "right": self.right, "bottom": self.bottom, "top": self.top}


def ambient_field():
    """The ``ambient`` state under the regions (default: still air at 101 325 Pa, 288.15 K)."""
    return attrs.field(factory=lambda: GasState(p=101325.0, T=288.15),
                       metadata=meta("ambient state under the regions"))


def regions_field():
    return attrs.field(default=(), metadata=meta("initial regions, in order"))


def boundaries_field():
    return attrs.field(factory=Boundaries, metadata=meta("boundary kind per side"))


def exterior_state_field(doc: str):
    """An optional state outside the domain (``inflow``, whose meaning is the solver's)."""
    return attrs.field(default=None, metadata=meta(doc))


def farfield_field():
    return exterior_state_field("exterior state of farfield sides (None: the ambient state)")


def check_flow_domain(config) -> None:
    """What every flow background's config checks of its domain (``bounds()``), sides and
    regions: a domain of positive extent, an inflow state for inflow sides, no region outside."""
    lower, upper = config.bounds()
    if not all(hi > lo for lo, hi in zip(lower, upper)):
        raise ValueError(f"upper {config.upper} must exceed lower {config.lower} in x and y")
    if "inflow" in config.boundaries.sides().values() and config.inflow is None:
        raise ValueError("an inflow side needs the inflow state: add inflow = {p, T, u}")
    check_regions_in_domain(config.regions, lower, upper)
