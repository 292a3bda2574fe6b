"""s0 from G0 on the family's mean cut over crack directions (``fracture_energy_cut = "mean"``).

The axis calibration (test_pd_stretch_breaking.py) makes G0 hold for a crack along the grid's
y axis. The mean cut is the orientation average of the energy a straight cut releases,
mean_n Σ_{ξ·n>0} (ξ·n) w_j = Σ_j |ξ| w_j / π. Checked here against a quadrature over the
cut's direction, against the continuum limits of the two family shapes (an isotropic disc:
mean = axis; the tensor-product square: the ratio of two plane integrals by scipy), and
against the hand calibration of docs/verification/fracture.md §C.7 (G0/1.101).
"""

import math

import numpy as np
import pytest
from scipy import integrate

from blastfsi.core.config import from_mapping
from blastfsi.core.errors import SceneError
from blastfsi.plugins.pd_solid.config import PDSolidConfig
from blastfsi.plugins.pd_solid.forces.stretch import cut_moment
from blastfsi.plugins.pd_solid.kernels import cubic_spline

G0 = 22170.0  # J/m², the Kalthoff–Winkler scenes' value


def _family(support, m):
    """The bulk family of a unit grid at horizon ratio m, built here from the lattice offsets
    (|a|, |b| ≤ m, or |ξ| ≤ m), with the correspondence kernel's weights."""
    k = math.floor(m)
    a, b = np.meshgrid(np.arange(-k, k + 1.0), np.arange(-k, k + 1.0), indexing="ij")
    xi = np.stack([a.ravel(), b.ravel()], axis=1)
    r = np.hypot(xi[:, 0], xi[:, 1])
    keep = (r > 0) & ((r <= m) if support == "circular" else True)
    xi = xi[keep]
    if support == "rectangular":
        w = np.array([cubic_spline(x / m) * cubic_spline(y / m) for x, y in xi])
    else:
        w = np.array([cubic_spline(math.hypot(x, y) / m) for x, y in xi])
    return xi, w


def _ratio(support, m):
    xi, w = _family(support, m)
    return cut_moment(xi, w, "mean") / cut_moment(xi, w, "axis")


@pytest.mark.parametrize("support", ["rectangular", "circular"])
def test_mean_cut_is_the_average_over_crack_directions(support):
    """The closed form against the cut's energy summed bond by bond for 4000 normals over the
    circle (midpoint rule on a periodic, piecewise-linear function: error O(N⁻²), ~1e-7)."""
    xi, w = _family(support, 2.5)
    theta = (np.arange(4000) + 0.5) * (2 * math.pi / 4000)
    proj = np.cos(theta)[:, None] * xi[None, :, 0] + np.sin(theta)[:, None] * xi[None, :, 1]
    average = float(np.mean(np.sum(np.maximum(proj, 0.0) * w, axis=1)))
    assert cut_moment(xi, w, "mean") == pytest.approx(average, rel=1e-6)
    # the axis cut is the same sum at θ = 0
    assert cut_moment(xi, w, "axis") == pytest.approx(float(np.sum(np.maximum(xi[:, 0], 0) * w)))


def test_mean_over_axis_at_the_kalthoff_winkler_families():
    """§C.7's table (the mean of the cut energy over its direction: 1.101 rectangular, 1.114
    circular at m = 2.5), recomputed from its by-angle sums."""
    assert _ratio("rectangular", 2.5) == pytest.approx(1.101, abs=5e-4)
    assert _ratio("circular", 2.5) == pytest.approx(1.114, abs=5e-4)


def _square_continuum_ratio():
    """The tensor-product kernel's continuum family (the unit square, w = φ(a)φ(b)): the mean
    cut over the axis cut, (1/π)∬|ξ| w / ∬_{a>0} a w."""
    opts = dict(epsabs=1e-12, epsrel=1e-12)
    mean = integrate.dblquad(lambda b, a: math.hypot(a, b) * cubic_spline(a) * cubic_spline(b),
                             -1, 1, -1, 1, **opts)[0] / math.pi
    axis = integrate.dblquad(lambda b, a: a * cubic_spline(a) * cubic_spline(b),
                             0, 1, -1, 1, **opts)[0]
    return mean / axis


@pytest.mark.parametrize("support", ["rectangular", "circular"])
def test_the_lattice_anisotropy_converges_to_the_continuum_family(support):
    """As m grows the discrete family tends to its continuum: the disc is isotropic (mean cut =
    axis cut), the square has its own anisotropy (0.9968, the axis cut slightly the dearer).
    The lattice's excess over the limit falls at second order (the midpoint rule on a kernel
    of bounded second derivative): by 3.5–4.5 per doubling of m from 8 to 32."""
    limit = 1.0 if support == "circular" else _square_continuum_ratio()
    if support == "rectangular":
        assert limit == pytest.approx(0.99679, abs=1e-5)
    excess = [_ratio(support, m) - limit for m in (8, 16, 32)]
    assert all(e > 0 for e in excess)
    assert 3.5 < excess[0] / excess[1] < 4.5 and 3.5 < excess[1] / excess[2] < 4.5
    assert abs(excess[2]) < 1.5e-3


def _kw_solid(pdh, **kw):
    """A piece of the fine Kalthoff–Winkler plate: its steel (E = 190 GPa, ν = 1/4) and spacing
    1.25 mm; s0 depends on the bulk family, the material and h only."""
    mat = pdh.SmallStrainElastic(density=8000.0, youngs_modulus=190e9, poisson_ratio=0.25)
    return pdh.rectangle_solid((0, 0), (0.03, 0.03), 1.25e-3, material=mat, **kw)


def test_mean_cut_reproduces_the_hand_calibration_of_c7(pdh):
    """§C.7 ran the fine plate with G0/1.101 = 20 137 J/m² on the axis cut: s0 = 8.85e-3
    (its table). The mean cut at G0 gives the same s0, and the axis one 9.29e-3 (§C.4)."""
    mean = _kw_solid(pdh, fracture_energy=G0, fracture_energy_cut="mean").forces.critical_stretch
    axis = _kw_solid(pdh, fracture_energy=G0).forces.critical_stretch
    hand = _kw_solid(pdh, fracture_energy=20137.0).forces.critical_stretch
    assert mean == pytest.approx(8.85e-3, abs=5e-6)
    assert axis == pytest.approx(9.29e-3, abs=5e-6)
    assert mean == pytest.approx(hand, rel=5e-5)  # 20 137 is G0/1.101 rounded to 1 J/m²
    assert axis / mean == pytest.approx(math.sqrt(_ratio("rectangular", 2.5)), rel=1e-12)


def test_pmb_reads_the_cut(pdh):
    """The bond-based solid calibrates on its own pair weights |ξ| V_j: the mean cut lowers its
    s0 by the square root of that family's mean-over-axis ratio (circular m = 2.5, its
    default), summed here from the lattice offsets."""
    xi, _ = _family("circular", 2.5)
    r = np.hypot(xi[:, 0], xi[:, 1])
    ratio = (np.sum(r * r) / math.pi) / np.sum(np.maximum(xi[:, 0], 0) * r)
    axis = _kw_solid(pdh, model="bond_based", fracture_energy=G0).forces.critical_stretch
    mean = _kw_solid(pdh, model="bond_based", fracture_energy=G0,
                     fracture_energy_cut="mean").forces.critical_stretch
    assert axis / mean == pytest.approx(math.sqrt(ratio), rel=1e-12)


RECT = {"shape": "rectangle", "lower": [0, 0], "upper": [0.01, 0.005], "spacing": 0.001}


@pytest.mark.parametrize("mapping, match", [
    ({"geometry": RECT, "fracture_energy_cut": "mean"}, "fracture_energy_cut"),
    ({"geometry": RECT, "fracture_energy": G0, "fracture_energy_cut": "diagonal"},
     "allowed: axis, mean"),
])
def test_cut_errors_name_the_key(mapping, match):
    with pytest.raises(SceneError, match=match):
        from_mapping(PDSolidConfig, mapping, "bodies[0].solid")
