"""Small builders shared by the tests (no blastfsi registry needed)."""

import numpy as np
from blastfsi_rigid.config import RigidConfig
from blastfsi_rigid.model import RigidBody

from blastfsi.core.config import from_mapping
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.materials.config import ElasticConfig
from blastfsi.plugins.materials.model import HypoelasticMaterial

# steel-like, SCENES.md (shared) style values; only rho and E are read by the rigid body
STEEL = HypoelasticMaterial(ElasticConfig(density=7850.0, youngs_modulus=200e9,
                                          poisson_ratio=0.3))

PLATE = {"shape": "rectangle", "lower": [0.0, 0.0], "upper": [0.006, 0.004], "spacing": 0.001}
DISC = {"shape": "annulus", "center": [0.01, 0.01], "r_inner": 0.0, "r_outer": 0.004,
        "spacing": 0.001}


def rigid(geometry=PLATE, rho_inf=0.5, levels=None, **keys):
    """A rigid body for the integrator levels ``levels``, by default those of the generalized-α
    with spectral radius ``rho_inf`` (the body reads them for its torque-arm correction)."""
    levels = levels or GeneralizedAlpha(rho_inf).levels
    return RigidBody(from_mapping(RigidConfig, {"geometry": geometry, **keys}), STEEL, None,
                     levels)


def pair_distances(x):
    diff = x[:, None, :] - x[None, :, :]
    return np.sqrt((diff ** 2).sum(axis=-1))


def run(system, dt, steps, rho_inf=0.5, passes=3):
    integ = GeneralizedAlpha(rho_inf=rho_inf, passes=passes)
    t = 0.0
    for _ in range(steps):
        integ.step(system, t, dt)
        t += dt
    return t


def alone(body):
    return UncoupledSystem(body.levels, solids=[body])
