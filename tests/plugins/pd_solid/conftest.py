"""Shared builders for the PD solid tests, reached through the ``pdh`` fixture (the suite runs
with ``--import-mode=importlib``, so test modules do not import each other)."""

from __future__ import annotations

import types

import numpy as np
import pytest

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.interfaces import Material

# steel-like round numbers (not a calibration): E = 200 GPa, ν = 0.3, ρ = 7800 kg/m³
STEEL = dict(density=7800.0, youngs_modulus=200e9, poisson_ratio=0.3)


class SmallStrainElastic(Material):
    """Test-only linear elastic law: σ_{n+1} = σ_n + Δt (λ tr D I + 2μ D), D = sym L, no rotation.

    Plane strain (D₃₃ = 0, σ₃₃ = λ tr D Δt accumulated). Independent of plugins/materials.
    """

    def __init__(self, density=7800.0, youngs_modulus=200e9, poisson_ratio=0.3):
        self.density = density
        self.youngs_modulus = youngs_modulus
        self.poisson_ratio = poisson_ratio
        e, nu = youngs_modulus, poisson_ratio
        self.lam = e * nu / ((1 + nu) * (1 - 2 * nu))
        self.mu = e / (2 * (1 + nu))

    def history_layout(self):
        return {"stress": (3, 3)}

    def initial_history(self, n):
        return {"stress": np.zeros((n, 3, 3))}

    def update_stress_into(self, vel_grad, dt, old, new, cauchy_out):
        d = np.zeros((len(vel_grad), 3, 3))
        d[:, :2, :2] = 0.5 * (vel_grad + np.transpose(vel_grad, (0, 2, 1)))
        tr = d[:, 0, 0] + d[:, 1, 1]
        rate = 2 * self.mu * d
        rate[:, 0, 0] += self.lam * tr
        rate[:, 1, 1] += self.lam * tr
        rate[:, 2, 2] += self.lam * tr
        new["stress"][...] = old["stress"] + dt * rate
        cauchy_out[...] = new["stress"]

    def energy_density(self, sigma):
        """½ σ : C⁻¹ : σ for the 3×3 stresses (n, 3, 3) [J/m³] (3D isotropic compliance)."""
        e, nu = self.youngs_modulus, self.poisson_ratio
        tr = np.trace(sigma, axis1=1, axis2=2)
        eps = ((1 + nu) * sigma - nu * tr[:, None, None] * np.eye(3)) / e
        return 0.5 * np.einsum("pab,pab->p", sigma, eps)


def solid_config(geometry, **kw):
    from blastfsi.plugins.pd_solid.config import PDSolidConfig

    return from_mapping(PDSolidConfig, {"geometry": geometry, **kw}, "solid")


def rectangle_solid(lower, upper, h, material=None, damage=None, cloud=None, rho_inf=0.5, **kw):
    from blastfsi.plugins.pd_solid.model import PDSolid

    cfg = solid_config({"shape": "rectangle", "lower": list(lower), "upper": list(upper),
                        "spacing": h}, **kw)
    levels = GeneralizedAlpha(rho_inf=rho_inf).levels
    return PDSolid(cfg, material or SmallStrainElastic(), damage, levels, cloud=cloud)


def jittered_cloud(lower, upper, h, jitter, seed):
    """A rectangle's cloud with every node moved by up to ``jitter``·h in each direction."""
    from blastfsi.plugins.geometry import cloud as geometry

    cloud = geometry.rectangle(lower, upper, h)
    rng = np.random.default_rng(seed)
    pos = cloud.positions + rng.uniform(-jitter, jitter, cloud.positions.shape) * h
    return geometry.PointCloud(pos, cloud.volumes.copy(), cloud.spacing)


def run(solid, steps, dt, rho_inf=0.5, passes=3, callback=None):
    """Advance a solid alone with the project's generalized-α integrator."""
    from blastfsi.core.system import UncoupledSystem

    integ = GeneralizedAlpha(rho_inf=rho_inf, passes=passes)
    assert solid.levels.alpha_f == integ.levels.alpha_f, "build the solid with this rho_inf"
    system = UncoupledSystem(solid.levels, solids=[solid])
    t = 0.0
    for k in range(steps):
        integ.step(system, t, dt)
        t += dt
        solid.check(k, t, dt)
        if callback is not None:
            callback(k, t)
    return t


def kinetic(solid):
    v = solid.block.q[1]
    return 0.5 * float(np.sum(solid.masses[:, None] * v * v))


@pytest.fixture(autouse=True)
def _one_numba_thread():
    """Run these small problems on one numba thread: on the shared 2-core CI machine the
    thread barriers of ~15 parallel kernels per evaluation cost more than they save (4× here)."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(1)
    yield
    numba.set_num_threads(before)


@pytest.fixture(scope="session")
def pdh():
    """Stateless helpers (session scope: safe under hypothesis)."""
    return types.SimpleNamespace(
        STEEL=STEEL, SmallStrainElastic=SmallStrainElastic, solid_config=solid_config,
        rectangle_solid=rectangle_solid, jittered_cloud=jittered_cloud, run=run,
        kinetic=kinetic)
