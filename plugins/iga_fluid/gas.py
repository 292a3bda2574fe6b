"""Gas models (equations of state) for the IGA fluid, as plugins of kind ``gas``.

The solver never knows which gas it runs: everything it needs at a point is the thermodynamic
table of :meth:`~blastfsi.core.interfaces.GasModel.thermo_into` (the contract and its column
names live in ``core/interfaces.py``, beside the other plugin kinds') — density ρ(p, T), specific
internal energy e(p, T), the partial derivatives ρ_p, ρ_T, (ρe)_p, (ρe)_T, and the sound speed c —
from which the residual kernel builds A0 = ∂U/∂Y and A_i = ∂F_i/∂Y for any equation of state (see
:func:`.kernels.euler_matrices_into`). A stiffened gas or JWL is a new :class:`GasModel`
subclass registered through the ``blastfsi_gas_models`` hook; the solver does not change.

This module is cheap to import (numpy, attrs only); compiled kernels are imported on first use.
"""

from __future__ import annotations

import attrs
import numpy as np

from blastfsi.core.config import positive
from blastfsi.core.interfaces import GasModel


@attrs.frozen
class IdealGasConfig:
    """Calorically perfect ideal gas p = ρ R T, e = c_v T."""

    gamma: float = attrs.field(default=1.4, validator=positive,
                               metadata={"doc": "ratio of specific heats c_p/c_v (> 1)"})
    R: float = attrs.field(default=287.05, validator=positive,
                           metadata={"doc": "specific gas constant", "units": "J/(kg K)"})

    def __attrs_post_init__(self):
        if not self.gamma > 1.0:
            raise ValueError(f"gamma must be > 1 for an ideal gas (got {self.gamma})")


class IdealGas(GasModel):
    """Ideal gas: ρ = p/(RT), e = c_v T with c_v = R/(γ − 1), c = sqrt(γ R T)."""

    name = "ideal"

    def __init__(self, config: IdealGasConfig | None = None):
        self.config = config or IdealGasConfig()
        self.gamma = float(self.config.gamma)
        self.R = float(self.config.R)
        self.cv = self.R / (self.gamma - 1.0)
        self.cp = self.cv + self.R
        self._kernel = None

    def thermo_into(self, p, T, out):
        if self._kernel is None:
            from .kernels import ideal_gas_thermo_into
            self._kernel = ideal_gas_thermo_into
        self._kernel(p, T, self.R, self.cv, self.gamma, out)

    def density(self, p, T):
        return np.asarray(p) / (self.R * np.asarray(T))

    def internal_energy(self, p, T):
        return self.cv * np.asarray(T) + 0.0 * np.asarray(p)

    def sound_speed(self, p, T):
        return np.sqrt(self.gamma * self.R * np.asarray(T))

    def pT_from_rho_e(self, rho, e):
        T = np.asarray(e) / self.cv
        return np.asarray(rho) * self.R * T, T

    def describe(self) -> str:
        return f"ideal gas, gamma = {self.gamma:g}, R = {self.R:g} J/(kg K)"


def build_ideal_gas(config: IdealGasConfig) -> IdealGas:
    return IdealGas(config)

