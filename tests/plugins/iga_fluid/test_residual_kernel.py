"""The residual kernel against its numpy twin on real flow states, every option the config allows.

The kernel's restructure for speed (session 11, docs/benchmarks/fluid.md §9) reorders its
round-off: the points' terms are weighted before the sums over the points, FMA contraction, and
the square element's direct τ takes S's eigenvalues in closed form instead of the trigonometric
formula. Reference: the twin :func:`.reference.fluid_residual_into` (numpy, every point at
once, the direct τ by a Schur square root, ``np.add.at`` for the sums: none of the kernel's
arithmetic), on states that ran: Toro's cylindrical explosion (shock, contact, SUPG and DC
active) and the chamber blast of the README demo (500 MPa in air at 1 atm) with weights
that switch SUPG and DC off inside a body, as a coupling does.
"""

import itertools
import pathlib
import sys

import numpy as np
import pytest

from blastfsi.core.integrator import GeneralizedAlpha
from blastfsi.core.simulation import build_background
from blastfsi.core.system import UncoupledSystem
from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid import reference as R
from blastfsi.plugins.iga_fluid.config import (
    Boundaries,
    GasState,
    IGAFluidConfig,
    Region,
    Stabilization,
)

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[3] / "benchmarks"))
import fluid_problems as fp  # noqa: E402

LEVELS = GeneralizedAlpha().levels

TAU = (K.TAU_NONE, K.TAU_DIRECT, K.TAU_SCALAR)
DC = (K.DC_NONE, K.DC_YZB, K.DC_RESIDUAL)
CAP = (K.CAP_NONE, K.CAP_KCAP, K.CAP_EXPLICIT)

#: Largest difference kernel − twin allowed in the residual and the lumped mass, relative to each
#: output column's largest entry. Round-off of sums of ~30 terms of mixed sign and of the two τ
#: square roots (kernel closed form 1.4e-14, Schur twin 2.7e-13 componentwise:
#: benchmarks/fluid_tau_accuracy.py); measured kernel against the former kernel on 40²
#: explosion states at most 9.2e-15 (docs/benchmarks/fluid.md §9), so 1e-10 leaves room for
#: round-off only: a wrong term at a point changes its control points' entries by O(1) of it.
RTOL = 1e-10
#: The DC viscosity ν (a diagnostic output) is proportional to |Res| at the point, and Res of a
#: converged step is a small difference of large terms: its round-off moved ν by up to 1.7e-4
#: relative at a quarter of the points of the 40² explosion between two orderings of the same
#: sums (§9). Allowed: 1e-3 of the point's ν plus 1e-10 of the largest (a wrong ν is O(1) off).
NU_RTOL = 1e-3


def _explosion():
    # 12² quarter explosion to t = 0.05: the shock is 1–2 elements past the initial disc
    return fp.last_residual_arguments(lambda: fp.run(fp.explosion_config(12), 0.05))


def _chamber():
    # the README demo's fluid (20² elements, p = 2, the 500 MPa / 3000 K disc) after 15 steps
    cfg = IGAFluidConfig(
        lower=(0.0, 0.0), upper=(0.2, 0.2), elements=(20, 20), degree=2,
        ambient=GasState(p=101325.0, T=288.15),
        regions=(Region(shape="disc", center=(0.05, 0.1), radius=0.01, p=5e8, T=3000.0),),
        boundaries=Boundaries("slip", "slip", "slip", "slip"), stabilization=Stabilization())

    def run():
        f = build_background("iga_fluid", cfg, LEVELS)
        system = UncoupledSystem(LEVELS, background=f)
        integ = GeneralizedAlpha(rho_inf=0.5, passes=3)
        t = 0.0
        for _ in range(15):
            dt = f.stable_dt().dt
            integ.step(system, t, dt)
            t += dt

    kw = fp.last_residual_arguments(run)
    # a body over a quarter of the points: SUPG and DC weights 0 there, 0.5 on its rim
    rng = np.random.default_rng(0)
    w = rng.choice([0.0, 0.5, 1.0], size=kw["supg_weight"].shape[0], p=[0.2, 0.05, 0.75])
    kw["supg_weight"] = np.repeat(w[:, None], 4, axis=1)
    kw["dc_weight"] = kw["supg_weight"].copy()
    return kw


@pytest.fixture(scope="module", params=["explosion", "chamber"])
def state(request):
    return _explosion() if request.param == "explosion" else _chamber()


def _outputs(mod, kw, opt):
    out = {k: np.empty_like(kw[k]) for k in ("out_r", "out_m", "out_nu")}
    mod.fluid_residual_into(**{**kw, "opt": opt, **out})
    return out


def _rel(a, b):
    axes = tuple(range(1, a.ndim)) if a.ndim > 1 else None
    scale = np.abs(b).max(axis=0) if axes else np.abs(b).max()
    return float(np.max(np.abs(a - b) / np.where(scale == 0, 1.0, scale)))


#: every combination the config allows (the slow run)
EVERY = list(itertools.product(TAU, DC, CAP, (False, True)))
#: the default run: every τ × DC pair, the caps and the inertias dealt out over them
COVER = [(tau, dc, CAP[i % 3], i % 2 == 1)
         for i, (tau, dc) in enumerate(itertools.product(TAU, DC))]


def _check(state, viscous, cases):
    base = state["opt"]
    worst = 0.0
    for tau, dc, cap, inertia in cases:
        # μ, κ of air (the chamber) scaled like the explosion's dimensionless gas
        opt = base._replace(tau_kind=tau, dc_kind=dc, cap_kind=cap, use_inertia=inertia,
                            cap_factor=0.3, mu=1.8e-5 if viscous else 0.0,
                            kappa=0.025 if viscous else 0.0)
        new = _outputs(K, state, opt)
        ref = _outputs(R, state, opt)
        for k in ("out_r", "out_m"):
            assert np.all(np.isfinite(new[k]))
            err = _rel(new[k], ref[k])
            worst = max(worst, err)
            assert err <= RTOL, (tau, dc, cap, inertia, k, err)
        nu, nu_ref = new["out_nu"], ref["out_nu"]
        assert np.all(np.abs(nu - nu_ref) <= NU_RTOL * nu_ref + RTOL * nu_ref.max()), \
            (tau, dc, cap, inertia)
        assert (dc == K.DC_NONE) == (nu_ref.max() == 0.0)        # DC acted where it is on
    assert worst > 0.0                 # the twin is another computation, not a copy


@pytest.mark.parametrize("viscous", [False, True])
def test_kernel_equals_twin_on_real_states(state, viscous):
    _check(state, viscous, COVER)


@pytest.mark.slow
@pytest.mark.parametrize("viscous", [False, True])
def test_kernel_equals_twin_on_real_states_every_option(state, viscous):
    _check(state, viscous, EVERY)
