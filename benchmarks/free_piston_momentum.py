"""Step by step: the strong free piston's momentum budget over the rows the slab shares (issue #16).

The slab has no unknowns of its own: its points' velocity is Σ_A N_A(x_P) v_A, and the momentum
rows A of every control point whose support holds a slab point (the set S) carry the slab's
inertia beside the gas's. Σ_{A∈S} N_A = 1 on the slab, so the sum of those rows reads

    M A_slab = −Σ_{A∈S} (fluid's row − the subtracted fictitious terms + the weak pressure term),

and with w = Σ_{A∈S} N_A (1 inside the slab, falling to 0 within 1.5 h outside its faces) the
weak pressure term's nodal ∫∂p cancels the subtraction's, so that

    M A_slab = H (p_back − p_front) − ∫_Ωf w (∂(ρu)/∂t + ∂(ρu² + p)/∂x)
               − (the fictitious gas's inertia by the fluid's quadrature − by the body points)

(and SUPG's part): the face difference, less the gas layers' own momentum balance beside the
faces, less what the two quadratures of the fictitious gas's inertia leave. Per step, per channel
height [kPa]: ``MA`` (the slab's completed coupling force), ``closed`` (the closed form's face
pressures at the slab's own velocity: p0 (1 − (γ−1)U/(2c0))^(2γ/(γ−1)) less the same ahead),
``faces`` (p at the back face less p at the front one, the field sampled densely over the
height), ``weak`` / ``fluid`` / ``sub`` (the three sums above, each completed with the last
pass's update as the code books it; MA + weak + fluid + sub = 0 but for the passes' residual:
``sum``), and from the field sampled densely (64-point Gauss per element, independent of the
code's quadrature): ``inert`` ∫_Ωf w ∂(ρu)/∂t (a difference over the step at fixed points),
``flux`` ∫_Ωf w ∂(ρu² + p)/∂x over the layers beside the faces (2 h each side), ``rhoA_w`` the
same layers' inertia if they moved as the slab does (∫_Ωf w ρ A), and ``inside`` ∫_Ωs
(∂(ρu)/∂t + ∂(ρu² + p)/∂x), the fictitious gas's balance (against −``sub``, its body-point
quadrature).

Run: ``python benchmarks/free_piston_momentum.py [--level 1] [--from 60] [--to 140]
[--solid-ratio 0.5] [--set coupling.KEY=VALUE ...]``; docs/verification/free_piston.md §8.4.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from blastfsi.core.simulation import Simulation

sys.path.insert(0, str(Path(__file__).resolve().parent))
import free_piston as fp  # noqa: E402
from free_piston_crossing import extend_options, step_parser  # noqa: E402


class RowSums:
    """Records, at each evaluation, the x-momentum rows' parts summed over the slab's rows."""

    def __init__(self, system):
        self.system, self.fluid = system, system.background
        self.parts = {}
        fluid = self.fluid
        own_residual, own_point, own_weak = (fluid.residual_into, fluid.point_residual_into,
                                             system._add_weak_pressure)

        def residual_into(t, dt):
            tangent = own_residual(t, dt)
            self.parts["fluid_res"] = fluid.block.residual[:, 1].copy()
            self.parts["fluid_mass"] = tangent.by_order[1][:, 1, :].copy()
            return tangent

        def point_residual_into(points, weights, out_res, out_mass):
            own_point(points, weights, out_res, out_mass)
            self.parts["sub_res"] = out_res[:, 1].copy()
            self.parts["sub_mass"] = out_mass[:, 1, :].copy()

        def add_weak(body, tr, volumes, res):
            before = res[:, 1].copy()
            own_weak(body, tr, volumes, res)
            self.parts["weak"] = res[:, 1] - before
            self.parts["rows"] = np.unique(tr.idx[tr.inside].ravel())
            self.parts["y_eval"] = fluid.block.q[0].copy()

        fluid.residual_into = residual_into
        fluid.point_residual_into = point_residual_into
        system._add_weak_pressure = add_weak

    def sums(self, dt: float) -> dict:
        """The last evaluation's parts over S, each completed with the last pass's update."""
        p, q = self.system.levels, self.parts
        delta = (self.fluid.block.q[0] - q["y_eval"]) / (p.gamma * dt)
        rows = q["rows"]
        fluid = q["fluid_res"] + p.alpha_m * np.einsum("ak,ak->a", q["fluid_mass"], delta)
        sub = q["sub_res"] + p.alpha_m * np.einsum("ak,ak->a", q["sub_mass"], delta)
        return {"fluid": fluid[rows].sum(), "sub": -sub[rows].sum(),
                "weak": q["weak"][rows].sum(), "rows": rows}


def dense_line(lo: float, hi: float, h: float, y: float, n: int = 64):
    """Gauss points (m, 2) and weights over [lo, hi], n per element of size h."""
    g, w = np.polynomial.legendre.leggauss(n)
    edges = np.arange(np.floor(lo / h), np.ceil(hi / h) + 1) * h
    edges = np.clip(edges, lo, hi)
    a, b = edges[:-1], edges[1:]
    keep = b > a
    a, b = a[keep], b[keep]
    x = (0.5 * (b - a)[:, None] * g + 0.5 * (a + b)[:, None]).ravel()
    wx = (0.5 * (b - a)[:, None] * w).ravel()
    return np.column_stack([x, np.full_like(x, y)]), wx


def main():
    ap = step_parser(60, 140)
    ap.add_argument("--solid-ratio", type=float, default=0.5,
                    help="the slab's point spacing over the fluid's h (the step kept at 0.5's)")
    args = ap.parse_args()
    options = extend_options(args.set)
    case = fp.CASES["piston"]
    sim = Simulation(fp.scene(case, "strong", args.level, 1e-4, "face", options,
                              {"stabilization": {"limiter": True}},
                              dt_scale=0.5 / args.solid_ratio, solid_ratio=args.solid_ratio),
                     write=False)
    h = 0.005 / 2**args.level
    height = 8 * h  # as in free_piston.scene
    slab, fluid, system = sim.solids["slab"], sim.background, sim.system
    recorder = RowSums(system)
    m = slab.masses
    x_com0 = float(m @ slab.positions()[:, 0] / m.sum())
    heights = (np.arange(64) + 0.5) / 64 * height
    totals = np.zeros(10)
    c0, k = np.sqrt(fp.GAMMA * fp.R * fp.T0), 2 * fp.GAMMA / (fp.GAMMA - 1)
    count = 0
    while sim.step_index < args.last:
        recording = sim.step_index + 1 >= args.first
        if recording:
            shift = float(m @ slab.positions()[:, 0] / m.sum()) - x_com0
            back = case.x0 + shift
            # the gas layers beside the faces at the step's start, where w reaches (1.5 h)
            layers = [dense_line(back - 2 * h, back, h, height / 2),
                      dense_line(back + case.thick, back + case.thick + 2 * h, h, height / 2)]
            layers.append(dense_line(back, back + case.thick, h, height / 2))
            pts = np.concatenate([pt for pt, _ in layers])
            wx = np.concatenate([wt for _, wt in layers])
            in_slab = np.arange(len(pts)) >= len(layers[0][1]) + len(layers[1][1])
            rho_u0 = fluid.probe("rho", pts) * fluid.probe("u1", pts)
        t0 = sim.t
        sim.advance()
        if not recording:
            continue
        dt = sim.t - t0
        s = recorder.sums(dt)
        ma = system.fsi_force[0][:, 0].sum()
        rows = s["rows"]
        idx, val, grad, _ = fluid.basis_at(pts, gradients=True)
        w = np.isin(idx, rows).astype(float)
        weight = (w * val).sum(axis=1)
        rho, u, p = (fluid.probe(k, pts) for k in ("rho", "u1", "p"))
        # ∂(ρu² + p)/∂x from the control values' gradients: ρ = p/(RT) by the gas law
        y = fluid.block.q[0]
        dp = np.einsum("pa,pa->p", grad[:, :, 0], y[idx, 0])
        du = np.einsum("pa,pa->p", grad[:, :, 0], y[idx, 1])
        dT = np.einsum("pa,pa->p", grad[:, :, 0], y[idx, 3])
        T = fluid.probe("T", pts)
        drho = rho * (dp / p - dT / T)
        dflux = drho * u * u + 2 * rho * u * du + dp
        gas = np.where(in_slab, 0.0, wx * weight)
        inert = float(gas @ ((rho * u - rho_u0) / dt))
        flux = float(gas @ dflux)
        a_slab = ma / m.sum()
        rho_a = float(gas @ rho) * a_slab
        # the fictitious gas's own momentum balance over the slab, densely
        inside = float(np.where(in_slab, wx, 0.0) @ ((rho * u - rho_u0) / dt + dflux))
        back = case.x0 + float(m @ slab.positions()[:, 0] / m.sum()) - x_com0
        faces = np.mean(fluid.probe("p", np.column_stack([np.full(64, back), heights]))
                        - fluid.probe("p", np.column_stack([np.full(64, back + case.thick),
                                                            heights])))
        u_slab = float(m @ slab.block.q[1][:, 0] / m.sum())
        closed = (case.p0 * (1 - (fp.GAMMA - 1) * u_slab / (2 * c0)) ** k
                  - 1e-4 * case.p0 * (1 + (fp.GAMMA - 1) * u_slab / (2 * c0)) ** k)
        row = np.array([ma / height, closed, faces, s["weak"] / height, s["fluid"] / height,
                        s["sub"] / height, inert, flux, rho_a, inside]) / 1e3
        totals += row
        count += 1
        print(f"{sim.step_index} X={(back - case.x0) * 1e3:.4f}mm " + format_row(row), flush=True)
    print(f"mean over steps {args.first}-{args.last}: " + format_row(totals / max(count, 1)))


def format_row(row: np.ndarray) -> str:
    names = ("MA", "closed", "faces", "weak", "fluid", "sub", "inert", "flux", "rhoA_w", "inside")
    return (" ".join(f"{n}={v:.1f}" for n, v in zip(names, row))
            + f" (sum {row[0] + row[3] + row[4] + row[5]:.2f}) kPa")


if __name__ == "__main__":
    main()
