"""Time-series columns of a system's participants (core/system.py)."""

import types

import numpy as np
import pytest

from blastfsi.core.system import solid_integrals


def test_series_carries_the_mass_loss_of_a_damaged_body():
    masses = np.array([1.0, 2.0, 3.0, 4.0])
    body = types.SimpleNamespace(
        masses=masses, has_damage=True, block=types.SimpleNamespace(q=[None, np.zeros((4, 2))]),
        positions=lambda: np.zeros((4, 2)),
        damage=lambda: np.array([0.0, 0.99, 0.5, 1.0]))
    # paper Eq. 24: points with d >= 0.99 are lost: masses 2 + 4 of 10
    assert solid_integrals("b", body)["b_mass_loss"] == pytest.approx(0.6, rel=1e-15)
    body.has_damage = False
    assert "b_mass_loss" not in solid_integrals("b", body)
