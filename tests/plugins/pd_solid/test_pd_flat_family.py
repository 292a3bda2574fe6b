"""A correspondence point left with collinear intact bonds has no 2D gradient (semi-Lagrangian).

Whether a family spans the plane is a property of which bonds are intact, judged on the
reference configuration: the current moment matrix of collinear bonds is lifted off rank 1 by
the deformation alone, and the gradient it would give comes from that deformation (the
Kalthoff–Winkler plate on circular families inverted such a point, fracture.md §C.4).
"""

import numpy as np
import pytest

H = 1e-3  # m, spacing of the test plate (any)


# a known defect, kept as a strict xfail: the rule that passes this test (the spanning test on
# the intact reference bonds, session 6) made the coarse damaged-penalty brittle cylinder invert
# at 23 µs (step 925; it reaches 100 µs without it), so it was taken out (fracture.md §C.4)
@pytest.mark.xfail(strict=True, reason="a collinear intact family still gets a gradient from "
                   "the deformation; the reference-bond rule broke the brittle cylinder")
def test_point_with_collinear_bonds_gets_no_gradient(pdh):
    s = pdh.rectangle_solid((0, 0), (10 * H, 10 * H), H, support="circular")
    fam, X = s.fam, s.local_positions
    i = int(np.argmin(np.linalg.norm(X - X.mean(0), axis=1)))  # an interior point
    b = slice(fam.offsets[i], fam.offsets[i + 1])
    xi = X[fam.neighbors[b]] - X[i]
    along_x = np.abs(xi[:, 1]) < 1e-3 * H
    s._damage[fam.pair_of[b][~along_x]] = 1.0   # only the bonds along x are left
    s.forces.damage_changed()
    # a deformation (strains of a few %) lifts the intact bonds off their line
    rng = np.random.default_rng(3)
    u = 2e-2 * H * rng.normal(size=X.shape)
    for q in (s.block.q[0], s.block.qa[0]):
        q[...] = u
    # the current moment of the intact bonds (the linear basis, as the kernel's rank test)
    # is well above the kernel's tolerance: judged there, the point would have a 2D gradient
    y = (X[fam.neighbors[b]] + u[fam.neighbors[b]] - X[i] - u[i])[along_x] / s.delta
    w = s._omega_ref[b][along_x]  # the reference kernel weights: the same to a few %
    moment = np.einsum("k,ka,kb->ab", w * s.volumes[fam.neighbors[b]][along_x], y, y)
    assert np.linalg.eigvalsh(moment)[0] > s.forces._tol
    s.internal_force_into(0.0, 1e-9, np.empty((s.n, 2)))
    assert s.forces._rank_cur[i] < 2
    assert np.all(s.forces._phi[b] == 0.0)
    # J is kept where there is no gradient (jacobian_ratio_into's rule for rank < 2)
    s.forces._trial_jacobian()
    assert s.forces._jac_trial[i] == s.forces.jac[i]
