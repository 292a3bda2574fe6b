"""The Sedov–Taylor point blast: the self-similar strong-shock solution in planar, cylindrical
or spherical geometry, uniform ambient density ρ0 at rest and zero ambient pressure
(a reference for the fluid's verification, docs/verification/fluid.md §5).

Similarity form (Sedov, *Similarity and Dimensional Methods in Mechanics*, 1959, ch. IV): with
j = 1, 2, 3 the geometry, δ = 2/(j + 2), R(t) = ξ0 (E t²/ρ0)^(1/(j+2)) the shock radius and
ξ = r/R,

    u = Ṙ f(ξ),   ρ = ρ0 g(ξ),   p = ρ0 Ṙ² h(ξ),

and mass, momentum and entropy conservation become three ODEs in ξ,

    (f − ξ) g' + g f' + (j − 1) g f / ξ = 0
    (f − ξ) f' + h'/g + (1 − 1/δ) f = 0
    (f − ξ)(h'/h − γ g'/g) + 2 (1 − 1/δ) = 0,

started at the shock from the strong-shock Rankine–Hugoniot states f = h = 2/(γ + 1),
g = (γ + 1)/(γ − 1) and integrated inward (scipy). The energy E = σ_j ∫0^R (ρu²/2 + p/(γ−1))
r^(j−1) dr (σ = 2, 2π, 4π) fixes α = σ_j δ² ∫0^1 (g f²/2 + h/(γ − 1)) ξ^(j−1) dξ and
ξ0 = α^(−1/(j+2)) (Kamm & Timmes, LA-UR-07-2849, 2007, tabulate α).
"""

from __future__ import annotations

import math

import attrs
import numpy as np
from scipy.integrate import quad, solve_ivp

_SIGMA = {1: 2.0, 2: 2.0 * math.pi, 3: 4.0 * math.pi}


def _rates(s, y, j, gamma, delta):
    """d/d(ln ξ) of (f, ln g, ln h) from the three similarity ODEs (a 3×3 linear system solved
    by hand). Logarithms: g falls by orders of magnitude towards the centre."""
    xi = math.exp(s)
    f, lng, lnh = y
    w = f - xi
    k = 1.0 - 1.0 / delta
    a = math.exp(lnh - lng)                     # h/g = c²/(γ Ṙ²)
    df = (gamma * a * (j - 1) * f / xi + 2.0 * k * a - k * f * w) / (w * w - gamma * a)
    dlng = -(df + (j - 1) * f / xi) / w
    dlnh = gamma * dlng - 2.0 * k / w
    return [xi * df, xi * dlng, xi * dlnh]


@attrs.frozen
class SedovSolution:
    """The similarity profiles of one (geometry, γ); call with (r, t) for ρ, u, p."""

    j: int
    gamma: float
    rho0: float
    energy: float
    alpha: float
    _profile: object = attrs.field(repr=False)

    @classmethod
    def solve(cls, j: int, gamma: float, rho0: float = 1.0, energy: float = 1.0,
              xi_min: float = 1e-3) -> SedovSolution:
        """Integrate the ODEs from the shock (ξ = 1) to ``xi_min`` and the energy integral.

        Inside ``xi_min`` the centre's asymptotic form is used (f = ξ/γ, h constant,
        g ∝ ξ^(j/(γ−1)): the ODEs' node at the centre, which an inward integration leaves
        through round-off below ξ ≈ 1e-4)."""
        if j not in _SIGMA:
            raise ValueError(f"geometry j must be 1, 2 or 3, got {j}")
        delta = 2.0 / (j + 2)
        shock = [2.0 / (gamma + 1.0), math.log((gamma + 1.0) / (gamma - 1.0)),
                 math.log(2.0 / (gamma + 1.0))]
        sol = solve_ivp(_rates, (0.0, math.log(xi_min)), shock, args=(j, gamma, delta),
                        method="DOP853", rtol=1e-12, atol=1e-13, dense_output=True)
        if not sol.success:
            raise RuntimeError(f"Sedov ODEs: {sol.message}")

        _, lng_c, lnh_c = sol.y[:, -1]

        def profile(xi):
            xi = np.asarray(xi, float)
            f, lng, lnh = sol.sol(np.log(np.maximum(xi, xi_min)))
            core = xi < xi_min
            f = np.where(core, xi / gamma, f)
            lng = np.where(core, lng_c + j / (gamma - 1.0) * np.log(np.maximum(xi, 1e-300) /
                                                                      xi_min), lng)
            return f, np.exp(lng), np.exp(np.where(core, lnh_c, lnh))

        def density(xi):
            f, g, h = profile(xi)
            return (0.5 * g * f * f + h / (gamma - 1.0)) * xi ** (j - 1)

        # the profiles vary fastest just behind the shock: split the integral there
        integral = sum(quad(density, a, b, epsabs=1e-13, epsrel=1e-11, limit=200)[0]
                       for a, b in ((xi_min, 0.9), (0.9, 0.99), (0.99, 1.0)))
        # the core: the internal energy of the constant centre pressure (its ρu² ~ ξ^(j/(γ−1)+2))
        integral += math.exp(lnh_c) / (gamma - 1.0) * xi_min ** j / j
        alpha = _SIGMA[j] * delta * delta * integral
        return cls(j, gamma, rho0, energy, alpha, profile)

    @property
    def xi0(self) -> float:
        """R(t) = ξ0 (E t²/ρ0)^(1/(j+2))."""
        return self.alpha ** (-1.0 / (self.j + 2))

    def shock_radius(self, t) -> np.ndarray:
        return self.xi0 * (self.energy * np.asarray(t, float) ** 2 / self.rho0) ** (
            1.0 / (self.j + 2))

    def __call__(self, r, t: float):
        """(ρ, u, p) at radii r [m] and time t [s]: the ambient ρ0 at rest, p = 0, outside R."""
        r = np.asarray(r, float)
        big_r = float(self.shock_radius(t))
        r_dot = 2.0 / (self.j + 2) * big_r / t
        xi = np.clip(r / big_r, 0.0, 1.0)
        f, g, h = self._profile(xi)
        inside = r <= big_r
        rho = np.where(inside, self.rho0 * g, self.rho0)
        u = np.where(inside, r_dot * f, 0.0)
        p = np.where(inside, self.rho0 * r_dot ** 2 * h, 0.0)
        return rho, u, p
