"""The numba kernels agree with their plain-numpy twins (reference.py) on small random inputs.

The twins are written independently (einsum with the Levi-Civita symbol, scipy's expm for the
rotation increment, eigvalsh for principal stresses), so agreement checks the kernels' index
algebra, the Rodrigues formula and the closed-form eigenvalues.
"""

import numba
import numpy as np
import pytest

from blastfsi.plugins.materials import kernels, reference

# agreement to round-off: stresses of O(1e8..1e9) Pa agree to 1e-12 relative
RTOL = 1e-12


#: (copies, chunks of the scratch): the random states once, in one chunk, take the serial loop;
#: tiled past kernels.PARALLEL_MIN points with the default chunks, the prange over chunks (the
#: twin then runs on the distinct states only: it costs an expm per point)
SIZES = pytest.mark.parametrize("copies, chunks", [(1, 1), (kernels.PARALLEL_MIN // 16 + 1,
                                                             kernels.WORK_CHUNKS)],
                                ids=["serial", "parallel"])


def _tiled(copies, *arrays):
    return [np.tile(a, (copies,) + (1,) * (a.ndim - 1)) for a in arrays]


def _rel(a, b):
    return np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300)


@SIZES
@pytest.mark.parametrize("d", [2, 3])
def test_hypoelastic_kernel_matches_numpy(elastic, d, mhelp, copies, chunks):
    rng = np.random.default_rng(1)
    n = 16
    s, v, r, _ = mhelp.random_state(rng, n, d)
    # velocity gradients with Δt|L| up to 0.05: large enough that spin and stretch terms matter
    L = rng.uniform(-1.0, 1.0, size=(n, d, d)) * 5e4
    dt = 1e-6
    out = [np.empty((n * copies, 3, 3)) for _ in range(4)]
    kernels.hypoelastic_update_into(*_tiled(copies, L)[:1], dt, elastic.lam, elastic.mu,
                                    *_tiled(copies, s, v, r), out[0], out[1], out[2], out[3],
                                    kernels.new_work(chunks))
    ref = reference.hypoelastic_update(L, dt, elastic.lam, elastic.mu, s, v, r)
    for got, want in zip(out, _tiled(copies, *ref)):
        assert _rel(got, want) < RTOL


@SIZES
@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("which", ["j2_linear", "j2_saturation"])
def test_j2_kernel_matches_numpy(which, d, request, mhelp, copies, chunks):
    m = request.getfixturevalue(which)
    rng = np.random.default_rng(2)
    n = 32
    s, v, r, e = mhelp.random_state(rng, n, d, scale=250e6)
    s *= rng.uniform(0.0, 1.0, size=(n, 1, 1))  # a spread of states, inside and outside yield
    # Δt|L| up to 1e-3: stress increments of O(100 MPa), comparable to the distance to yield
    L = rng.uniform(-1.0, 1.0, size=(n, d, d)) * 1e3
    dt = 1e-6
    nt = n * copies
    out = [np.empty((nt, 3, 3)), np.empty((nt, 3, 3)), np.empty((nt, 3, 3)), np.empty(nt),
           np.empty((nt, 3, 3))]
    kernels.j2_update_into(*_tiled(copies, L), dt, m.lam, m.mu, m.sy0, m.hardening, m.ssat,
                           m.rate, 1e-13, 50, *_tiled(copies, s, v, r, e), *out,
                           kernels.new_work(chunks))
    ref = reference.j2_update(L, dt, m.lam, m.mu, m.sy0, m.hardening, m.ssat, m.rate,
                                 s, v, r, e)
    eqps_new = out[3][:n]
    # the random states must exercise both branches, or the test proves nothing about the return
    plastic = eqps_new > e
    assert 0 < plastic.sum() < n
    for got, want in zip(out, _tiled(copies, *ref)):
        assert _rel(got, want) < RTOL


def test_principal_extremes_match_eigvalsh():
    rng = np.random.default_rng(3)
    for _ in range(200):
        a = rng.normal(size=(3, 3)) * 1e8
        a = 0.5 * (a + a.T)
        if rng.random() < 0.5:  # plane-strain states take the in-plane branch
            a[0, 2] = a[2, 0] = a[1, 2] = a[2, 1] = 0.0
        hi, lo = kernels.principal_extremes(a)
        eig = np.linalg.eigvalsh(a)
        scale = np.max(np.abs(eig))
        assert abs(hi - eig[-1]) < 1e-12 * scale
        assert abs(lo - eig[0]) < 1e-12 * scale
    # isotropic state: all three eigenvalues equal (the trigonometric form divides by p)
    hi, lo = kernels.principal_extremes(np.diag([5.0, 5.0, 5.0]) + 1e-30 * np.ones((3, 3)))
    assert hi == pytest.approx(5.0) and lo == pytest.approx(5.0)


def test_damage_kernels_match_numpy():
    rng = np.random.default_rng(4)
    n = 400
    eqps = rng.uniform(0.0, 0.4, n)
    d_old = rng.uniform(0.0, 1.0, n) * (rng.random(n) < 0.3)
    d_new = np.empty(n)
    kernels.ductile_damage_into(eqps, 0.2, 0.25, d_old, d_new)
    assert np.array_equal(d_new, reference.ductile_damage(eqps, 0.2, 0.25, d_old)) or \
        np.max(np.abs(d_new - reference.ductile_damage(eqps, 0.2, 0.25, d_old))) < 1e-14

    s = rng.normal(size=(n, 3, 3)) * 60e6
    s = 0.5 * (s + s.transpose(0, 2, 1))
    # ~100 MPa strength against stresses of O(100 MPa): every branch of the ramp is visited
    for sigma_c in (None, 150e6):
        kernels.brittle_damage_into(s, 100e6, 0.9, 1.0, sigma_c is not None,
                                    sigma_c or 1.0, d_old, d_new)
        want = reference.brittle_damage(s, 100e6, 0.9, 1.0, sigma_c, d_old)
        assert np.max(np.abs(d_new - want)) < 1e-9
        assert ((d_new > d_old) & (d_new < 1)).any()


@pytest.mark.parametrize("which", ["elastic", "j2_linear"])
def test_plane_strain_fast_path_equals_the_general_3x3_path(which, request, mhelp):
    """2D inputs with a planar history take ``_plane_point``; the same state embedded as 3×3
    (d = 3) takes the general algebra. The fast path keeps the general operation order, so the
    two agree bit for bit, over several steps (the planar form must be preserved); with
    ``planar=True`` (the caller vouches for the form, no per-point test) the same bits again."""
    m = request.getfixturevalue(which)
    rng = np.random.default_rng(5)
    n = 64
    s, v, r, e = mhelp.random_state(rng, n, 2, scale=250e6)
    v[:, 2, 2] = r[:, 2, 2] = 1.0                 # exactly planar, as the solids start (V = R = I)
    r[:, :2, 2] = r[:, 2, :2] = 0.0
    L2 = rng.uniform(-1.0, 1.0, size=(n, 2, 2)) * 1e3
    L3 = np.zeros((n, 3, 3))
    L3[:, :2, :2] = L2
    runs = (("2D", L2, False), ("2D vouched", L2, True), ("3D", L3, False))
    states = {name: (s, v, r, e) for name, *_ in runs}
    for _ in range(3):
        outs = {}
        for name, L, planar in runs:
            s0, v0, r0, e0 = states[name]
            assert all(kernels._plane_history(k, s0, v0, r0) for k in range(n))
            out = [np.empty((n, 3, 3)) for _ in range(3)] + [np.empty(n), np.empty((n, 3, 3))]
            if which == "elastic":
                kernels.hypoelastic_update_into(L, 1e-6, m.lam, m.mu, s0, v0, r0, out[0],
                                                out[1], out[2], out[4], kernels.new_work(1),
                                                planar)
                out[3] = e0
            else:
                kernels.j2_update_into(L, 1e-6, m.lam, m.mu, m.sy0, m.hardening, m.ssat, m.rate,
                                       1e-13, 50, s0, v0, r0, e0, *out, kernels.new_work(1),
                                       planar)
            outs[name] = out
            states[name] = tuple(out[:4])
        for name in ("2D", "2D vouched"):
            for got, want in zip(outs[name], outs["3D"]):
                assert np.array_equal(got, want)
    if which == "j2_linear":
        assert (states["2D"][3] > e).any()        # the return map was exercised


def test_is_planar_sees_every_out_of_plane_entry(j2_linear):
    """``is_planar`` (what ``planar=True`` vouches for) is False as soon as one coupling entry
    of σ̂, V or R, or V₃₃ or R₃₃, leaves the plane-strain form."""
    hist = j2_linear.initial_history(5)
    assert j2_linear.is_planar(hist)
    for name, idx, value in [("stress", (3, 0, 2), 1.0), ("stress", (3, 2, 1), 1.0),
                             ("stretch", (1, 1, 2), 1e-12), ("rotation", (4, 2, 0), -1e-300),
                             ("stretch", (0, 2, 2), 1.0 + 2 ** -52),
                             ("rotation", (2, 2, 2), -1.0)]:
        bent = {k: a.copy() for k, a in hist.items()}
        bent[name][idx] = value
        assert not j2_linear.is_planar(bent), (name, idx)
    # BLASTFSI_DEBUG=1 checks the vouch on every call
    j2_linear._debug = True
    new, out = j2_linear.initial_history(5), np.empty((5, 3, 3))
    with pytest.raises(ValueError, match="planar=True"):
        j2_linear.update_stress_into(np.zeros((5, 2, 2)), 1e-6, bent, new, out, planar=True)
    j2_linear.update_stress_into(np.zeros((5, 2, 2)), 1e-6, bent, new, out)  # tested: fine


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_j2_update_gives_the_same_bits_serially_and_on_two_threads(j2_linear, mhelp):
    """Points are independent and their arithmetic does not depend on the chunk: the serial loop
    (one chunk), one thread and two threads over the chunks agree bit for bit."""
    m = j2_linear
    rng = np.random.default_rng(6)
    n = 64
    s, v, r, e = mhelp.random_state(rng, n, 2, scale=250e6)
    v[:, 2, 2] = r[:, 2, 2] = 1.0                 # planar, as the solids start: the fast path
    r[:, :2, 2] = r[:, 2, :2] = 0.0
    L = rng.uniform(-1.0, 1.0, size=(n, 2, 2)) * 1e3
    # distinct L per copy, the states tiled past PARALLEL_MIN (random_state costs an expm a point)
    copies = kernels.PARALLEL_MIN // n + 1
    s, v, r, e = _tiled(copies, s, v, r, e)
    n *= copies
    L = rng.uniform(-1.0, 1.0, size=(n, 2, 2)) * 1e3

    def run(chunks, threads):
        out = [np.empty((n, 3, 3)) for _ in range(3)] + [np.empty(n), np.empty((n, 3, 3))]
        numba.set_num_threads(threads)
        kernels.j2_update_into(L, 1e-6, m.lam, m.mu, m.sy0, m.hardening, m.ssat, m.rate, 1e-13,
                               50, s, v, r, e, *out, kernels.new_work(chunks))
        return out

    before = numba.get_num_threads()
    try:
        runs = [run(1, 1), run(kernels.WORK_CHUNKS, 1), run(kernels.WORK_CHUNKS, 2)]
    finally:
        numba.set_num_threads(before)
    assert (runs[0][3] > e).any() and (runs[0][3] == e).any()  # plastic and elastic points
    for other in runs[1:]:
        for a, b in zip(runs[0], other):
            np.testing.assert_array_equal(a, b)
