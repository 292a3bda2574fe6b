"""Stiffened gas for the IGA fluid: p = (γ − 1) ρ e − γ p∞, a :class:`GasModel`.

With the temperature closure e = c_v T + p∞/ρ (so ρe = ρ c_v T + p∞) the table that the solver
asks for in (p, T) has closed forms; write R = (γ − 1) c_v::

    ρ = (p + p∞) / (R T)          ∂ρ/∂p = 1 / (R T)        ∂ρ/∂T = −ρ / T
    e = c_v T + p∞ / ρ            ∂(ρe)/∂p = 1 / (γ − 1)    ∂(ρe)/∂T = 0
    c² = γ (p + p∞) / ρ = γ R T

(∂(ρe)/∂p: ρe = (p + p∞)/(γ − 1) + p∞, independent of T at fixed p.) p∞ = 0 is the ideal gas.
The solver builds A0 = ∂U/∂Y from this table; ``tests/test_gas.py`` checks it against
complex-step derivatives of U(Y) built from ρ(p, T) and e(p, T) alone.
"""

from __future__ import annotations

import numpy as np

from blastfsi.core import interfaces as thermo
from blastfsi.core.interfaces import GasModel

from .config import StiffenedGasConfig

# the thermodynamic table's columns, as the interface names them (not a copy of their values)
RHO, E_INT, RHO_P, RHO_T = thermo.RHO, thermo.E_INT, thermo.RHO_P, thermo.RHO_T
RHOE_P, RHOE_T, C_SOUND = thermo.RHOE_P, thermo.RHOE_T, thermo.C_SOUND


class StiffenedGas(GasModel):
    """Stiffened gas (see the module docstring); thermo_into writes into ``out`` only."""

    name = "stiffened"

    def __init__(self, config: StiffenedGasConfig | None = None):
        self.config = config or StiffenedGasConfig()
        self.gamma = float(self.config.gamma)
        self.p_inf = float(self.config.p_inf)
        self.cv = float(self.config.cv)
        self.R = (self.gamma - 1.0) * self.cv

    def thermo_into(self, p, T, out):
        # Every intermediate lives in a column of ``out`` that is overwritten afterwards.
        rho, e, rp, rt = out[:, RHO], out[:, E_INT], out[:, RHO_P], out[:, RHO_T]
        np.multiply(T, self.R, out=rt)              # R T
        np.divide(1.0, rt, out=rp)                  # ∂ρ/∂p = 1/(R T)
        np.add(p, self.p_inf, out=e)                # p + p∞
        np.multiply(e, rp, out=rho)                 # ρ
        np.divide(rho, T, out=rt)
        np.negative(rt, out=rt)                     # ∂ρ/∂T = −ρ/T
        np.multiply(T, self.cv, out=out[:, RHOE_P])
        np.divide(self.p_inf, rho, out=e)
        e += out[:, RHOE_P]                         # e = c_v T + p∞/ρ
        out[:, RHOE_P] = 1.0 / (self.gamma - 1.0)
        out[:, RHOE_T] = 0.0
        np.multiply(T, self.gamma * self.R, out=out[:, C_SOUND])
        np.sqrt(out[:, C_SOUND], out=out[:, C_SOUND])

    def density(self, p, T):
        return (np.asarray(p) + self.p_inf) / (self.R * np.asarray(T))

    def internal_energy(self, p, T):
        return self.cv * np.asarray(T) + self.p_inf / self.density(p, T)

    def sound_speed(self, p, T):
        return np.sqrt(self.gamma * self.R * np.asarray(T) + 0.0 * np.asarray(p))

    def pT_from_rho_e(self, rho, e):
        rho, e = np.asarray(rho), np.asarray(e)
        p = (self.gamma - 1.0) * rho * e - self.gamma * self.p_inf
        return p, (e - self.p_inf / rho) / self.cv

    def describe(self) -> str:
        return (f"stiffened gas, gamma = {self.gamma:g}, p_inf = {self.p_inf:g} Pa, "
                f"c_v = {self.cv:g} J/(kg K)")
