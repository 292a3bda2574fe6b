"""IGA compressible-flow background solver (component ``iga_fluid``, kind ``background``).

Unknowns Y = (p, u1, u2, T) at the control points of a C^{p−1} tensor-product B-spline (or
NURBS) space on a rectangle; residual = Galerkin + SUPG (direct matrix τ by Denman–Beavers, or
scalar τ) + discontinuity capturing (YZβ, or residual-based; optional cap); slip, outflow,
farfield and inflow sides; any gas model of kind ``gas`` (ideal gas built in).

A fluid-only run from Python::

    from blastfsi.core.integrator import GeneralizedAlpha
    from blastfsi.core.system import UncoupledSystem
    from blastfsi.core.simulation import build_background
    from blastfsi.plugins.iga_fluid.config import IGAFluidConfig, GasState, Region, Boundaries

    config = IGAFluidConfig(
        lower=(0.0, 0.0), upper=(0.2, 0.2), elements=(40, 40), degree=2,
        gas={"type": "ideal", "gamma": 1.4, "R": 287.05},
        ambient=GasState(p=101325.0, T=288.15),
        regions=(Region(shape="disc", center=(0.1, 0.1), radius=0.01, p=5e6, T=3000.0),),
        boundaries=Boundaries(left="slip", right="slip", bottom="slip", top="slip"))
    integrator = GeneralizedAlpha(rho_inf=0.5, passes=3)
    fluid = build_background("iga_fluid", config, integrator.levels)  # with its gas, for the
                                             # integrator's step levels, as a scene builds it
    system = UncoupledSystem(integrator.levels, background=fluid)
    t = 0.0
    for step in range(100):
        dt = fluid.stable_dt().dt            # CFL 0.5 by default (config.cfl)
        integrator.step(system, t, dt)
        t += dt
        fluid.check(step + 1, t, dt)         # InstabilityError at the first bad value
    p_centre = fluid.probe("p", [[0.1, 0.1]])
    totals = fluid.integrals()               # mass, momentum_x, momentum_y, energy
    mesh = fluid.field_mesh(refinement=2)    # meshio.Mesh: p, rho, u, T, speed, mach

Defaults worth knowing: ``inertia = "conservative"`` (generalized-α rate of U at the quadrature
points, so a converged step conserves ∫U; ``"quasi_linear"`` is the paper's A0(Y)Ẏ), the DC
viscosity uncapped (``stabilization.k_cap = False``), ``outflow`` sides natural (use
``farfield`` where gas may enter). Measurements: ``docs/verification/fluid.md`` §2.

Initial state: the ambient state, painted over by ``regions`` in order (disc, rectangle,
polygon, or a callable f(x) -> (p, u, T)), then projected onto the spline space by a lumped L²
projection of the conservation variables, which keeps ρ, p and T positive at every control
point however strong the jump (see :mod:`.initial`).

Modules: ``config`` (frozen attrs config), ``gas`` (GasModel ABC, ideal gas), ``spline``
(knots, basis, tables), ``initial`` (regions, projection), ``kernels`` (numba), ``reference``
(numpy twins of the kernels), ``model`` (:class:`~.model.IGAFluid`), ``plugin`` (hooks).
"""
