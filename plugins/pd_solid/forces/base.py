"""The interface of a PD body's force model: one of PMB, correspondence semi-Lagrangian,
correspondence total-Lagrangian, chosen once when the body is built (:func:`.force_model_for`).

The body (:class:`~blastfsi.plugins.pd_solid.model.PDSolid`) owns what every model shares: the
point cloud, families, masses, per-pair damage (committed and trial), free points, reference
kernel weights and shape masses, loads and checkpoints. A force model is a part of the body: it
reads the body's arrays (``body._damage`` and the reference weights stay the same objects for the
body's life) and owns its own work arrays, history and committed Jacobian.

One step, as the body calls it::

    force_into(qa, dt, out)        # each pass: internal bond forces at the α level (trial state)
    commit_into(dt, damage) -> bool  # accepted step: commit the trial state; damage may grow
    damage_changed()               # after damage grew or was loaded: refresh what it invalidates
"""

from __future__ import annotations

import abc

import numpy as np


class ForceModel(abc.ABC):
    """How a PD body turns displacements into bond forces (see the module docstring)."""

    #: accumulated stress work [J/m] (correspondence); PMB stores its energy in the bonds
    stress_work: float = 0.0
    #: committed J per point (n,) (output and checkpoint; one array for the body's life)
    jac: np.ndarray

    def __init__(self, body):
        self.body = body

    @classmethod
    def check_parts(cls, config, damage) -> None:
        """Refuse a damage model (or a config) this force model cannot use (SceneError)."""
        return None

    @classmethod
    def breaks_bonds(cls, config) -> bool:
        """Whether bonds break without a damage model (PMB with a critical stretch)."""
        return False

    @abc.abstractmethod
    def force_into(self, qa: list, dt: float, out: np.ndarray) -> None:
        """Internal bond forces (n, 2) [N/m] at the α-level state ``qa``, into ``out``."""

    @abc.abstractmethod
    def commit_into(self, dt: float, damage: np.ndarray) -> bool:
        """Commit the accepted step (the body's ``q`` is final); advance the per-pair
        ``damage`` in place (irreversibly). True when it grew."""

    @abc.abstractmethod
    def damage_changed(self) -> None:
        """Refresh what the body's bond damage invalidates (after it grew)."""

    def restored(self) -> None:
        """After a checkpoint load: trial state from the committed one, weights from damage."""
        self.damage_changed()

    @abc.abstractmethod
    def wave_speed(self) -> float:
        """Plane-strain P-wave speed [m/s]."""

    def stable_speed(self) -> float:
        """The wave speed that sets the stable step [m/s] (the fastest one)."""
        return self.wave_speed()

    @abc.abstractmethod
    def strain_energy(self) -> float:
        """Stored energy [J/m]."""

    @abc.abstractmethod
    def jacobian_to_check(self) -> tuple[np.ndarray, np.ndarray | bool]:
        """(J (n,), where J is meaningful: a bool mask or True) for the body's inversion check."""

    def point_stress(self) -> np.ndarray:
        """Point Cauchy stress (n, 3, 3); zero where the model has no stress."""
        return np.zeros((self.body.n, 3, 3))

    def point_data(self) -> dict[str, np.ndarray]:
        """Fields the model adds to the body's field output."""
        return {}

    def state_arrays(self) -> dict[str, np.ndarray]:
        """The model's checkpoint arrays under their keys (live arrays, for loading)."""
        return {"jacobian": self.jac}

    def debug_arrays(self) -> dict[str, np.ndarray]:
        """Kernel outputs that BLASTFSI_DEBUG=1 checks for finiteness, by name."""
        return {}
