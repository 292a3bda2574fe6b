"""Hook implementation of the RKPM solid (cheap to import: the kernels load inside ``build``)."""

from __future__ import annotations

from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.interfaces import ForegroundSolid
from blastfsi.core.registry import Component

from .config import RKPMSolidConfig


def _build_rkpm(config, material, damage, levels):
    from .model import RKPMSolid

    return RKPMSolid(config, material, damage, levels)


def _example():
    return {"geometry": {"shape": "rectangle", "lower": [0.0, 0.0], "upper": [0.01, 0.006],
                         "spacing": 0.001}, "jitter": 0.2}


@hookimpl
def blastfsi_solids():
    return [Component("solid", "rkpm", RKPMSolidConfig, _build_rkpm,
                      "reproducing-kernel particle method with stabilised conforming nodal "
                      "integration on a point cloud", ForegroundSolid, example=_example)]
