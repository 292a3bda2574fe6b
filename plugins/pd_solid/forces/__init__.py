"""The force models of the PD body, one module each, behind :class:`.base.ForceModel`."""

from __future__ import annotations

from .base import ForceModel
from .pmb import PMBForces
from .semi_lagrangian import SemiLagrangianForces
from .total_lagrangian import TotalLagrangianForces

__all__ = ["ForceModel", "PMBForces", "SemiLagrangianForces", "TotalLagrangianForces",
           "force_model_for"]


def force_model_for(config) -> type[ForceModel]:
    """The force model of a PD config (``model``, and ``update`` for correspondence)."""
    if config.model == "bond_based":
        return PMBForces
    if config.update == "total_lagrangian":
        return TotalLagrangianForces
    return SemiLagrangianForces
