"""The lean of ``fictitious_state = "extend"`` (coupling/fictitious_fill.py): a covered point
beside the one next to the outside moves from its harmonic value to the outside state as the
face nears, so its target is continuous when the cover changes and it becomes the one next to
the outside."""

import numpy as np
from scipy.interpolate import BSpline

from blastfsi.coupling.fictitious_fill import FictitiousFill, lean

# a row of 24 control points at unit spacing: the Greville abscissae of uniform quadratic
# B-splines (their knots at the half integers), each basis function the cardinal B-spline
CTRL = np.arange(24.0)[:, None]
DEGREE = 2
P_BACK, P_AHEAD = 4e5, 50.0  # a piston's gas behind and ahead [Pa] (any two states)
THICK = 4.0  # the body's width in spacings (the free piston's 10 mm at h = 2.5 mm)


def body_share(face: float) -> np.ndarray:
    """∫ over the body [face, face + THICK] of each point's basis function (its integral is 1),
    from scipy's B-spline (independent of the fill)."""
    basis = BSpline.basis_element(np.arange(DEGREE + 2) - 0.5 * (DEGREE + 1), extrapolate=False)
    lo = np.clip(face - CTRL[:, 0], -1.5, 1.5)
    hi = np.clip(face + THICK - CTRL[:, 0], -1.5, 1.5)
    return np.array([basis.integrate(a, b) for a, b in zip(lo, hi)])


def targets(fill: FictitiousFill, face: float, with_lean: bool) -> dict[int, float]:
    """p of every covered point for the face at ``face``: the gas behind at P_BACK, ahead at
    P_AHEAD (each point's own state is what a copy reads)."""
    share = body_share(face)
    inside = share >= 0.5
    gas = np.where(CTRL[:, 0] < face + 0.5 * THICK, P_BACK, P_AHEAD)[:, None]
    w = lean(1.0 - share[inside], DEGREE) if with_lean else None
    return dict(zip(np.flatnonzero(inside), fill.target(inside, gas, w)[:, 0]))


def test_the_lean_runs_from_the_neighbour_s_turn_to_the_face_reaching_the_deeper_support():
    # point 9 becomes the one next to the outside when 8 leaves the cover (the face at 8.0, 8's
    # Greville abscissa: its share ½ by symmetry); the deeper point 10's support starts at 8.5.
    # 9's share in the gas at those faces, from scipy's B-spline: 1/48 and 1/6 (its pieces)
    first, reach = (1.0 - body_share(face)[9] for face in (8.0, 8.5))
    np.testing.assert_allclose([first, reach], [1 / 48, 1 / 6], rtol=1e-12)
    np.testing.assert_allclose(lean(np.array([0.0, first, 0.5 * (first + reach), reach, 0.5]),
                                    DEGREE), [0.0, 0.0, 0.5, 1.0, 1.0], atol=1e-12)
    assert not lean(np.array([0.3, 0.5]), 1).any()  # linear: a support of one span each side


def test_every_covered_point_whose_support_holds_the_back_face_holds_the_gas_behind():
    # the field at the face reads only the gas's state: while the face crosses the deeper
    # point 10's support (from 8.5 until 9 leaves the cover at 9.0), 10 is the copy of the gas
    # behind; leaning from 1/6 to ½ instead (session 9), 10 was still mostly its harmonic value
    # there, below the gas's state by up to a factor 90 (the back face 3 % low at level 1)
    fill = FictitiousFill(CTRL)
    for face in np.linspace(8.5, 9.0, 6)[1:-1]:
        got = targets(fill, face, True)
        holding = [a for a in got if abs(CTRL[a, 0] - face) < 0.5 * (DEGREE + 1)]
        assert 10 in holding
        np.testing.assert_allclose([got[a] for a in holding], P_BACK, rtol=1e-12)


def test_no_lean_is_the_harmonic_fill_bit_for_bit():
    fill = FictitiousFill(CTRL)
    inside = body_share(8.2) >= 0.5
    gas = np.exp(np.random.default_rng(3).normal(size=(len(CTRL), 2)))
    plain = fill.target(inside, gas)
    np.testing.assert_array_equal(fill.target(inside, gas, np.zeros(inside.sum())), plain)
    # a full lean: the deeper points beside the ones next to the outside hold their nearest
    # outside point's state; here the body covers 9..12, so 10 and 11 lean to 8's and 13's
    full = fill.target(inside, gas, np.ones(inside.sum()))
    np.testing.assert_allclose(full[[1, 2]], gas[[8, 13]], rtol=1e-12)


def test_a_covered_point_s_target_is_continuous_when_it_becomes_the_one_next_to_the_outside():
    # the back face crosses control point 9's Greville abscissa: 9 leaves the cover, 10 (deeper
    # until then) becomes the one next to the outside and takes 9's state, the gas behind's
    for eps in (1e-3, 1e-5):
        fill = FictitiousFill(CTRL)
        before, after = (targets(fill, 9.0 + s, True) for s in (-eps, eps))
        assert 9 in before and 9 not in after
        # the lean is linear in the share near ½ (slope 3 here), the share in the face
        # position (slope N_9(9) = 3/4): the gap is about 2.25 eps in log p, times its range
        gap = abs(np.log(after[10] / before[10]))
        assert gap < 3 * eps * np.log(P_BACK / P_AHEAD), gap
    # without the lean the deeper point jumps from its harmonic value to the copy (a
    # third of the way in log p from the back state to the state ahead, on 4 covered points)
    fill = FictitiousFill(CTRL)
    before, after = (targets(fill, 9.0 + s, False) for s in (-1e-5, 1e-5))
    assert abs(np.log(after[10] / before[10])) > 0.3 * np.log(P_BACK / P_AHEAD)
