"""The RKPM solid as a plugin: registry, conformance suite, damage as stress degradation,
checkpoint round trip, bad input."""

import numpy as np
import pytest

from blastfsi.core.config import from_mapping
from blastfsi.core.errors import SceneError
from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.registry import get_registry
from blastfsi.core.testing import SolidConformance
from blastfsi.plugins.materials.config import BrittleConfig, DuctileConfig
from blastfsi.plugins.materials.model import BrittleDamage, DuctileDamage
from blastfsi.plugins.rkpm_solid.config import RKPMSolidConfig

LEVELS = GeneralizedAlpha().levels   # the step levels of the scene defaults (ρ∞ = 0.5, 3 passes)

GEOM = {"shape": "rectangle", "lower": [0.0, 0.0], "upper": [0.01, 0.006], "spacing": 0.001}


class TestRKPMConformance(SolidConformance):
    def make(self, levels):
        reg = get_registry()
        mat = reg.build("material", "elastic", from_mapping(
            reg.get("material", "elastic").config,
            {"density": 7800.0, "youngs_modulus": 200e9, "poisson_ratio": 0.3}))
        cfg = from_mapping(RKPMSolidConfig, {"geometry": GEOM, "jitter": 0.2,
                                             "integration": "scni"})
        return reg.build("solid", "rkpm", cfg, mat, None, levels)


def test_registered():
    assert "rkpm" in get_registry().names("solid")


def test_bad_tables():
    with pytest.raises(SceneError, match="did you mean 'support_factor'"):
        from_mapping(RKPMSolidConfig, {"geometry": GEOM, "suport_factor": 2.0}, "bodies[0].solid")
    with pytest.raises(SceneError, match="integration"):
        from_mapping(RKPMSolidConfig, {"geometry": GEOM, "integration": "gauss"},
                     "bodies[0].solid")


def test_ductile_damage_needs_plastic_material(make_solid, steel):
    with pytest.raises(SceneError, match="eqps"):
        make_solid(damage=DuctileDamage(DuctileConfig(0.2, 0.25)))


def test_damage_degrades_stress(make_solid):
    """Brittle damage at a tiny strength: after one committed step every cell in tension is
    broken and the internal force of the same deformation drops by (1 − d) = 0."""
    dmg = BrittleDamage(BrittleConfig(sigma_cr=1e3))  # 1 kPa: any strain breaks it
    s = make_solid(damage=dmg, integration="scni")
    # a uniform expansion puts every cell in tension (σ1 = (λ + μ) · 2e-3 ≫ 1 kPa)
    g = 1e-3 * s.reference_positions
    s.block.q[0][...] = g
    s.block.qa[0][...] = g
    out = np.empty((s.n, 2))
    s.internal_force_into(0.0, 1e-6, out)
    assert np.abs(out).max() > 0
    s.accept_step(1e-6, 1e-6)
    assert np.all(s.damage() == 1.0)
    assert s.mass_loss() == 1.0
    s.internal_force_into(1e-6, 1e-6, out)
    assert np.abs(out).max() == 0.0


def test_state_roundtrip_after_steps(make_solid):
    from blastfsi.core.integrator import GeneralizedAlpha
    from blastfsi.core.system import UncoupledSystem

    def run(s, steps, t0=0.0):
        sysm = UncoupledSystem(LEVELS, solids=[s])
        gi = GeneralizedAlpha(0.5, 3)
        dt = s.stable_dt().dt
        t = t0
        for _ in range(steps):
            gi.step(sysm, t, dt)
            t += dt
        return t

    a = make_solid(upper=(0.5, 0.3), h=0.05, initial_velocity=(1.0, -2.0), jitter=0.2)
    rng = np.random.default_rng(11)
    a.block.q[1][...] += rng.normal(size=a.block.shape)
    t = run(a, 20)
    state = {k: np.array(v, copy=True) for k, v in a.state_dict().items()}
    b = make_solid(upper=(0.5, 0.3), h=0.05, initial_velocity=(1.0, -2.0), jitter=0.2)
    b.load_state_dict(state)
    run(a, 15, t)
    run(b, 15, t)
    assert np.array_equal(a.block.q[0], b.block.q[0])
    assert a.strain_energy() == b.strain_energy()
    # the body vouches for a plane-strain history (materials.compat): one out-of-plane entry in
    # a checkpoint, which no 2D run writes, is refused by name, not updated as if planar
    from blastfsi.core.errors import CheckpointError
    assert b._planar == {"planar": True}
    state["history/stretch"][2, 1, 2] = 1e-6
    c = make_solid(upper=(0.5, 0.3), h=0.05, initial_velocity=(1.0, -2.0), jitter=0.2)
    with pytest.raises(CheckpointError, match="RKPM body .* not plane strain"):
        c.load_state_dict(state)
