"""Frozen attrs configurations of the materials and damage models (scene tables)."""

from __future__ import annotations

import attrs

from blastfsi.core.config import non_negative, positive


def _poisson(instance, attribute, value):
    if not (isinstance(value, (int, float)) and -1.0 < value < 0.5):
        raise ValueError(f"{attribute.name} must lie in (-1, 0.5) (got {value!r}); "
                         "0.5 is incompressible, which a hypoelastic explicit solid cannot take")


def _open_unit(instance, attribute, value):
    if not (isinstance(value, (int, float)) and 0.0 < value < 1.0):
        raise ValueError(f"{attribute.name} must lie in (0, 1) (got {value!r})")


@attrs.frozen
class ElasticConfig:
    """Hypoelastic linear elasticity (isotropic)."""

    density: float = attrs.field(validator=positive,
                                 metadata={"doc": "reference mass density", "units": "kg/m^3"})
    youngs_modulus: float = attrs.field(validator=positive,
                                        metadata={"doc": "Young's modulus E", "units": "Pa"})
    poisson_ratio: float = attrs.field(validator=_poisson,
                                       metadata={"doc": "Poisson's ratio ν in (-1, 0.5)"})


@attrs.frozen
class J2Config:
    """J2 plasticity: σ_y = σ_y0 + (σ_sat − σ_y0)(1 − exp(−δ ε̄p)) + H ε̄p.

    Without ``saturation_stress`` the hardening is linear, σ_y = σ_y0 + H ε̄p.
    """

    density: float = attrs.field(validator=positive,
                                 metadata={"doc": "reference mass density", "units": "kg/m^3"})
    youngs_modulus: float = attrs.field(validator=positive,
                                        metadata={"doc": "Young's modulus E", "units": "Pa"})
    poisson_ratio: float = attrs.field(validator=_poisson,
                                       metadata={"doc": "Poisson's ratio ν in (-1, 0.5)"})
    yield_stress: float = attrs.field(validator=positive,
                                      metadata={"doc": "initial yield stress σ_y0", "units": "Pa"})
    hardening_modulus: float = attrs.field(
        default=0.0, validator=non_negative,
        metadata={"doc": "linear hardening modulus H (dσ_y/dε̄p)", "units": "Pa"})
    saturation_stress: float | None = attrs.field(
        default=None, validator=positive,
        metadata={"doc": "saturation stress σ_sat ≥ σ_y0 (omit for linear hardening)",
                  "units": "Pa"})
    saturation_rate: float = attrs.field(
        default=0.0, validator=non_negative,
        metadata={"doc": "saturation exponent δ (needed with saturation_stress)"})

    def __attrs_post_init__(self):
        if self.saturation_stress is not None:
            if self.saturation_stress < self.yield_stress:
                raise ValueError(
                    f"saturation_stress ({self.saturation_stress!r}) must be at least "
                    f"yield_stress ({self.yield_stress!r}); raise it or omit it for linear "
                    "hardening")
            if self.saturation_rate <= 0.0:
                raise ValueError(
                    f"saturation_rate must be positive with saturation_stress (got "
                    f"{self.saturation_rate!r}); set saturation_rate = δ, e.g. 10")
        elif self.saturation_rate != 0.0:
            raise ValueError(
                f"saturation_rate = {self.saturation_rate!r} given without saturation_stress; "
                "add saturation_stress or remove saturation_rate")


@attrs.frozen
class DuctileConfig:
    """Ductile damage: linear ramp on ε̄p from ε_th (d = 0) to ε_cr (d = 1), irreversible."""

    eps_th: float = attrs.field(validator=non_negative,
                                metadata={"doc": "plastic strain where damage starts"})
    eps_cr: float = attrs.field(validator=positive,
                                metadata={"doc": "plastic strain of full damage (> eps_th)"})

    def __attrs_post_init__(self):
        if not self.eps_cr > self.eps_th:
            raise ValueError(f"eps_cr ({self.eps_cr!r}) must exceed eps_th ({self.eps_th!r})")


@attrs.frozen
class BrittleConfig:
    """Brittle damage: ramp on σ_max/σ_cr from r_th (d = 0) to 1 (d = 1), irreversible.

    With ``sigma_c`` the same ramp acts on −σ_min/σ_c in compression (σ_c a positive magnitude).
    """

    sigma_cr: float = attrs.field(validator=positive,
                                  metadata={"doc": "tensile strength σ_cr", "units": "Pa"})
    r_th: float = attrs.field(default=0.99, validator=_open_unit,
                              metadata={"doc": "stress ratio where the damage ramp starts"})
    sigma_c: float | None = attrs.field(
        default=None, validator=positive,
        metadata={"doc": "compressive strength magnitude (omit for tension only)",
                  "units": "Pa"})


def lame(youngs_modulus: float, poisson_ratio: float) -> tuple[float, float]:
    """(λ, μ) [Pa] from E [Pa] and ν."""
    e, nu = youngs_modulus, poisson_ratio
    lam = e * nu / ((1 + nu) * (1 - 2 * nu))
    mu = e / (2 * (1 + nu))
    return lam, mu
