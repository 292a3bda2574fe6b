"""Finite-volume compressible-flow background (component ``fv_fluid``, kind ``background``).

Cell averages of U = (ρ, ρu, ρv, ρE) on a rectangle of uniform cells; the block holds
Y = (p, u1, u2, T) per cell like the IGA fluid's, so every coupling, probe and field works
unchanged. Per step: SSP-RK2 (Heun) over two forward-Euler stages of MUSCL reconstruction in
(ρ, u, v, p) with a TVD limiter (MC, van Leer, minmod) and HLLC fluxes (Batten wave speeds),
unsplit; a cell whose stage update loses positivity is recomputed first order together with
its faces (conservative, positive under ``cfl`` ≤ 1/2). Sides: slip, outflow, farfield, inflow.
Gas: any registered ``gas`` model that is a calorically perfect ideal gas.

How the explicit update fits the generalized-α integrator and the couplings: :mod:`.model`.
Interpolation for transfers and probes: bilinear between cell centres. The strong coupling's
subtraction of the fictitious fluid takes each covered cell's residual in proportion to the
volume of the body's points in it (:meth:`.model.FVFluid.point_residual_into`).

A fluid-only run from Python::

    from blastfsi.core.integrator import GeneralizedAlpha
    from blastfsi.core.system import UncoupledSystem
    from blastfsi.core.simulation import build_background
    from blastfsi.plugins.fv_fluid.config import FVFluidConfig, Region, Boundaries

    config = FVFluidConfig(lower=(0.0, 0.0), upper=(0.2, 0.2), cells=(80, 80),
                           regions=(Region(shape="disc", center=(0.1, 0.1), radius=0.01,
                                           p=5e6, T=3000.0),),
                           boundaries=Boundaries(left="slip", right="slip", bottom="slip",
                                                 top="slip"))
    integrator = GeneralizedAlpha(rho_inf=0.5, passes=1)   # one pass is exact uncoupled
    fluid = build_background("fv_fluid", config, integrator.levels)   # with its gas
    system = UncoupledSystem(integrator.levels, background=fluid)
    t = 0.0
    for step in range(100):
        dt = fluid.stable_dt().dt
        integrator.step(system, t, dt)
        t += dt
        fluid.check(step + 1, t, dt)

Modules: ``config`` (frozen attrs), ``initial`` (cell averages of the painted state),
``kernels`` (numba), ``reference`` (numpy twins), ``model`` (:class:`~.model.FVFluid`),
``plugin`` (hooks).
"""
