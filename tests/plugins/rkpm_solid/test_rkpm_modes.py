"""Spectrum of the free plate: only the three rigid modes have zero energy, and the lowest
elastic frequencies match an independent bilinear finite-element model
(benchmarks/rkpm_references.py)."""

import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[3] / "benchmarks"))
from rkpm_references import q4_frequencies, rkpm_spectrum  # noqa: E402

LX, LY = 1.0, 0.6  # plate [m]


@pytest.fixture(scope="module")
def q4_reference(steel):
    # h = 0.05 (20 × 12 elements) is converged to 0.3% in these modes (h = 0.025: 11.63 vs 11.59)
    return q4_frequencies(steel, 0.05, 3, LX, LY)


@pytest.mark.parametrize("integration", ["scni", "scni_subcells"])
@pytest.mark.parametrize("jitter", [0.0, 0.35])
def test_only_rigid_modes_have_zero_energy(make_solid, integration, jitter, q4_reference):
    s = make_solid(upper=(LX, LY), h=0.1, integration=integration, jitter=jitter, seed=7)
    w = rkpm_spectrum(s)
    zero = np.abs(w) < 1e-6 * w[-1]
    assert zero.sum() == 3, np.round(w[:6])
    # no spurious low-energy mode: the lowest elastic frequencies are those of the continuum
    # (Q4 reference) to the discretisation error of h = L/10 (measured within 2.5%)
    assert w[3:6] == pytest.approx(q4_reference, rel=0.05)


def test_coefficient_unknowns_show_spurious_low_modes(make_solid, q4_reference):
    """The documented reason for the default: with RK coefficients as unknowns and the lumped
    mass, a near-Nyquist coefficient pattern (filtered out by the smooth Ψ) has a tiny strain
    energy but a full lumped kinetic energy; at a = 2.5h its frequency is 1/6 of the first
    elastic mode (docs/verification/rkpm.md §4)."""
    s = make_solid(upper=(LX, LY), h=0.1, integration="scni", unknowns="coefficients")
    w = rkpm_spectrum(s)
    assert w[3] < 0.3 * q4_reference[0]


@pytest.mark.parametrize("unknowns", ["nodal", "coefficients"])
def test_power_iteration_finds_omega_max(make_solid, unknowns):
    s = make_solid(upper=(LX, LY), h=0.1, unknowns=unknowns, jitter=0.2)
    w = rkpm_spectrum(s)
    # estimate = 1.02 × power iteration; it must bound the true ω_max and be close to it
    assert w[-1] <= s.omega_max <= 1.05 * w[-1]
