"""The step-levels contract: what a time integrator tells every participant about its step.

A participant evaluates its residual at levels inside the step and may keep history that the
integrator's update rule defines (the IGA fluid's conservative inertia, the FV fluid's source
rate, a system's α-weighted impulses). It learns those levels here, once, when it is built:
the registry's ``build`` of a background, a solid or a coupling receives the
:class:`StepLevels` of the integrator that will advance it, and the participant keeps them as
its ``levels`` (a system checks that all its participants were built for the same levels).
Nobody reads the integrator's own attributes, and no participant assumes a default.

For a block of order k with derivatives q[0..k] (``core/integrator.py``):

* the residual is evaluated with ``qa[k] = q[k]_n + α_m (q[k] − q[k]_n)`` and
  ``qa[i] = q[i]_n + α_f (q[i] − q[i]_n)`` for i < k, at the time ``t_n + α_f Δt``;
* an increment Δ of q[k] moves ``q[k−1]`` by ``γ Δt Δ`` and ``q[k−2]`` by ``β Δt² Δ``.

The explicit generalized-α method has (α_m, α_f, γ, β) from ρ∞; the central difference method
(velocity Verlet) is α_m = α_f = 1, γ = ½, β = 0.
"""

from __future__ import annotations

from collections.abc import Callable

import attrs


@attrs.frozen
class StepLevels:
    """The levels and weights of one integrator's step (module docstring)."""

    #: level of the highest derivative q[k] in the residual
    alpha_m: float
    #: level of the lower derivatives and of the evaluation time t_n + α_f Δt
    alpha_f: float
    #: weight of an increment of q[k] in q[k−1]: q[k−1] += γ Δt Δ
    gamma: float
    #: weight of an increment of q[2] in q[0] (order-2 blocks): q[0] += β Δt² Δ
    beta: float
    #: residual evaluations (corrector passes) per step at these levels
    passes: int
    #: what messages call the scheme, e.g. "generalized-α (ρ∞ = 0.5, 3 passes)"
    label: str
    #: the largest ω·Δt at which an undamped order-2 block with only its mass in the tangent
    #: stays stable under this scheme; measured on first call, so a scene without a solid that
    #: needs it does not pay (use :meth:`omega_dt_limit`)
    oscillator_limit: Callable[[], float] = attrs.field(eq=False, repr=False)
    #: sub-steps a block takes per step of the system. 1 for every shipped integrator; a
    #: multi-rate integrator hands a sub-stepped participant levels with more (its Δt is then
    #: the sub-step), so the participant's contract does not change
    substeps: int = attrs.field(default=1, validator=attrs.validators.ge(1))

    def omega_dt_limit(self) -> float:
        """The explicit stability limit ω·Δt of an undamped order-2 block (see the field)."""
        return self.oscillator_limit()
