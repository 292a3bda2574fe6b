"""Material and damage-model objects: validation, history layout, calls into the kernels.

History is per material point (a PD bond or an RKPM node), double-buffered by the caller:

==============  ===========  ===================================================
name            shape        meaning
==============  ===========  ===================================================
``stress``      (3, 3)       unrotated Cauchy stress σ̂ [Pa]
``stretch``     (3, 3)       left stretch V (identity at rest)
``rotation``    (3, 3)       rotation R of the polar decomposition F = V R
``eqps``        ()           equivalent plastic strain ε̄p (``j2`` only)
==============  ===========  ===================================================

Setting the environment variable ``BLASTFSI_DEBUG=1`` checks shapes on entry and finiteness of
the stresses on exit of every call (off by default: the time loop trusts its inputs). It is read
when the material is built, as the integrator reads it (not at each of the step's calls).
"""

from __future__ import annotations

import logging

import numpy as np

from blastfsi.core import debug
from blastfsi.core.errors import SceneError
from blastfsi.core.interfaces import DamageModel, Material

from . import kernels
from .config import BrittleConfig, DuctileConfig, ElasticConfig, J2Config, lame

log = logging.getLogger(__name__)

#: relative tolerance of the radial-return Newton iteration (on σ_y0)
RETURN_TOL = 1e-13
RETURN_MAX_ITER = 50


def _check_call(vel_grad, old, new, cauchy_out, layout, planar):
    n = vel_grad.shape[0]
    if (vel_grad.ndim != 3 or vel_grad.shape[1] != vel_grad.shape[2]
            or vel_grad.shape[1] not in (2, 3)):
        raise ValueError(
            f"vel_grad must have shape (n, d, d) with d in (2, 3); got {vel_grad.shape}")
    if cauchy_out.shape != (n, 3, 3):
        raise ValueError(f"cauchy_out must have shape ({n}, 3, 3); got {cauchy_out.shape}")
    for buf, which in ((old, "old"), (new, "new")):
        for name, trail in layout.items():
            if name not in buf:
                raise ValueError(f"history {which!r} lacks {name!r}; build it with initial_history")
            if buf[name].shape != (n, *trail):
                raise ValueError(f"history {which}[{name!r}] has shape {buf[name].shape}, "
                                 f"expected {(n, *trail)}")
    if planar and not HypoelasticMaterial.is_planar(old):
        raise ValueError("update_stress_into(planar=True) with a history that is not plane "
                         "strain")


def _check_finite(cauchy_out, what):
    if not np.all(np.isfinite(cauchy_out)):
        bad = int(np.argwhere(~np.isfinite(cauchy_out).reshape(len(cauchy_out), -1).all(1))[0, 0])
        raise FloatingPointError(f"{what}: non-finite stress at material point {bad}")


class HypoelasticMaterial(Material):
    """Hypoelastic isotropic linear elasticity in the Green–Naghdi unrotated frame."""

    name = "elastic"
    #: ``update_stress_into`` takes ``planar`` (a 2D caller vouches for plane-strain histories)
    takes_planar = True

    def __init__(self, config: ElasticConfig):
        self.config = config
        self.density = float(config.density)
        self.youngs_modulus = float(config.youngs_modulus)
        self.poisson_ratio = float(config.poisson_ratio)
        self.lam, self.mu = lame(self.youngs_modulus, self.poisson_ratio)
        #: 3D bulk modulus K = λ + 2μ/3 [Pa]
        self.bulk_modulus = self.lam + 2.0 * self.mu / 3.0
        self._work = kernels.new_work()
        self._debug = debug.enabled()

    @property
    def shear_modulus(self) -> float:
        return self.mu

    def history_layout(self) -> dict[str, tuple]:
        return {"stress": (3, 3), "stretch": (3, 3), "rotation": (3, 3)}

    def initial_history(self, n: int) -> dict[str, np.ndarray]:
        if n < 0:
            raise ValueError(f"number of material points must be >= 0 (got {n})")
        eye = np.broadcast_to(np.eye(3), (n, 3, 3))
        hist = {"stress": np.zeros((n, 3, 3)), "stretch": eye.copy(), "rotation": eye.copy()}
        for name, trail in self.history_layout().items():
            if name not in hist:
                hist[name] = np.zeros((n, *trail))
        return hist

    @staticmethod
    def is_planar(history: dict) -> bool:
        """Every point's σ̂, V and R have the plane-strain form (no in-plane/out-of-plane
        coupling, V₃₃ = R₃₃ = 1): what ``planar=True`` vouches for."""
        for name in ("stress", "stretch", "rotation"):
            a = history[name]
            if np.any(a[:, :2, 2] != 0.0) or np.any(a[:, 2, :2] != 0.0):
                return False
        return bool(np.all(history["stretch"][:, 2, 2] == 1.0)
                    and np.all(history["rotation"][:, 2, 2] == 1.0))

    def update_stress_into(self, vel_grad, dt, old, new, cauchy_out, planar=False) -> None:
        """``planar`` True: ``old`` is plane strain at every point (``is_planar``), so 2D
        points skip the kernel's per-point test of it (the same numbers; 0.84 of the time on
        the PD plate, docs/benchmarks/pd_solid.md)."""
        if self._debug:
            _check_call(vel_grad, old, new, cauchy_out, self.history_layout(), planar)
        kernels.hypoelastic_update_into(
            vel_grad, float(dt), self.lam, self.mu, old["stress"], old["stretch"],
            old["rotation"], new["stress"], new["stretch"], new["rotation"], cauchy_out,
            self._work, planar)
        if self._debug:
            _check_finite(cauchy_out, self.name)


class J2Material(HypoelasticMaterial):
    """Hypoelastic J2 plasticity, radial return; linear or saturation-plus-linear hardening."""

    name = "j2"

    def __init__(self, config: J2Config):
        super().__init__(ElasticConfig(config.density, config.youngs_modulus,
                                       config.poisson_ratio))
        self.config = config
        self.sy0 = float(config.yield_stress)
        self.hardening = float(config.hardening_modulus)
        # linear hardening is the saturation law with σ_sat = σ_y0 and δ = 0 (one code path)
        self.ssat = float(config.saturation_stress if config.saturation_stress is not None
                          else config.yield_stress)
        self.rate = float(config.saturation_rate)

    def yield_stress(self, eqps):
        """σ_y(ε̄p) [Pa] (array or scalar)."""
        eqps = np.asarray(eqps, dtype=float)
        return (self.sy0 + (self.ssat - self.sy0) * (1.0 - np.exp(-self.rate * eqps))
                + self.hardening * eqps)

    def history_layout(self) -> dict[str, tuple]:
        layout = super().history_layout()
        layout["eqps"] = ()
        return layout

    def update_stress_into(self, vel_grad, dt, old, new, cauchy_out, planar=False) -> None:
        if self._debug:
            _check_call(vel_grad, old, new, cauchy_out, self.history_layout(), planar)
        kernels.j2_update_into(
            vel_grad, float(dt), self.lam, self.mu, self.sy0, self.hardening, self.ssat,
            self.rate, RETURN_TOL, RETURN_MAX_ITER,
            old["stress"], old["stretch"], old["rotation"], old["eqps"],
            new["stress"], new["stretch"], new["rotation"], new["eqps"], cauchy_out, self._work,
            planar)
        if self._debug:
            _check_finite(cauchy_out, self.name)


class DuctileDamage(DamageModel):
    """d = ramp(ε̄p; ε_th, ε_cr), irreversible. Needs a material with ``eqps`` history."""

    name = "ductile"
    #: history entries this model reads (a solid checks them against its material)
    requires_history = ("eqps",)

    def __init__(self, config: DuctileConfig):
        self.config = config
        self.eps_th = float(config.eps_th)
        self.eps_cr = float(config.eps_cr)

    def update_damage_into(self, cauchy, history, damage_old, damage_new) -> None:
        if "eqps" not in history:
            raise SceneError("damage", "the ductile damage model needs the plastic strain "
                             "'eqps', which this material does not carry", value=sorted(history),
                             hint="use material type = 'j2' or damage type = 'brittle'")
        kernels.ductile_damage_into(history["eqps"], self.eps_th, self.eps_cr, damage_old,
                                    damage_new)


class BrittleDamage(DamageModel):
    """d = ramp(σ_max/σ_cr; r_th, 1) (and −σ_min/σ_c with ``sigma_c``), irreversible."""

    name = "brittle"
    requires_history = ()
    r_cr = 1.0

    def __init__(self, config: BrittleConfig):
        self.config = config
        self.sigma_cr = float(config.sigma_cr)
        self.r_th = float(config.r_th)
        self.use_compression = config.sigma_c is not None
        self.sigma_c = float(config.sigma_c) if self.use_compression else 1.0

    def update_damage_into(self, cauchy, history, damage_old, damage_new) -> None:
        kernels.brittle_damage_into(cauchy, self.sigma_cr, self.r_th, self.r_cr,
                                    self.use_compression, self.sigma_c, damage_old, damage_new)


def check_compatible(material: Material, damage: DamageModel | None, path: str = "damage"):
    """Raise SceneError at construction if ``damage`` reads history ``material`` lacks."""
    if damage is None:
        return
    needed = getattr(damage, "requires_history", ())
    have = material.history_layout()
    missing = [k for k in needed if k not in have]
    if missing:
        raise SceneError(path, f"damage model {getattr(damage, 'name', type(damage).__name__)!r} "
                         f"needs history {missing} that material "
                         f"{getattr(material, 'name', type(material).__name__)!r} does not carry",
                         hint="use a plastic material (type = 'j2') or a stress-based damage "
                              "model (type = 'brittle')")
