"""Registers the built-in couplings: strong, penalty, damaged_penalty."""

from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.interfaces import CouplingOperator
from blastfsi.core.registry import Component

from .config import DamagedPenaltyConfig, PenaltyConfig, StrongConfig


def _strong(config, levels):
    from .strong import StrongCoupling

    return StrongCoupling(config, levels)


def _penalty(config, levels):
    from .penalty import PenaltyCoupling

    return PenaltyCoupling(config, levels)


@hookimpl
def blastfsi_couplings():
    return [
        Component("coupling", "strong", StrongConfig, _strong,
                  "solid velocity slaved to the background basis (paper Eq. 20)",
                  CouplingOperator, example=dict),
        Component("coupling", "penalty", PenaltyConfig, _penalty,
                  "volumetric penalty C = beta E dt / h^2 (paper Eq. 21-23)", CouplingOperator,
                  example=dict),
        Component("coupling", "damaged_penalty", DamagedPenaltyConfig, _penalty,
                  "volumetric penalty weighted by (1 - d)", CouplingOperator, example=dict),
    ]
