"""Hook implementations of the finite-volume fluid (cheap to import: no numba here)."""

from __future__ import annotations

from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.interfaces import BackgroundSolver
from blastfsi.core.registry import Component

from .config import FVFluidConfig


def _build_fluid(config, levels, parts):
    from .model import FVFluid
    return FVFluid(config, levels, parts["gas"])


def _example():
    """A small valid scene table (used by the conformance suite)."""
    return {"lower": [0.0, 0.0], "upper": [0.1, 0.08], "cells": [12, 10],
            "regions": [{"shape": "disc", "center": [0.05, 0.04], "radius": 0.02,
                         "p": 1e6, "T": 600.0}],
            "boundaries": {"left": "slip", "right": "outflow", "bottom": "slip",
                           "top": "farfield"}}


@hookimpl
def blastfsi_background_solvers():
    return [Component("background", "fv_fluid", FVFluidConfig, _build_fluid,
                      "compressible Euler flow in cell averages: MUSCL + HLLC + SSP-RK2, "
                      "positivity-preserving first-order fallback", BackgroundSolver,
                      example=_example)]
