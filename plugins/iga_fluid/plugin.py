"""Hook implementations of the IGA fluid and its gas models (cheap to import: no numba here)."""

from __future__ import annotations

from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.interfaces import BackgroundSolver
from blastfsi.core.registry import Component

from .config import IGAFluidConfig
from .gas import GasModel, IdealGasConfig


def _build_fluid(config, levels, parts):
    from .model import IGAFluid
    return IGAFluid(config, levels, parts["gas"])


def _build_ideal_gas(config):
    from .gas import IdealGas
    return IdealGas(config)


def _example():
    """A small valid scene table (used by the conformance suite)."""
    return {"lower": [0.0, 0.0], "upper": [0.1, 0.08], "elements": [6, 5], "degree": 2,
            "regions": [{"shape": "disc", "center": [0.05, 0.04], "radius": 0.02,
                         "p": 1e6, "T": 600.0}],
            "boundaries": {"left": "slip", "right": "outflow", "bottom": "slip",
                           "top": "outflow"}}


@hookimpl
def blastfsi_background_solvers():
    return [Component("background", "iga_fluid", IGAFluidConfig, _build_fluid,
                      "compressible flow in (p, u, T) on C^{p-1} B-splines/NURBS, "
                      "SUPG + YZβ discontinuity capturing", BackgroundSolver,
                      example=_example)]


@hookimpl
def blastfsi_gas_models():
    return [Component("gas", "ideal", IdealGasConfig, _build_ideal_gas,
                      "calorically perfect ideal gas p = rho R T", GasModel,
                      example=lambda: {"gamma": 1.4, "R": 287.05})]
