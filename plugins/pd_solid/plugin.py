"""Hook implementation of the PD solid (cheap to import: the kernels load inside ``build``)."""

from __future__ import annotations

from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.interfaces import ForegroundSolid
from blastfsi.core.registry import Component

from .config import PDSolidConfig


def _build_pd(config, material, damage, levels):
    from .model import PDSolid

    return PDSolid(config, material, damage, levels)


def _example():
    """A 10 × 6 mm plate at 1 mm spacing (60 nodes): what the conformance suite builds."""
    return {"geometry": {"shape": "rectangle", "lower": [0.0, 0.0], "upper": [0.01, 0.006],
                         "spacing": 0.001}}


@hookimpl
def blastfsi_solids():
    return [Component("solid", "pd", PDSolidConfig, _build_pd,
                      "RK-PD correspondence (bond-associative, semi-/total-Lagrangian) or "
                      "bond-based PMB on a point cloud", ForegroundSolid, example=_example)]
