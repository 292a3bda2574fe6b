"""blastfsi: immersed fluid–structure interaction under air blast.

The public Python API, one import away::

    import blastfsi

    scene = blastfsi.Scene.from_toml("examples/chamber_detonation.toml")
    sim = blastfsi.Simulation(scene, run_dir="runs/chamber").run()
    blastfsi.plot_run(sim.run_dir)

or built in Python from the configs of the built-in plugins, e.g.
``blastfsi.ComponentSpec(blastfsi.PenaltyConfig(beta=3.0))`` (the type follows from the config).
Names load on first use, so ``import blastfsi`` stays cheap: no plugin, kernel or numba import.
The modules behind them (``blastfsi.core.*``, ``blastfsi.plugins.*``, ``blastfsi.coupling.*``,
``blastfsi.tools.*``) stay importable for everything else.
"""

from __future__ import annotations

import importlib
from importlib import metadata

try:
    __version__ = metadata.version("blastfsi")
except metadata.PackageNotFoundError:  # a source tree that is not installed
    __version__ = "0+unknown"

#: public name -> module that defines it
_EXPORTS = {
    **dict.fromkeys(("Scene", "ComponentSpec", "BodySpec", "TimeConfig", "OutputConfig",
                     "ProbeSpec"), "blastfsi.core.scene"),
    "Simulation": "blastfsi.core.simulation",
    **dict.fromkeys(("plot_run", "plot_runs"), "blastfsi.tools.plotting"),
    "read_series": "blastfsi.core.outputs",
    **dict.fromkeys(("Component", "get_registry"), "blastfsi.core.registry"),
    "hookimpl": "blastfsi.core.hookspecs",
    **dict.fromkeys(("BlastFSIError", "SceneError", "PluginError", "InterfaceError",
                     "InstabilityError", "TimeStepError", "CheckpointError"),
                    "blastfsi.core.errors"),
    # the configs of the built-in plugins
    "IGAFluidConfig": "blastfsi.plugins.iga_fluid.config",
    "FVFluidConfig": "blastfsi.plugins.fv_fluid.config",
    "IdealGasConfig": "blastfsi.plugins.iga_fluid.gas",
    "PDSolidConfig": "blastfsi.plugins.pd_solid.config",
    "GeometryConfig": "blastfsi.plugins.geometry.config",
    "RKPMSolidConfig": "blastfsi.plugins.rkpm_solid.config",
    **dict.fromkeys(("ElasticConfig", "J2Config", "DuctileConfig", "BrittleConfig"),
                    "blastfsi.plugins.materials.config"),
    **dict.fromkeys(("StrongConfig", "PenaltyConfig", "DamagedPenaltyConfig"),
                    "blastfsi.coupling.config"),
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'blastfsi' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value          # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
