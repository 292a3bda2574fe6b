"""Shared builders for the material tests (helpers reach tests through the ``mhelp`` fixture,
since the suite runs with ``--import-mode=importlib``)."""

import types

import numpy as np
import pytest
import scipy.linalg

from blastfsi.plugins.materials.config import ElasticConfig, J2Config
from blastfsi.plugins.materials.model import HypoelasticMaterial, J2Material

# steel-like parameters (round numbers, not a calibration): E = 200 GPa, ν = 0.3, ρ = 7800 kg/m³
STEEL = dict(density=7800.0, youngs_modulus=200e9, poisson_ratio=0.3)


@pytest.fixture
def elastic():
    return HypoelasticMaterial(ElasticConfig(**STEEL))


@pytest.fixture
def j2_linear():
    # σ_y0 = 300 MPa, H = 2 GPa (1% of E): a mild linear hardening
    return J2Material(J2Config(**STEEL, yield_stress=300e6, hardening_modulus=2e9))


@pytest.fixture
def j2_saturation():
    # σ_y0 = 300 MPa → σ_sat = 500 MPa with δ = 20, plus H = 1 GPa
    return J2Material(J2Config(**STEEL, yield_stress=300e6, hardening_modulus=1e9,
                               saturation_stress=500e6, saturation_rate=20.0))


def random_rotation(rng, plane=False):
    """A random proper rotation (expm of a random skew matrix); about e3 when ``plane``."""
    if plane:
        a = rng.uniform(-np.pi, np.pi)
        w = np.array([[0, -a, 0], [a, 0, 0], [0, 0, 0]])
    else:
        v = rng.normal(size=3)
        w = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return scipy.linalg.expm(w)


def random_stretch(rng, plane=False, amp=0.05):
    """A random symmetric positive stretch near I (in-plane only when ``plane``)."""
    a = rng.uniform(-amp, amp, size=(3, 3))
    a = 0.5 * (a + a.T)
    if plane:
        a[2, :] = 0.0
        a[:, 2] = 0.0
    return np.eye(3) + a


def random_state(rng, n, d, scale=200e6):
    """Random history: stress (n,3,3) [Pa], stretch, rotation, eqps (n,)."""
    plane = d == 2
    s = rng.uniform(-scale, scale, size=(n, 3, 3))
    s = 0.5 * (s + s.transpose(0, 2, 1))
    if plane:
        s[:, 0, 2] = s[:, 2, 0] = s[:, 1, 2] = s[:, 2, 1] = 0.0
    v = np.stack([random_stretch(rng, plane) for _ in range(n)])
    r = np.stack([random_rotation(rng, plane) for _ in range(n)])
    e = rng.uniform(0.0, 0.1, size=n)
    return s, v, r, e


@pytest.fixture(scope="session")
def mhelp():
    """random_rotation, random_stretch, random_state."""
    return types.SimpleNamespace(random_rotation=random_rotation, random_stretch=random_stretch,
                                 random_state=random_state)
