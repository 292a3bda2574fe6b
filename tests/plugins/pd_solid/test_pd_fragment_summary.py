"""Fragment summary (count, size distribution, speeds) on a bond graph whose components are
known by construction."""

import numpy as np
import pytest

from blastfsi.plugins.pd_solid.fragments import find_fragments, fragment_summary


def test_summary_of_three_components_and_one_free_point():
    # points 0-1-2 (a chain), 3-4 and 5-6 joined by intact bonds; the bond 2-3 is broken and
    # point 7 has only a broken bond (7-6): components {0,1,2}, {3,4}, {5,6}, {7}
    pairs = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [5, 6], [6, 7]])
    damage = np.array([0.0, 0.5, 1.0, 0.2, 0.0, 1.0])
    masses = np.array([1.0, 1.0, 2.0, 3.0, 1.0, 0.5, 0.5, 1.0])       # total 10 kg/m
    vel = np.zeros((8, 2))
    vel[:3] = [3.0, 4.0]          # speed 5
    vel[3] = [1.0, 0.0]
    vel[4] = [-1.0, 0.0]          # {3,4}: momentum 3 - 1 = 2 over 4 kg -> 0.5 m/s
    vel[5:7] = [0.0, -2.0]        # speed 2
    vel[7] = [100.0, 0.0]         # the free point: debris, not in the speeds
    s = fragment_summary(find_fragments(pairs, damage, masses, vel))
    assert s["fragments"] == 3 and s["debris_points"] == 1
    assert s["largest_mass_fraction"] == pytest.approx(0.4, rel=1e-15)      # 4 of 10 kg, twice
    assert s["median_mass_fraction"] == pytest.approx(0.4, rel=1e-15)      # (4, 4, 1) kg
    assert s["mean_points"] == pytest.approx(7 / 3, rel=1e-15)             # (3 + 2 + 2) / 3
    # mass-weighted speed (4·5 + 4·0.5 + 1·2) / 9
    assert s["mean_speed"] == pytest.approx(24.0 / 9.0, rel=1e-14)
    assert s["max_speed"] == pytest.approx(5.0, rel=1e-15)


def test_summary_of_a_body_turned_to_debris():
    s = fragment_summary(find_fragments(np.array([[0, 1]]), np.array([1.0]), np.ones(2),
                                        np.zeros((2, 2))))
    assert s["fragments"] == 0 and s["debris_points"] == 2
    assert np.isnan(s["largest_mass_fraction"]) and np.isnan(s["mean_speed"])
