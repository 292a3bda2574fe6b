"""Solid-only dynamics with the project's generalized-α integrator: wave speed, energy, the
checkerboard mode, the stable time step, J2 through the solid, body force, restart."""

import numpy as np
import pytest

from blastfsi.core.testing import omega_max

H = 1e-3  # 1 mm spacing


def wave_speed_error(pdh, h, width=0.008, length=0.16, rows=8, **kw):
    """Relative error of the measured P-wave speed in a bar held in uniaxial strain.

    An initial Gaussian velocity pulse of width ``width`` splits into two halves; the speed is the
    motion of the kinetic-energy centroid of the right-going half between two times (both after
    the halves separate, before the pulse reaches the end), over the plane-strain P-wave speed
    c_p = sqrt((λ + 2μ)/ρ) (y-velocity held at zero, so the exact speed is c_p).
    """
    x0 = length / 2

    def v0(X):
        return np.column_stack([np.exp(-((X[:, 0] - x0) / width) ** 2), np.zeros(len(X))])

    s = pdh.rectangle_solid((0, 0), (length, rows * h), h, initial_velocity=v0,
                            prescribed_velocity=[{"lower": [-1, -1], "upper": [1, 1],
                                                  "velocity": [0, 0], "components": [1]}], **kw)
    c = s.wave_speed()
    dt = s.stable_dt().dt
    n1 = int(round(1.5 * width / c / dt))
    n2 = n1 + int(round(0.035 / c / dt))   # 35 mm of travel
    X = s.reference_positions[:, 0]
    right = X > x0
    rec = {}

    def cb(k, t):
        if k + 1 in (n1, n2):
            e = s.masses * s.block.q[1][:, 0] ** 2
            rec[k + 1] = (t, np.sum(e[right] * X[right]) / np.sum(e[right]))

    pdh.run(s, n2, dt, callback=cb)
    (ta, xa), (tb, xb) = rec[n1], rec[n2]
    return (xb - xa) / (tb - ta) / c - 1.0


def test_wave_speed_within_two_percent_and_converging(pdh):
    e_coarse = wave_speed_error(pdh, 2 * H)
    e_fine = wave_speed_error(pdh, H)
    # acceptance: within 2 % at the default δ = 2.5h with the pulse resolved by 8 spacings
    assert abs(e_fine) <= 0.02, f"wave speed error {e_fine:+.4f} at h = 1 mm"
    # halving h at fixed pulse width: the dispersion error must at least halve
    assert abs(e_fine) <= 0.5 * abs(e_coarse), (e_coarse, e_fine)


@pytest.mark.parametrize("kw", [{"update": "semi_lagrangian"}, {"update": "total_lagrangian"},
                                {"model": "bond_based"}], ids=["sl", "tl", "pmb"])
def test_free_vibration_conserves_energy(pdh, kw):
    """First longitudinal mode of a free plate, 2000 steps at the default stable step:
    kinetic energy + stored energy (the accumulated stress work; the pair potential for PMB)
    constant to 0.5 %."""
    L, W = 0.02, 0.006
    s = pdh.rectangle_solid((0, 0), (L, W), H, **kw,
                            initial_velocity=lambda X: np.column_stack(
                                [np.cos(np.pi * X[:, 0] / L), np.zeros(len(X))]))
    e0 = pdh.kinetic(s)
    dev = []
    stored = []
    pdh.run(s, 2000, s.stable_dt().dt, callback=lambda k, t: (
        dev.append((pdh.kinetic(s) + s.strain_energy()) / e0 - 1.0),
        stored.append(s.strain_energy() / e0)))
    # the test can fail: the energy really moves between kinetic and stored forms
    assert max(stored) > 0.9
    assert np.max(np.abs(dev)) <= 0.005, f"energy drift {np.max(np.abs(dev)):.2e}"


def test_checkerboard_mode_does_not_grow(pdh):
    """A checkerboard velocity (the zero-energy mode of non-stabilised correspondence PD) is
    resisted: stored energy appears and the displacement stays bounded (a zero-energy mode
    would drift linearly for ever)."""
    s = pdh.rectangle_solid((0, 0), (0.012, 0.012), H)
    ij = np.round(s.reference_positions / H - 0.5).astype(int)
    sign = (-1.0) ** (ij[:, 0] + ij[:, 1])
    s.block.q[1][:, 0] = 1e-2 * sign     # 1 cm/s, arbitrary small amplitude
    s.block.q[1][:, 1] = 1e-2 * sign
    e0 = pdh.kinetic(s)
    amp, stored, total = [], [], []
    pdh.run(s, 1000, s.stable_dt().dt, callback=lambda k, t: (
        amp.append(np.abs(s.block.q[0]).max()), stored.append(s.strain_energy()),
        total.append(pdh.kinetic(s) + s.strain_energy())))
    amp = np.array(amp)
    assert max(stored) > 0.2 * e0            # a restoring force exists
    assert max(total) <= 1.0001 * e0         # no energy growth (ρ∞ = 0.5 damps this mode)
    # bounded: the modes beat (second-half peaks can exceed first-half ones somewhat), but a
    # zero-energy mode would drift to 1e-2 m/s × 1000 Δt ≈ 7e-7 m, 200× the amplitude seen
    assert amp[500:].max() <= 1.5 * amp[:500].max()
    assert amp.max() < 0.02 * 1e-2 * 1000 * s.stable_dt().dt


@pytest.mark.parametrize("kw", [{}, {"update": "total_lagrangian"}, {"model": "bond_based"},
                                {"support": "circular"}])
def test_stable_dt_against_power_iteration(pdh, kw):
    s = pdh.rectangle_solid((0, 0), (0.012, 0.008), H, **kw)
    w = omega_max(s)
    r = s.stable_dt().dt * w
    # 1.15: stability limit of ω·Δt for the 3-pass explicit generalized-α (ρ∞ = 0.5) on
    # ÿ = −ω²y, from the amplification matrix (docs/verification/pd_solid.md); 0.3: not wasteful
    assert 0.3 <= r <= 1.15, f"stable_dt·ω_max = {r:.3f}"


def test_time_step_past_the_limit_is_caught(pdh):
    """At 1.8/ω_max (past the 1.15 limit) a perturbed body blows up and check() says so; at the
    solid's own stable_dt the same body stays bounded."""
    from blastfsi.core.errors import InstabilityError

    def make():
        s = pdh.rectangle_solid((0, 0), (0.008, 0.008), H)
        rng = np.random.default_rng(5)
        s.block.q[1][...] = 1e-3 * rng.normal(size=s.block.shape)
        return s

    s = make()
    w = omega_max(s)
    with pytest.raises(InstabilityError, match="unstable at step"):
        pdh.run(s, 3000, 1.8 / w)
    s = make()
    e0 = pdh.kinetic(s)
    pdh.run(s, 300, s.stable_dt().dt)
    assert pdh.kinetic(s) + s.strain_energy() <= 1.01 * e0


def test_j2_uniaxial_strain_follows_the_analytic_curve(pdh):
    """Homogeneous uniaxial strain imposed on every point; the solid's point stress σ_xx follows
    K ε + (2/3) q(ε), q = 2Gε (elastic) or σ_y0 + 2GH/(3G + H)(ε − σ_y0/2G) (linear hardening),
    ε = ln(1 + e) (the hypoelastic law integrates D)."""
    from blastfsi.core.integrator import generalized_alpha_levels
    from blastfsi.plugins.materials.config import J2Config
    from blastfsi.plugins.materials.model import J2Material

    sy0, hard = 300e6, 2e9   # 300 MPa, 2 GPa: the materials suite's mild linear hardening
    mat = J2Material(J2Config(**pdh.STEEL, yield_stress=sy0, hardening_modulus=hard))
    s = pdh.rectangle_solid((0, 0), (0.008, 0.006), H, material=mat)
    X = s.reference_positions
    af = generalized_alpha_levels(0.5, 3).alpha_f
    steps, e_end, dt = 400, 0.02, 1e-7
    f = np.zeros_like(X)
    E, nu = pdh.STEEL["youngs_modulus"], pdh.STEEL["poisson_ratio"]
    G = E / (2 * (1 + nu))
    Kb = E / (3 * (1 - 2 * nu))
    worst = 0.0
    for k in range(steps):
        d0 = np.column_stack([e_end * k / steps * X[:, 0], np.zeros(len(X))])
        d1 = np.column_stack([e_end * (k + 1) / steps * X[:, 0], np.zeros(len(X))])
        s.block.qa[0][...] = d0 + af * (d1 - d0)
        s.internal_force_into(k * dt, dt, f)
        s.block.q[0][...] = d1
        s.accept_step((k + 1) * dt, dt)
        if (k + 1) % 40 == 0:
            eps = np.log(1 + e_end * (k + 1) / steps)
            q = 2 * G * eps if 2 * G * eps <= sy0 else \
                sy0 + 2 * G * hard / (3 * G + hard) * (eps - sy0 / (2 * G))
            want = Kb * eps + 2.0 / 3.0 * q
            got = s.point_stress()[:, 0, 0]
            worst = max(worst, np.abs(got / want - 1).max())
    assert worst <= 0.01, f"worst relative error {worst:.2e}"
    assert s.point_data()["plastic_strain"].min() > 0.0


def test_body_force_resultant(pdh):
    b = np.array([2e5, -7.85e4])   # N/m³ (≈ steel under 1 g in y, and a push in x)
    s = pdh.rectangle_solid((0, 0), (0.01, 0.006), H, body_force=list(b))
    rng = np.random.default_rng(4)
    s.block.qa[0][...] = 1e-4 * H * rng.normal(size=s.block.shape)
    f = np.zeros(s.block.shape)
    s.internal_force_into(0.0, 1e-7, f)
    np.testing.assert_allclose(f.sum(axis=0), b * s.volumes.sum(), rtol=1e-9,
                               atol=1e-9 * np.abs(f).sum())


def _j2(pdh):
    """The built-in J2, whose history the body vouches plane strain (materials.compat)."""
    from blastfsi.plugins.materials.config import J2Config
    from blastfsi.plugins.materials.model import J2Material
    return J2Material(J2Config(**pdh.STEEL, yield_stress=200e6, hardening_modulus=1e9))


def _restart_solid(pdh, **kw):
    return pdh.rectangle_solid((0, 0), (0.01, 0.006), H, **kw,
                               initial_velocity=lambda X: np.column_stack(
                                   [50 * (X[:, 0] - 0.005), 20 * np.sin(300 * X[:, 1])]))


@pytest.mark.parametrize("kw", [{}, {"update": "total_lagrangian"},
                                {"model": "bond_based", "critical_stretch": 1e-4}, "j2"])
def test_restart_is_bit_identical(pdh, kw):
    """"j2": with the built-in J2 the kernel skips its per-point plane-strain test (the body
    vouches for the history); a restart continues bit for bit all the same."""
    if kw == "j2":
        kw = {"material": _j2(pdh)}

    def make():
        return _restart_solid(pdh, **kw)

    dt = 5e-8
    a = make()
    pdh.run(a, 20, dt)
    state = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in a.state_dict().items()}
    pdh.run(a, 20, dt)
    b = make()
    b.load_state_dict(state)
    pdh.run(b, 20, dt)
    for key, value in a.state_dict().items():
        assert np.array_equal(np.asarray(value), np.asarray(b.state_dict()[key])), key
    if "critical_stretch" in kw:
        assert a.bond_damage.max() == 1.0    # bonds broke, and did so identically


def test_a_non_planar_history_is_refused_where_the_body_vouches(pdh):
    """A checkpoint whose bond history has an out-of-plane entry (no 2D run writes one) is
    refused by name, not updated as if it were plane strain."""
    from blastfsi.core.errors import CheckpointError
    a = _restart_solid(pdh, material=_j2(pdh))
    assert a.forces._planar == {"planar": True}
    pdh.run(a, 2, 5e-8)
    state = a.state_dict()
    state["history/rotation"][3, 0, 2] = 1e-3
    with pytest.raises(CheckpointError, match="PD body .* not plane strain"):
        _restart_solid(pdh, material=_j2(pdh)).load_state_dict(state)
