"""Configs of the built-in couplings (scene table ``[coupling]``)."""

from __future__ import annotations

from typing import Literal

import attrs

from blastfsi.core.config import in_range, non_negative, positive
from blastfsi.core.errors import SceneError


def _overlap_option():
    """The ``overlap`` option every built-in coupling has (its evaluation is the same split)."""
    return attrs.field(default=True, metadata={
        "doc": "compute the background's residual on a second thread while the solids compute "
               "their forces (with 2 or more numba threads, half each; blastfsi.core.overlap)"})


def _capturing_option():
    """The ``capturing_in_bodies`` option: where the background's discontinuity capturing acts."""
    return attrs.field(default="all", metadata={"doc": (
        "the background's discontinuity capturing at its quadrature points inside the bodies "
        "(within half a point spacing, max norm, of a body point): all (the paper: as "
        "computed), no_mass (off in the continuity row: no artificial mass diffusion through "
        "a body), none (off in every row); the capturing's diffusion carries gas through a "
        "body: docs/verification/free_piston.md")})


def _margin_option():
    """The ``capturing_margin`` option: how far beyond the bodies ``capturing_in_bodies`` acts."""
    return attrs.field(default=0.0, validator=non_negative, metadata={"doc": (
        "widen the region where capturing_in_bodies switches the capturing off by this many "
        "background control-point spacings beyond each body (0: inside the bodies only)")})


def _supg_option():
    """The ``supg_in_bodies`` option: where the background's SUPG term acts."""
    return attrs.field(default="all", metadata={"doc": (
        "the strong residual the background's SUPG term sees at its quadrature points inside "
        "the bodies (the region of capturing_in_bodies, capturing_margin included): all (the "
        "paper: the fluid's own residual), no_momentum (its momentum rows zero: where the "
        "coupling holds the gas, its force balances them), none (no SUPG there); the fluid's "
        "own residual leaves out the coupling's force, so inside a body SUPG turns the "
        "pressure gradient the drag holds into a mass flux through the body: "
        "docs/verification/free_piston.md §5")})


@attrs.frozen
class StrongConfig:
    """Strong (kinematic) coupling, paper Eq. 20: the solid's velocity is Π v of the background."""

    subtract_fluid: bool = attrs.field(default=True, metadata={
        "doc": "subtract the fictitious fluid's Galerkin terms over the solid (Eq. 20); false "
               "omits it, as some codes do"})
    overlap: bool = _overlap_option()
    capturing_in_bodies: Literal["all", "no_mass", "none"] = _capturing_option()
    capturing_margin: float = _margin_option()
    supg_in_bodies: Literal["all", "no_momentum", "none"] = _supg_option()
    fictitious_state: Literal["evolve", "extend"] = attrs.field(default="evolve", metadata={
        "doc": "the gas state (p, T) of the background's control points whose basis function "
               "lies mostly in the bodies: evolve (the paper: their own mass and energy rows), "
               "extend (at every pass, next to the outside the state of the nearest control "
               "point outside the bodies, deeper inside a harmonic interpolation of log p, log T "
               "between those, leaning to the outside state as a face nears; the fictitious "
               "fluid's terms leave every row), so the smooth "
               "basis carries each face's own gas across it instead of the fictitious gas's "
               "pressure; the initial state is projected onto the gas alone, and what the "
               "condition adds to mass and energy is booked in the budget: "
               "docs/verification/free_piston.md §6–§8"})
    requires_damage = False


@attrs.frozen
class PenaltyConfig:
    """Volumetric penalty coupling, paper Eq. 21–23: C_pen = β E Δt / h² (× (1 − d))."""

    beta: float = attrs.field(default=1.0, validator=positive,
                              metadata={"doc": "dimensionless penalty constant β"})
    implicit_drag: bool = attrs.field(default=True, metadata={
        "doc": "carry the drag's velocity derivative α_f γ Δt C_pen into both lumped LHS (keeps "
               "the fictitious fluid stable); false is the plain explicit treatment"})
    spacing: float | None = attrs.field(default=None, validator=positive, metadata={
        "units": "m", "doc": "h in C_pen; default: each solid's point spacing"})
    energy_exchange: Literal["none", "conservative", "kinetic", "kinetic_lumped"] = attrs.field(
        default="none", metadata={"doc": (
            "what the drag puts into the fluid's energy equation: none (the paper's Eq. 21, "
            "momentum only: the drag's work on the gas comes out of its internal energy); "
            "conservative (−f·v^s, the power the solid receives: total energy is conserved up to "
            "the last corrector pass's drag change, which the energy row does not see: 16 % of "
            "the work with 3 passes, 1 % with 6, docs/verification/coupling.md §7; the "
            "dissipation C|v^f − v^s|² heats the gas, the fictitious gas included); kinetic "
            "(−f·v^f, the drag's work on the gas: its internal energy is left alone and the "
            "dissipation is dropped); kinetic_lumped (at each control point A, v_A times the "
            "momentum the coupling gives it, the implicit drag's change included in the "
            "tangent: the drag leaves each control point's temperature to the fluid, so it "
            "neither heats nor drains the gas held in a body; the dissipation C|v^f − v^s|² "
            "leaves the system and is booked in the energy budget: "
            "docs/verification/free_piston.md §10)")})
    quadrature: Literal["nodes", "cells"] = attrs.field(default="nodes", metadata={"doc": (
        "where the drag is integrated: nodes (the paper: one point per solid node, weight V_P); "
        "cells (Simpson's 3 × 3 rule over each node's cell of side h_s: centre, edge midpoints "
        "and corners, all moving with the node, so the drag reaches the body's surface and "
        "holds the gas's normal velocity there; 9 × the transfer's cost; ``<body>_points_outside`` "
        "then counts cell points)")})
    damage_weighted: bool = attrs.field(default=False, metadata={
        "doc": "multiply C_pen by (1 − min(d, damage_cap)) (the damaged penalty)"})
    initial_projection: Literal["painted", "gas_only"] = attrs.field(
        default="painted", metadata={"doc": (
            "how the background's initial state is projected onto its control points: painted "
            "(the paper: the lumped projection of the painted state, bodies' regions included, "
            "so a control point whose support straddles a face mixes the two sides: behind a "
            "free piston's back face 5/6 of the chamber's pressure, at the face itself half); "
            "gas_only (each control point with gas in its support averages the gas alone, "
            "outside half a point spacing of the body points, as fictitious_state = 'extend' "
            "does under strong coupling): docs/verification/free_piston.md §9")})
    fictitious_state: Literal["evolve", "extend"] = attrs.field(default="evolve", metadata={
        "doc": "the gas state (p, T) of the background's control points whose basis function "
               "lies mostly in the bodies: evolve (the paper: their own rows, the drag holding "
               "a gas of its own there); extend (after each pass's joint solve their p, T land "
               "on strong's fictitious_state = 'extend' target, the nearest outside point's "
               "state and a harmonic fill deeper; their velocity keeps the drag's solve; what "
               "the condition adds to mass and energy is booked in the budget; needs "
               "implicit_drag and time.solid_substeps = 1): coupling/penalty_fill.py, "
               "docs/verification/free_piston.md §11"})
    capturing_in_bodies: Literal["all", "no_mass", "none"] = _capturing_option()
    capturing_margin: float = _margin_option()
    supg_in_bodies: Literal["all", "no_momentum", "none"] = _supg_option()
    damage_cap: float = attrs.field(default=1.0, validator=in_range(0.0, 1.0), metadata={
        "doc": "largest damage the weight sees: 1 lets a broken point decouple fully"})
    overlap: bool = _overlap_option()

    @property
    def requires_damage(self) -> bool:
        return self.damage_weighted

    def __attrs_post_init__(self):
        # a rule of the coupling's table alone, so the scene refuses it (blastfsi check too)
        if self.fictitious_state == "extend" and not self.implicit_drag:
            raise SceneError("fictitious_state", "'extend' replaces the fluid's increments in "
                             "the joint solve, which the explicit drag does not run",
                             value="extend", hint="set coupling.implicit_drag = true")

    def check_substeps(self, substeps: int) -> None:
        """Refuse what cannot run with ``substeps`` body sub-steps per step (multi-rate):
        'kinetic_lumped' books the drag's dissipation at the fluid's step, the sub-steps do
        not; fictitious_state = 'extend' replaces the fluid's increments in the joint solve, which
        the sub-steps do not run. Called by ``Scene.validate`` (so ``blastfsi check`` refuses
        them) and when the penalty system is built."""
        if self.energy_exchange == "kinetic_lumped" and substeps > 1:
            raise SceneError("coupling.energy_exchange", "'kinetic_lumped' books the drag's "
                             "dissipation at the fluid's step; the multi-rate bodies' sub-steps "
                             "do not", value=self.energy_exchange,
                             hint='set time.solid_substeps = 1 or use another energy_exchange')
        if self.fictitious_state == "extend" and substeps > 1:
            raise SceneError("coupling.fictitious_state", "'extend' replaces the fluid's "
                             "increments in the joint solve, which the multi-rate bodies' "
                             "sub-steps do not run", value=self.fictitious_state,
                             hint='set time.solid_substeps = 1 or fictitious_state = "evolve"')


@attrs.frozen
class DamagedPenaltyConfig(PenaltyConfig):
    """The damage-weighted penalty, C_pen = β (1 − d) E Δt / h²."""

    damage_weighted: bool = attrs.field(default=True, metadata={
        "doc": "multiply C_pen by (1 − min(d, damage_cap))"})
