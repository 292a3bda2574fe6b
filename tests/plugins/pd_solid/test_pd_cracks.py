"""Fracture measures (``cracks``), symmetric pre-cracks, edge tractions, and the symmetry of a
centred impact on the shipped Kalthoff–Winkler plate."""

import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from blastfsi.plugins.geometry.cloud import rectangle
from blastfsi.plugins.pd_solid import cracks
from blastfsi.plugins.pd_solid.families import bonds_crossing, build_families

SCENES = Path(__file__).resolve().parents[3] / "examples" / "fracture"


def test_rayleigh_speed_against_the_known_ratios():
    # c_R/c_s = 0.9194 at ν = 1/4 (the root of the Rayleigh equation for κ = 1/3: a classic
    # value, e.g. Achenbach, Wave Propagation in Elastic Solids, §5.11) and 0.8741 at ν = 0
    assert cracks.rayleigh_speed(1.0, 0.25) == pytest.approx(0.9194, abs=1e-4)
    assert cracks.rayleigh_speed(1.0, 0.0) == pytest.approx(0.8741, abs=1e-4)


def test_crack_angle_and_length_of_a_straight_damage_line():
    cloud = rectangle((0, 0), (0.1, 0.1), 1e-3)
    X = cloud.positions
    tip = np.array([0.02, 0.05])
    a = math.radians(65.0)  # any angle: the line's own
    rel = X - tip
    dist_line = np.abs(rel[:, 0] * math.sin(a) - rel[:, 1] * math.cos(a))
    along = rel[:, 0] * math.cos(a) + rel[:, 1] * math.sin(a)
    d = ((dist_line < 0.6e-3) & (along > 0) & (along < 0.03)).astype(float)
    assert cracks.crack_angle(X, d, tip, +1, 0.002, 0.04) == pytest.approx(65.0, abs=1.0)
    mirror = cracks.mirror_map(X, 1, 0.05)
    assert cracks.crack_angle(X, d[mirror], tip, -1, 0.002, 0.04) == pytest.approx(65.0, abs=1.0)
    assert cracks.tip_distance(X, d, tip, +1, 0.1) == pytest.approx(0.03, abs=1.5e-3)
    assert cracks.mirror_asymmetry(d, mirror) == 1.0       # no image damaged
    both = np.maximum(d, d[mirror])
    assert cracks.mirror_asymmetry(both, mirror) == 0.0


def test_crack_angle_fits_the_straight_part_past_a_kink():
    """A crack that leaves the tip along the lattice diagonal (45°, 8 mm) and then runs straight
    at 62° (the shape of the PMB cracks, docs/verification/fracture.md): the line fit over the
    straight part gives 62° (a fit through the tip would mix in the kink: it reads low), the kink
    measure the first leg's 45°; points near the notch's line (another crack) are left out."""
    cloud = rectangle((0, 0), (0.1, 0.1), 0.5e-3)
    X = cloud.positions
    tip = np.array([0.02, 0.02])
    bend = tip + 0.008 * np.array([math.cos(math.radians(45)), math.sin(math.radians(45))])

    def on_segment(a, b):
        ab, ap = b - a, X - a
        t = np.clip(ap @ ab / (ab @ ab), 0.0, 1.0)
        return np.linalg.norm(ap - t[:, None] * ab, axis=1) < 0.3e-3

    far = bend + 0.06 * np.array([math.cos(math.radians(62)), math.sin(math.radians(62))])
    other = on_segment(tip + (0.01, 0.001), tip + (0.03, 0.003))   # 6° from the tip: excluded
    d = (on_segment(tip, bend) | on_segment(bend, far) | other).astype(float)
    # 62 and 45 are the constructed directions; 1° is the lattice's rendering of the lines
    assert cracks.crack_angle(X, d, tip, +1, 0.010, 0.050, min_polar=15.0) == \
        pytest.approx(62.0, abs=1.0)
    assert cracks.kink_angle(X, d, tip, +1, 0.001, 0.008) == pytest.approx(45.0, abs=1.0)
    # without the sector the other crack pulls the fit off the straight part
    assert abs(cracks.crack_angle(X, d, tip, +1, 0.010, 0.050) - 62.0) > 5.0


def test_path_angle_of_a_wide_crack_is_its_direction():
    """benchmarks/pd_fracture.py's path measure (--angles): damage bands 3 mm wide running at
    70° and at 86° (the fine Kalthoff–Winkler crack's direction, fracture.md §C.5) from the
    tip are read at their constructed angles."""
    sys.path.insert(0, str(SCENES.parents[1] / "benchmarks"))
    from pd_fracture import path_angle

    h = 0.5e-3
    X = rectangle((0, 0), (0.1, 0.1), h).positions
    tip = np.array([0.02, 0.02])
    for angle in (70.0, 86.0):
        a = math.radians(angle)
        rel = X - tip - (2e-3, 0.0)  # the band's line starts 2 mm right of the tip (as §C.5's)
        across = np.abs(rel[:, 0] * math.sin(a) - rel[:, 1] * math.cos(a))
        # rows 5 to 40 mm above the tip: each row cuts the band whole, right of the tip
        d = ((across < 1.5e-3) & (rel[:, 1] > 0.005) & (rel[:, 1] < 0.04)).astype(float)
        # 0.5°: the lattice's rendering of a line 70 rows long (one spacing over 35 mm is 0.8°)
        assert path_angle(X, d, tip, +1, h, 0.05) == pytest.approx(angle, abs=0.5)


def test_precrack_through_a_tip_between_four_nodes_is_cut_symmetrically():
    """A notch tip midway between four nodes: the diagonal bond through it used to be cut or not
    by rounding, so mirror-image notches got different cuts (the source of the asymmetry)."""
    cloud = rectangle((0, 0), (0.1, 0.2), 2.5e-3)
    X = cloud.positions
    fam = build_families(X, 2.5 * 2.5e-3, "rectangular")
    cut = (bonds_crossing(X, fam.pairs, (0.0, 0.075), (0.05, 0.075))
           | bonds_crossing(X, fam.pairs, (0.0, 0.125), (0.05, 0.125)))
    mirror = cracks.mirror_map(X, 1, 0.1)
    image = {tuple(sorted(p)) for p in mirror[fam.pairs[cut]]}
    assert image == {tuple(p) for p in fam.pairs[cut]}


def test_edge_traction_total_force(pdh):
    """The points of a traction box carry traction × box length in total (and nothing else)."""
    s = pdh.rectangle_solid((0, 0), (0.02, 0.01), 1e-3, model="bond_based",
                            tractions=[{"lower": [0, 0.009], "upper": [0.02, 0.01],
                                        "traction": [0.0, 3e6]}])
    f = np.empty((s.n, 2))
    s.internal_force_into(0.0, 1e-8, f)   # undeformed: the bond forces vanish
    assert f[:, 1].sum() == pytest.approx(3e6 * 0.02, rel=1e-12)
    assert np.count_nonzero(f[:, 1]) == 20  # the top row of a 20 × 10 grid


def _kw_sim(name, end):
    from blastfsi.core.scene import Scene
    from blastfsi.core.simulation import Simulation

    data = tomllib.loads((SCENES / name).read_text())
    data.pop("variants")
    data["time"]["end"] = end
    return Simulation(Scene.from_dict(data), write=False)


@pytest.mark.parametrize("name, end", [("kalthoff_winkler_pmb.toml", 9e-5),
                                       pytest.param("kalthoff_winkler.toml", 9e-5,
                                                    marks=pytest.mark.slow)])
def test_centred_impact_gives_a_symmetric_damage_field(name, end):
    """Acceptance: the shipped Kalthoff–Winkler plate (coarse level), struck between its
    notches: at most 1 % of the damaged points lack a damaged mirror image."""
    sim = _kw_sim(name, end)
    sim.run()
    solid = next(iter(sim.solids.values()))
    d = solid.damage()
    mirror = cracks.mirror_map(solid.reference_positions, 1, 0.1)
    # cracks grew (at 90 µs: correspondence 24 points, the G0 law on the mean cut at m = 3
    # shipped since session 10, fracture.md §C.9; the brittle variant 38 with
    # damaged_family_ratio = 0.01, 50 at 0; the PMB 52)
    assert np.count_nonzero(d >= cracks.DAMAGED) >= 20
    assert cracks.mirror_asymmetry(d, mirror) <= 0.01


def _fracture_scenes():
    """Each scene's default and variants; the fine levels (12 800 points and more) are slow."""
    for path in sorted(SCENES.glob("*.toml")):
        yield path, None
        for name in tomllib.loads(path.read_text()).get("variants", {}):
            marks = pytest.mark.slow if name in ("fine", "finest") else ()
            yield pytest.param(path, name, marks=marks)


@pytest.mark.parametrize("path, variant", list(_fracture_scenes()),
                         ids=lambda v: v.stem if isinstance(v, Path) else str(v))
def test_fracture_scenes_build(path, variant):
    """Every shipped fracture scene builds at each of its levels, with a positive stable step
    and its notch or pre-crack cut."""
    from blastfsi.core.scene import Scene
    from blastfsi.core.simulation import build_parts

    scene = Scene.from_toml(path, variants=[variant] if variant else [])
    _, solids, system = build_parts(scene)
    assert min(system.stable_dt()).dt > 0
    solid = next(iter(solids.values()))
    assert np.count_nonzero(solid.bond_damage == 1.0) > 0


def _mirrored_cloud(width, height, h):
    """A width × height rectangle's cell centres, centred on y = 0 with y = (k − (ny − 1)/2)·h:
    exactly antisymmetric (the geometry's lower + (k + ½)h rounds differently on the two sides)."""
    from blastfsi.plugins.geometry.cloud import PointCloud

    nx, ny = round(width / h), round(height / h)
    xs = (np.arange(nx) + 0.5) * h
    ys = (np.arange(ny) - 0.5 * (ny - 1)) * h
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pos = np.column_stack([gx.ravel(), gy.ravel()])
    return PointCloud(pos, np.full(len(pos), h * h), h)


def test_bond_order_is_mirror_canonical():
    """A point and its mirror image about y = 0 list mirrored bonds in the same order, so that
    every sum over a family runs term for term mirrored (``families.mirror_canonical_order``)."""
    cloud = _mirrored_cloud(0.012, 0.010, 1e-3)
    X = cloud.positions
    mirror = cracks.mirror_map(X, 1, 0.0)
    for support in ("rectangular", "circular"):
        fam = build_families(X, 3.3e-3, support)
        for i in range(len(X)):
            a = X[fam.neighbors[fam.offsets[i]:fam.offsets[i + 1]]] - X[i]
            k = mirror[i]
            b = X[fam.neighbors[fam.offsets[k]:fam.offsets[k + 1]]] - X[k]
            assert np.array_equal(a[:, 0], b[:, 0]) and np.array_equal(a[:, 1], -b[:, 1])
        # the reverse bond of every bond is the bond back
        owners = fam.owners()
        assert np.array_equal(fam.neighbors[fam.reverse], owners)
        assert np.array_equal(owners[fam.reverse], fam.neighbors)


def test_mirrored_setup_stays_bitwise_mirrored(pdh):
    """Correspondence + brittle, two notches and an impact between them, all mirrored about
    y = 0 on exactly mirrored points: after 150 steps (cracks grown from both tips) the
    displacement, velocity and damage fields are bitwise mirrored. With the bonds in index
    order instead (before issue #19's fourth session) the rounding of the sums differs between
    a point and its image: 1e-19 m by 100 steps on the Kalthoff–Winkler plate at h = 5 mm."""
    from blastfsi.plugins.materials.config import BrittleConfig, ElasticConfig
    from blastfsi.plugins.materials.model import BrittleDamage, HypoelasticMaterial

    h = 1e-3
    # 20 × 20 mm plate, notches from the left edge at y = ±4 mm to x = 8 mm, the edge between
    # them driven at 5 m/s; σ_cr = 400 MPa (the damage test's value: reached within the run)
    s = pdh.rectangle_solid(
        (0, -0.01), (0.02, 0.01), h, cloud=_mirrored_cloud(0.02, 0.02, h),
        material=HypoelasticMaterial(ElasticConfig(**pdh.STEEL)),
        damage=BrittleDamage(BrittleConfig(sigma_cr=400e6)),
        precracks=[{"start": [-1e-3, 0.004], "end": [0.008, 0.004]},
                   {"start": [-1e-3, -0.004], "end": [0.008, -0.004]}],
        prescribed_velocity=[{"lower": [-1, -0.0035], "upper": [0.002, 0.0035],
                              "velocity": [5.0, 0.0], "components": [0, 1]}])
    d0 = s.damage().copy()
    pdh.run(s, 150, s.stable_dt().dt)
    m = cracks.mirror_map(s.reference_positions, 1, 0.0)
    u, v, d = s.block.q[0], s.block.q[1], s.damage()
    assert np.count_nonzero(d - d0 >= 0.3) >= 4   # the cracks grew
    assert np.array_equal(u[:, 0], u[m, 0]) and np.array_equal(u[:, 1], -u[m, 1])
    assert np.array_equal(v[:, 0], v[m, 0]) and np.array_equal(v[:, 1], -v[m, 1])
    assert np.array_equal(d, d[m])


def test_symmetric_setup_away_from_y0_stays_bitwise_mirrored(pdh):
    """The same set-up as above written as a user would, on the shipped grid: the plate from the
    rectangle generator centred on y = 0.1 m (as the Kalthoff–Winkler plate), not on y = 0.
    The generator builds the nodes as exact offsets about the body's centre and the solid sums
    in that frame, so the fields stay bitwise mirrored about y = 0.1 (damage: 0 points
    unmirrored). Before (nodes at lower + (k + ½)h, sums in global coordinates) the points
    themselves were mirrored only to rounding, which no bond order can undo."""
    from blastfsi.plugins.materials.config import BrittleConfig, ElasticConfig
    from blastfsi.plugins.materials.model import BrittleDamage, HypoelasticMaterial

    h, yc = 1e-3, 0.1   # the Kalthoff–Winkler plate's mirror line
    s = pdh.rectangle_solid(
        (0, yc - 0.01), (0.02, yc + 0.01), h,
        material=HypoelasticMaterial(ElasticConfig(**pdh.STEEL)),
        damage=BrittleDamage(BrittleConfig(sigma_cr=400e6)),
        precracks=[{"start": [-1e-3, yc + 0.004], "end": [0.008, yc + 0.004]},
                   {"start": [-1e-3, yc - 0.004], "end": [0.008, yc - 0.004]}],
        prescribed_velocity=[{"lower": [-1, yc - 0.0035], "upper": [0.002, yc + 0.0035],
                              "velocity": [5.0, 0.0], "components": [0, 1]}])
    d0 = s.damage().copy()
    pdh.run(s, 150, s.stable_dt().dt)
    m = cracks.mirror_map(s.reference_positions, 1, yc)
    u, v, d = s.block.q[0], s.block.q[1], s.damage()
    assert np.count_nonzero(d - d0 >= 0.3) >= 4   # the cracks grew
    assert np.count_nonzero(d != d[m]) == 0
    assert np.array_equal(u[:, 0], u[m, 0]) and np.array_equal(u[:, 1], -u[m, 1])
    assert np.array_equal(v[:, 0], v[m, 0]) and np.array_equal(v[:, 1], -v[m, 1])


def test_rectangle_nodes_are_exact_offsets_about_the_centre():
    """The rectangle generator's body-frame nodes are exact mirror images across both centre
    lines, and origin + local is the global position to rounding."""
    from blastfsi.plugins.geometry.cloud import rectangle

    c = rectangle((0.0, 0.0), (0.1, 0.2), 1.25e-3)   # the fine Kalthoff–Winkler plate
    L = c.local_positions
    my = cracks.mirror_map(L, 1, 0.0)
    mx = cracks.mirror_map(L, 0, 0.0)
    assert np.array_equal(L[my, 1], -L[:, 1]) and np.array_equal(L[my, 0], L[:, 0])
    assert np.array_equal(L[mx, 0], -L[:, 0]) and np.array_equal(L[mx, 1], L[:, 1])
    # 1 ulp of the largest coordinate (0.2 m): the two frames are the same points
    np.testing.assert_allclose(c.origin + L, c.positions, rtol=0, atol=np.spacing(0.2))


def test_sector_stretch_reads_a_uniform_stretch_and_skips_broken_bonds():
    """benchmarks/pd_fracture.py --tip-stretch: under a uniform expansion e every bond's stretch
    is e exactly (|(1 + e)ξ|/|ξ| − 1), so every sector about the tip reads e/s0; with s0 below
    e every bond counts as broken (a G0-law bond past s0 stays open) and none is read."""
    sys.path.insert(0, str(SCENES.parents[1] / "benchmarks"))
    from pd_fracture import STRETCH_SECTORS, sector_stretch

    h = 1e-3
    X = rectangle((0, 0), (0.04, 0.04), h).positions
    delta = 2.5 * h
    pairs = build_families(X, delta, "rectangular").pairs
    tip = np.array([0.02, 0.02])
    e = 2e-3  # any small expansion
    u = e * (X - tip)
    got = sector_stretch(X, u, pairs, 4e-3, tip, +1, delta)
    assert len(got) == len(STRETCH_SECTORS) - 1
    # e/s0 = 0.5, to the rounding of the stretch's difference of lengths (1e-16 / 2e-3)
    assert got == pytest.approx([0.5] * len(got), rel=1e-9)
    assert all(math.isnan(v) for v in sector_stretch(X, u, pairs, 1e-3, tip, +1, delta))


def test_cut_energy_is_isotropic_in_the_circular_continuum_limit():
    """benchmarks/pd_fracture.py --cut-energy: Σ_{ξ·n>0} (ξ·n) ω over a family tends to the
    integral ∫_{ξ·n>0} (ξ·n) φ(|ξ|) dA, which for a radial kernel does not depend on n; the
    grid's square symmetry makes a normal at θ and at 90° − θ equal for both shapes."""
    sys.path.insert(0, str(SCENES.parents[1] / "benchmarks"))
    from pd_fracture import cut_energy

    # m = 16: 0.4 % from isotropic (measured 1.0039 at most), against 13.5 % at m = 2.5
    assert [cut_energy("circular", 16.0, a) for a in (10.0, 20.0, 30.0, 45.0)] == \
        pytest.approx([1.0] * 4, abs=0.005)
    assert cut_energy("circular", 2.5, 20.0) > 1.1
    for support in ("rectangular", "circular"):
        assert cut_energy(support, 2.5, 90.0) == pytest.approx(1.0, rel=1e-12)
        assert cut_energy(support, 2.5, 70.0) == pytest.approx(cut_energy(support, 2.5, 20.0),
                                                               rel=1e-12)


def test_rise_ramps_the_held_edge(tmp_path):
    """benchmarks/pd_fracture.py --rise: the held edge moves at v0·min(1, t_n/T) over each
    step, so its displacement after step k is Σ_{i<k} Δt_i v0 min(1, t_i/T), summed here from
    the run's own step times (history every step)."""
    sys.path.insert(0, str(SCENES.parents[1] / "benchmarks"))
    from pd_fracture import run

    rise, v0 = 1e-6, 16.0  # the scene's edge speed [m/s]
    run("kw_cc", "coarse", tmp_path, 1, end=2e-6, rise=rise)
    final = np.load(next(tmp_path.iterdir()) / "final.npz")
    X, t = final["positions"], np.concatenate([[0.0], final["history_times"]])
    held = (X[:, 0] < 0.01) & (np.abs(X[:, 1] - 0.1) < 0.0245)  # the scene's velocity box
    expected = np.cumsum(np.diff(t) * v0 * np.minimum(1.0, t[:-1] / rise))
    got = final["history_displacement"][:, held, 0].astype(float)
    assert held.sum() == 20  # 2 columns × the 10 rows between the notches at h = 5 mm
    assert len(t) > 5   # the ramp spans several steps (Δt ≈ 0.33 µs at h = 5 mm)
    # float32 storage: 6e-8 relative
    assert got == pytest.approx(np.repeat(expected[:, None], held.sum(), axis=1), rel=1e-6)
