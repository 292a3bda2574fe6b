"""Property tests (hypothesis): Hooke's law for small elastic increments; radial return lands on
the yield surface and is radial."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from blastfsi.plugins.materials.config import ElasticConfig, J2Config
from blastfsi.plugins.materials.model import HypoelasticMaterial, J2Material
from blastfsi.plugins.materials.reference import von_mises

# entries in [−1, 1]; magnitudes below 1e-6 snap to 0 (subnormal rates are not a material state)
finite = st.floats(-1.0, 1.0, allow_nan=False).map(lambda x: 0.0 if abs(x) < 1e-6 else x)
moduli = st.floats(1e6, 1e12)            # E from soft polymers to stiff ceramics [Pa]
poisson = st.floats(-0.9, 0.49)          # inside (−1, 0.5)
dims = st.sampled_from([2, 3])

SETTINGS = settings(max_examples=60, deadline=None)


def _hooke(D, lam, mu):
    """Hooke's law σ = λ tr(ε) I + 2μ ε for a d×d strain embedded in 3×3 (written here)."""
    eps = np.zeros((3, 3))
    d = D.shape[0]
    eps[:d, :d] = 0.5 * (D + D.T)
    return lam * np.trace(eps) * np.eye(3) + 2 * mu * eps


@SETTINGS
@given(e=moduli, nu=poisson, d=dims, seed=st.integers(0, 2**31 - 1),
       data=st.data())
def test_elastic_step_equals_hooke(mhelp, e, nu, d, seed, data):
    """One increment from rest (any prior rotation, any spin): σ = C : (D Δt) exactly, because
    the rotated isotropic response R(C:(RᵀDR))Rᵀ equals C:D."""
    m = HypoelasticMaterial(ElasticConfig(1000.0, e, nu))
    L = data.draw(arrays(float, (d, d), elements=finite))
    dt = 1e-4  # |D| Δt ≤ 1e-4: a small strain increment
    hist = m.initial_history(1)
    rng = np.random.default_rng(seed)
    hist["rotation"][0] = mhelp.random_rotation(rng, plane=d == 2)
    new = m.initial_history(1)
    out = np.zeros((1, 3, 3))
    m.update_stress_into(L[None], dt, hist, new, out)
    want = _hooke(L * dt, m.lam, m.mu)
    scale = max(np.max(np.abs(want)), 1e-300)
    if np.max(np.abs(L)) > 0:
        assert np.max(np.abs(out[0] - want)) <= 1e-12 * max(scale, e * 1e-4 * np.abs(L).max())


@SETTINGS
@given(e=moduli, nu=poisson, incs=st.lists(arrays(float, (3,), elements=finite), min_size=1,
                                          max_size=20))
def test_coaxial_elastic_increments_superpose(e, nu, incs):
    """Increments with fixed principal axes (diagonal D, no spin) add up to Hooke of the sum."""
    m = HypoelasticMaterial(ElasticConfig(1000.0, e, nu))
    hist = m.initial_history(1)
    new = m.initial_history(1)
    out = np.zeros((1, 3, 3))
    total = np.zeros((3, 3))
    dt = 1e-5
    for inc in incs:
        L = np.diag(inc)
        m.update_stress_into(L[None], dt, hist, new, out)
        hist, new = new, hist
        total += L * dt
    want = _hooke(total, m.lam, m.mu)
    assert np.max(np.abs(out[0] - want)) <= 1e-12 * e * max(np.abs(total).max(), 1e-300) * 50


@SETTINGS
@given(sy_ratio=st.floats(1e-4, 1e-2), hard_ratio=st.floats(0.0, 0.5),
       sat=st.booleans(), rate=st.floats(1.0, 200.0), eqps0=st.floats(0.0, 0.5),
       stress=arrays(float, (3, 3), elements=finite), L=arrays(float, (3, 3), elements=finite),
       amp=st.floats(0.0, 3.0), nu=poisson)
def test_radial_return_lands_on_yield_surface(sy_ratio, hard_ratio, sat, rate, eqps0, stress, L,
                                              amp, nu):
    e = 200e9
    sy0 = sy_ratio * e
    cfg = J2Config(1000.0, e, nu, yield_stress=sy0, hardening_modulus=hard_ratio * e,
                   saturation_stress=2 * sy0 if sat else None,
                   saturation_rate=rate if sat else 0.0)
    m = J2Material(cfg)
    hist = m.initial_history(1)
    s0 = 0.5 * (stress + stress.T) * sy0  # a prior stress of the order of the yield stress
    q0 = von_mises(s0)
    sy_old = float(m.yield_stress(eqps0))
    if q0 > sy_old:  # put the prior state on or inside the surface (a converged state)
        s0 = np.trace(s0) / 3 * np.eye(3) + (s0 - np.trace(s0) / 3 * np.eye(3)) * sy_old / q0
    hist["stress"][0] = s0
    hist["eqps"][0] = eqps0
    new = m.initial_history(1)
    out = np.zeros((1, 3, 3))
    dt = 1e-3
    # increments up to 3 yield strains: elastic, barely plastic and far outside the surface
    Lv = L * amp * (sy0 / e) / dt
    m.update_stress_into(Lv[None], dt, hist, new, out)
    q = von_mises(new["stress"][0])
    sy_new = float(m.yield_stress(new["eqps"][0]))
    assert new["eqps"][0] >= eqps0
    if new["eqps"][0] > eqps0:
        assert abs(q - sy_new) <= 1e-10 * sy_new
    else:
        assert q <= sy_new * (1 + 1e-12)
    # the Cauchy stress is the rotated unrotated stress; J2 is rotation invariant
    assert abs(von_mises(out[0]) - q) <= 1e-10 * max(q, sy0)
