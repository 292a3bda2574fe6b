"""The plugin API of blastfsi: hook specifications.

This file is the reference for plugin authors (see also ``docs/plugins.md``). A plugin is a
module with functions decorated by :data:`hookimpl`, registered through the entry-point group
``blastfsi`` in its distribution's metadata::

    [project.entry-points.blastfsi]
    my_solid = "my_package.plugin"

Each hook returns a list of :class:`~blastfsi.core.registry.Component` entries: a name (what a
scene writes in ``type = "..."``), a frozen attrs config class (the scene table's keys) and a
``build`` callable. Hooks are for discovery and construction only; nothing here is called inside
the time loop. Importing a plugin module must be cheap: import kernels inside ``build``, so a
scene pays only for what it uses.

``build`` signatures by kind:

=============  ==========================================================  ==============
kind           build(...)                                                  returns
=============  ==========================================================  =====================
background     ``build(config, levels, parts)``                            BackgroundSolver
solid          ``build(config, material, damage, levels)``                 ForegroundSolid
coupling       ``build(config, levels)``                                   CouplingOperator
material       ``build(config)``                                           Material
damage         ``build(config)``                                           DamageModel
gas            ``build(config)``                                           GasModel
=============  ==========================================================  =====================

``levels`` is the :class:`~blastfsi.core.levels.StepLevels` of the integrator that will advance
the part (α_m, α_f, γ, β, passes, the order-2 stability limit); the built object keeps it as its
``levels`` and evaluates at those levels, assuming nothing else about the integrator. ``parts``
maps each component nested in a background's config (a ``component_field``, such as the IGA
fluid's ``gas``) to the component the registry built from it.

The factory Protocols below (:data:`FACTORIES`) are that table in code: the registry checks
every ``build`` against its kind's Protocol when the plugin is loaded, and every config class is
a frozen attrs class (``@attrs.frozen``).
=======
A config class may also offer, for the scene's whole-scene checks before anything is built
(``core/consistency.py``; each optional):

* ``bounds() -> (lower, upper)``: a background's domain, a solid's bounding box [m];
* ``contains(points) -> bool array``: whether points (m, d) lie strictly inside a solid's
  shape (overlap checks; without it the bounding box stands for the shape);
* ``probe_fields``: the field names a background's probes may sample;
* ``estimate_bytes() -> int``: the memory the built part will hold, from its config alone
  (a scene over ``limits.memory_fraction`` of the available memory is refused);
* ``requires_damage``: a coupling's config that weights by damage, so that every body must
  carry a damage model;
* ``check_substeps(substeps)``: a coupling's config that cannot run with ``time.solid_substeps``
  body sub-steps per step raises :class:`~blastfsi.core.errors.SceneError` (the penalty's
  ``kinetic_lumped``), so that ``blastfsi check`` refuses what the build would.

A config that validates itself may raise :class:`~blastfsi.core.errors.SceneError` with a key
path relative to its own table (``"regions[0]"``); the scene puts it below the table's path.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Protocol

import pluggy

if TYPE_CHECKING:  # the interfaces are for type checkers; importing them here is not needed
    from .interfaces import (
        BackgroundSolver,
        CouplingOperator,
        DamageModel,
        ForegroundSolid,
        Material,
    )
    from .levels import StepLevels

PROJECT = "blastfsi"

hookspec = pluggy.HookspecMarker(PROJECT)
hookimpl = pluggy.HookimplMarker(PROJECT)


@hookspec
def blastfsi_background_solvers():
    """Background field solvers (kind ``background``), e.g. the IGA compressible-flow solver.

    The built object implements :class:`~blastfsi.core.interfaces.BackgroundSolver`.
    """


@hookspec
def blastfsi_solids():
    """Foreground solids (kind ``solid``): point-cloud bodies such as PD or RKPM.

    The built object implements :class:`~blastfsi.core.interfaces.ForegroundSolid`. ``build``
    receives the already built material and damage model (``None`` without damage).
    """


@hookspec
def blastfsi_couplings():
    """Coupling operators (kind ``coupling``): strong, penalty, damaged penalty, ...

    The built object implements :class:`~blastfsi.core.interfaces.CouplingOperator`.
    """


@hookspec
def blastfsi_materials():
    """Constitutive laws (kind ``material``), shared by every solid.

    The built object implements :class:`~blastfsi.core.interfaces.Material`.
    """


@hookspec
def blastfsi_damage_models():
    """Damage models (kind ``damage``): ductile plastic-strain ramp, brittle principal stress, ...

    The built object implements :class:`~blastfsi.core.interfaces.DamageModel`.
    """


@hookspec
def blastfsi_gas_models():
    """Equations of state for a background fluid (kind ``gas``): ideal gas, stiffened gas, ...

    The contract of the built object is defined by the fluid plugin that uses it
    (``blastfsi.core.interfaces.GasModel``).
    """


# -- what ``build`` of each kind is called with --------------------------------------------------

class BackgroundFactory(Protocol):
    def __call__(self, config: Any, levels: StepLevels, parts: dict[str, Any], /
                 ) -> BackgroundSolver: ...


class SolidFactory(Protocol):
    def __call__(self, config: Any, material: Material, damage: DamageModel | None,
                 levels: StepLevels, /) -> ForegroundSolid: ...


class CouplingFactory(Protocol):
    def __call__(self, config: Any, levels: StepLevels, /) -> CouplingOperator: ...


class MaterialFactory(Protocol):
    def __call__(self, config: Any, /) -> Material: ...


class DamageFactory(Protocol):
    def __call__(self, config: Any, /) -> DamageModel: ...


class GasFactory(Protocol):
    """The built gas model implements ``blastfsi.core.interfaces.GasModel``."""

    def __call__(self, config: Any, /) -> Any: ...


#: the factory Protocol of each component kind
FACTORIES: dict[str, type] = {
    "background": BackgroundFactory, "solid": SolidFactory, "coupling": CouplingFactory,
    "material": MaterialFactory, "damage": DamageFactory, "gas": GasFactory,
}
