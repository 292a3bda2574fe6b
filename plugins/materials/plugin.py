"""Hook implementations of the built-in materials and damage models (cheap to import)."""

from __future__ import annotations

from blastfsi.core.hookspecs import hookimpl
from blastfsi.core.interfaces import DamageModel, Material
from blastfsi.core.registry import Component

from .config import BrittleConfig, DuctileConfig, ElasticConfig, J2Config


def _build_elastic(config):
    from .model import HypoelasticMaterial
    return HypoelasticMaterial(config)


def _build_j2(config):
    from .model import J2Material
    return J2Material(config)


def _build_ductile(config):
    from .model import DuctileDamage
    return DuctileDamage(config)


def _build_brittle(config):
    from .model import BrittleDamage
    return BrittleDamage(config)


_STEEL = {"density": 7800.0, "youngs_modulus": 200e9, "poisson_ratio": 0.3}


@hookimpl
def blastfsi_materials():
    return [
        Component("material", "elastic", ElasticConfig, _build_elastic,
                  "hypoelastic linear elasticity, Green–Naghdi unrotated frame", Material,
                  example=lambda: dict(_STEEL)),
        Component("material", "j2", J2Config, _build_j2,
                  "hypoelastic J2 plasticity, radial return, linear/saturation hardening",
                  Material, example=lambda: {**_STEEL, "yield_stress": 300e6,
                                             "hardening_modulus": 2e9}),
    ]


@hookimpl
def blastfsi_damage_models():
    return [
        Component("damage", "ductile", DuctileConfig, _build_ductile,
                  "ramp on equivalent plastic strain between eps_th and eps_cr", DamageModel,
                  example=lambda: {"eps_th": 0.2, "eps_cr": 0.25}),
        Component("damage", "brittle", BrittleConfig, _build_brittle,
                  "ramp on maximum principal stress (and compression with sigma_c)",
                  DamageModel, example=lambda: {"sigma_cr": 1e8, "sigma_c": 5e8}),
    ]
