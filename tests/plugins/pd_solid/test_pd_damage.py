"""Damage in the PD solid: a crack grows from a notch tip under dynamic loading, damage is
irreversible and enters the weights, free points, normalised mass loss, fragments."""

import numpy as np
import pytest

from blastfsi.plugins.pd_solid.fragments import solid_fragments

H = 1e-3
SIDE = 0.02                       # 20 mm square plate
NOTCH_Y, NOTCH_TIP = 0.010, 0.006  # notch from the left edge along y = 10 mm to x = 6 mm
V = 2.0                           # grip speed [m/s]


def notched_plate(pdh, **kw):
    return pdh.rectangle_solid(
        (0, 0), (SIDE, SIDE), H,
        precracks=[{"start": [-1e-3, NOTCH_Y], "end": [NOTCH_TIP, NOTCH_Y]}],
        prescribed_velocity=[
            {"lower": [-1, -1], "upper": [1, 2 * H], "velocity": [0, -V], "components": [1]},
            {"lower": [-1, SIDE - 2 * H], "upper": [1, 1], "velocity": [0, V],
             "components": [1]}], **kw)


def _brittle_plate(pdh):
    from blastfsi.plugins.materials.config import BrittleConfig, ElasticConfig
    from blastfsi.plugins.materials.model import BrittleDamage, HypoelasticMaterial

    # σ_cr = 400 MPa: reached at the notch tip after a few wave transits of the 2 m/s grips
    return notched_plate(pdh, material=HypoelasticMaterial(ElasticConfig(**pdh.STEEL)),
                         damage=BrittleDamage(BrittleConfig(sigma_cr=400e6)))


def _pmb_plate(pdh):
    # s0 = 2e-3: about 5× the strain of the grips' first wave (V/c ≈ 3.6e-4)
    return notched_plate(pdh, model="bond_based", critical_stretch=2e-3)


@pytest.mark.parametrize("make", [_brittle_plate, _pmb_plate], ids=["brittle", "pmb"])
def test_crack_grows_from_the_notch_tip(pdh, make):
    s = make(pdh)
    X = s.reference_positions
    d0 = s.damage().copy()
    first = np.full(s.n, -1)
    prev = [s.bond_damage.copy()]
    decreased = []

    def cb(k, t):
        new = (s.damage() - d0 >= 0.3) & (first < 0)
        first[new] = k
        bd = s.bond_damage
        decreased.append(bool(np.any(bd < prev[0])))
        prev[0] = bd.copy()

    pdh.run(s, 200, s.stable_dt().dt, callback=cb)
    hit = first >= 0
    assert hit.any(), "no damage grew"
    earliest = X[hit & (first == first[hit].min())]
    tip = np.array([NOTCH_TIP, NOTCH_Y])
    # the crack starts at the notch tip (within 2 spacings)
    assert np.linalg.norm(earliest - tip, axis=1).min() <= 2 * H, earliest
    # ... and runs ahead of it along the notch line by at least 5 spacings
    near_line = hit & (np.abs(X[:, 1] - NOTCH_Y) < 1.5 * H)
    assert X[near_line, 0].max() >= NOTCH_TIP + 5 * H
    # nothing new behind the tip on the pre-cut flanks
    behind = (X[:, 0] < NOTCH_TIP - 2 * H) & (np.abs(X[:, 1] - NOTCH_Y) < 1.5 * H)
    assert not np.any(hit & behind)
    assert not any(decreased), "bond damage decreased"
    assert s.mass_loss() >= 0.0


def test_damage_enters_the_weights(pdh):
    """Total Lagrangian: after bonds break, the reference weights carry (1 − d)."""
    from blastfsi.plugins.materials.config import BrittleConfig, ElasticConfig
    from blastfsi.plugins.materials.model import BrittleDamage, HypoelasticMaterial

    s = notched_plate(pdh, update="total_lagrangian",
                      material=HypoelasticMaterial(ElasticConfig(**pdh.STEEL)),
                      damage=BrittleDamage(BrittleConfig(sigma_cr=400e6)))
    pdh.run(s, 120, s.stable_dt().dt)
    d = s.bond_damage[s.fam.pair_of]
    assert (d > 0).sum() > (s.fam.n_directed * 0.01)
    np.testing.assert_allclose(s._omega_ref, (1 - d) * s._omega0_ref, rtol=0, atol=1e-15)
    # families the damaged-family test left with a gradient along one line (rank < 2) keep a
    # finite stress: F = I across the direction they cannot see (with F singular there,
    # L = Ḟ F⁻¹ was not finite: the stress check stopped this run at step ~100)
    assert (s.forces._rank < 2).any()
    assert np.isfinite(s.point_stress()).all()


def _isolate(h, cx, cy, half):
    """Four pre-crack segments around the square of half-side ``half`` centred at (cx, cy).

    Centre and half-side sit slightly off the grid so no corner lies on a bond (a bond through a
    segment's end does not count as crossing it)."""
    a, b = (cx - half, cy - half), (cx + half, cy + half)
    return [{"start": [a[0], a[1]], "end": [b[0], a[1]]},
            {"start": [b[0], a[1]], "end": [b[0], b[1]]},
            {"start": [b[0], b[1]], "end": [a[0], b[1]]},
            {"start": [a[0], b[1]], "end": [a[0], a[1]]}]


def test_free_point_mass_loss_and_fragments(pdh):
    # one point (at 4.5, 4.5 mm) cut out entirely: all its bonds broken -> free, d = 1
    s = pdh.rectangle_solid((0, 0), (0.01, 0.01), H,
                            precracks=_isolate(H, 4.5e-3 + 0.03 * H, 4.5e-3 - 0.02 * H, 0.51 * H))
    X = s.reference_positions
    i = int(np.argmin(np.linalg.norm(X - [4.5e-3, 4.5e-3], axis=1)))
    assert s.free[i] and s.free.sum() == 1
    d = s.damage()
    assert d[i] == 1.0
    assert s.mass_loss() == pytest.approx(s.masses[i] / s.masses.sum(), rel=1e-14)
    s.block.q[1][...] = [1.0, 0.0]
    s.block.q[1][i] = [0.0, 3.0]
    fr = solid_fragments(s)
    assert fr.count == 2
    assert sorted(fr.sizes) == [1, s.n - 1]
    k = fr.labels[i]
    np.testing.assert_allclose(fr.velocities[k], [0.0, 3.0])
    np.testing.assert_allclose(fr.velocities[1 - k], [1.0, 0.0])
    np.testing.assert_allclose(fr.masses.sum(), s.masses.sum(), rtol=1e-14)


def test_free_point_fraction_breaks_remaining_bonds(pdh):
    # a 2×2 block cut out: each of its points keeps 3 of its 24 bonds (87.5 % broken)
    cut = _isolate(H, 5e-3 + 0.03 * H, 5e-3 - 0.02 * H, 1.01 * H)
    kept = pdh.rectangle_solid((0, 0), (0.01, 0.01), H, precracks=cut)
    assert kept.free.sum() == 0 and solid_fragments(kept).count == 2
    # with free_point_fraction = 0.8 they are free, their last bonds break: 4 + 1 fragments
    freed = pdh.rectangle_solid((0, 0), (0.01, 0.01), H, precracks=cut,
                                free_point_fraction=0.8)
    assert freed.free.sum() == 4
    assert solid_fragments(freed).count == 5
