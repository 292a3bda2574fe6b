"""Hook implementations of blastfsi-rigid (cheap to import: models load inside ``build``)."""

from __future__ import annotations

from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.interfaces import ForegroundSolid, GasModel
from blastfsi.core.registry import Component

from .config import RigidConfig, StiffenedGasConfig


def _build_rigid(config, material, damage, levels):
    from .model import RigidBody

    return RigidBody(config, material, damage, levels)


def _build_stiffened(config):
    from .gas import StiffenedGas

    return StiffenedGas(config)


def _rigid_example():
    """A small valid table: a 6 mm × 4 mm plate of 1 mm spacing, moving and spinning."""
    return {"geometry": {"shape": "rectangle", "lower": [0.0, 0.0], "upper": [0.006, 0.004],
                         "spacing": 0.001},
            "initial_velocity": [1.0, -0.5], "initial_angular_velocity": 3.0}


@hookimpl
def blastfsi_solids():
    return [Component("solid", "rigid", RigidConfig, _build_rigid,
                      "rigid body (x, y, θ) on a point cloud; forces projected on rigid modes",
                      ForegroundSolid, example=_rigid_example)]


@hookimpl
def blastfsi_gas_models():
    return [Component("gas", "stiffened", StiffenedGasConfig, _build_stiffened,
                      "stiffened gas p = (γ − 1) ρ e − γ p∞", GasModel,
                      example=lambda: {"gamma": 4.4, "p_inf": 6e8, "cv": 588.0})]
