"""Step by step: the strong free piston's back face as it crosses control points (issue #16).

For each step from ``--from`` to ``--to`` of the free piston (benchmarks/free_piston.py's scene,
strong coupling, §6's sets: ``capturing_in_bodies = none``, the limiter on, ``fictitious_state =
extend``): the slab's X and U, the closed form's back-face pressure at the slab's own U
(p0 (1 − (γ−1)U/(2c0))^(2γ/(γ−1))), the field's p at the back face on the mid-line split into
the control points outside the cover and those covered, the body-point quadrature of ∫∂p/∂x
over the slab (the weak pressure term's net load, per channel height) against the face
difference p(back) − p(front) averaged over the height, the slab's coupling force M A per
height, and the mid-line control points around the back face: x − x0 [mm], covered (*), p
[kPa] and the share of the basis function in the gas (1 − Σ_P V_P N_A(x_P) / ∫N_A).

Run: ``python benchmarks/free_piston_crossing.py [--level 1] [--from 80] [--to 130]
[--set coupling.KEY=VALUE ...]``; docs/verification/free_piston.md §8.1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from blastfsi.core.scene import parse_override
from blastfsi.core.simulation import Simulation
from blastfsi.coupling.base import basis_measure

sys.path.insert(0, str(Path(__file__).resolve().parent))
import free_piston as fp  # noqa: E402


def step_parser(first: int, last: int) -> argparse.ArgumentParser:
    """The step-by-step scripts' options: the level, the steps printed, coupling overrides."""
    ap = argparse.ArgumentParser()
    ap.add_argument("--level", type=int, default=1)
    ap.add_argument("--from", dest="first", type=int, default=first)
    ap.add_argument("--to", dest="last", type=int, default=last)
    ap.add_argument("--set", action="append", default=[], metavar="coupling.KEY=VALUE")
    return ap


def extend_options(items: list[str]) -> dict:
    """§6's strong options (capturing off in the slab, ``extend``) with ``--set`` overrides."""
    options = {"capturing_in_bodies": "none", "fictitious_state": "extend"}
    for item in items:
        parts, value = parse_override(item)
        options[parts[-1]] = value
    return options


def main():
    args = step_parser(80, 130).parse_args()
    options = extend_options(args.set)
    case = fp.CASES["piston"]
    sim = Simulation(fp.scene(case, "strong", args.level, 1e-4, "face", options,
                              {"stabilization": {"limiter": True}}), write=False)
    h = 0.005 / 2**args.level
    height = 8 * h  # as in free_piston.scene
    slab, fluid, system = sim.solids["slab"], sim.background, sim.system
    m, cp = slab.masses, fluid.control_points
    x_com0 = float(m @ slab.positions()[:, 0] / m.sum())
    rows_y = np.unique(np.round(cp[:, 1], 12))
    line = np.flatnonzero(np.isclose(cp[:, 1], rows_y[len(rows_y) // 2]))
    line = line[np.argsort(cp[line, 0])]
    c0, k = np.sqrt(fp.GAMMA * fp.R * fp.T0), 2 * fp.GAMMA / (fp.GAMMA - 1)
    heights = (np.arange(64) + 0.5) / 64 * height
    while sim.step_index < args.last:
        sim.advance()
        if sim.step_index < args.first:
            continue
        x_pts = slab.positions()
        shift = float(m @ x_pts[:, 0] / m.sum()) - x_com0
        u = float(m @ slab.block.q[1][:, 0] / m.sum())
        back = case.x0 + shift
        p_closed = case.p0 * (1 - (fp.GAMMA - 1) * u / (2 * c0)) ** k
        covered = np.zeros(len(cp), bool)
        if system._covered is not None:
            covered[system._covered] = True
        p = fluid.block.q[0][:, fluid.pressure_component]
        idx, val, _, _ = fluid.basis_at(np.array([[back, height / 2]]))
        at_face = val[0] * p[idx[0]]
        idx, val, grad, inside = fluid.basis_at(x_pts, gradients=True)
        share = np.zeros(len(cp))
        for solid, tr in zip(system.solids, system.transfers):
            w = np.where(tr.inside, solid.volumes, 0.0)[:, None] * tr.val
            share += np.bincount(tr.idx.ravel(), weights=w.ravel(), minlength=len(cp))
        share = 1.0 - share / basis_measure(fluid)
        dpdx = np.einsum("pa,pa->p", grad[:, :, 0], p[idx])
        load = -float(np.where(inside, slab.volumes, 0.0) @ dpdx) / height
        faces = [fluid.probe("p", np.column_stack([np.full(64, x), heights]))
                 for x in (back, back + case.thick)]
        near = line[(cp[line, 0] > back - 2.6 * h) & (cp[line, 0] < back + 3.1 * h)]
        points = " ".join(f"{(cp[a, 0] - case.x0) * 1e3:.2f}{'*' if covered[a] else ''}:"
                          f"{p[a] / 1e3:.1f}({share[a]:.4f})" for a in near)
        print(f"{sim.step_index} t={sim.t * 1e6:.2f}us X={shift * 1e3:.4f}mm U={u:.3f} "
              f"p_closed={p_closed / 1e3:.1f} p_face={at_face.sum() / 1e3:.1f} (outside "
              f"{at_face[~covered[idx[0]]].sum() / 1e3:.1f}, covered "
              f"{at_face[covered[idx[0]]].sum() / 1e3:.1f}) load={load / 1e3:.1f} "
              f"faces={np.mean(faces[0] - faces[1]) / 1e3:.1f} MA/H="
              f"{system.fsi_force[0][:, 0].sum() / height / 1e3:.1f} kPa | {points}", flush=True)


if __name__ == "__main__":
    main()
