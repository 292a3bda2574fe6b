"""Hook implementations of the IGA fluid and its gas models (cheap to import: no numba here)."""

from __future__ import annotations

from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.interfaces import BackgroundSolver
from blastfsi.core.registry import Component

from .config import IGAFluidConfig
from .gas import GasModel, IdealGasConfig


def _build_fluid(config, time_config=None):
    from .model import IGAFluid
    return IGAFluid(config)


def _build_ideal_gas(config):
    from .gas import IdealGas
    return IdealGas(config)


@hookimpl
def blastfsi_background_solvers():
    return [Component("background", "iga_fluid", IGAFluidConfig, _build_fluid,
                      "compressible flow in (p, u, T) on C^{p-1} B-splines/NURBS, "
                      "SUPG + YZβ discontinuity capturing", BackgroundSolver)]


@hookimpl
def blastfsi_gas_models():
    return [Component("gas", "ideal", IdealGasConfig, _build_ideal_gas,
                      "calorically perfect ideal gas p = rho R T", GasModel)]
