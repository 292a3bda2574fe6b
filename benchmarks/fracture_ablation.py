"""Kalthoff–Winkler, correspondence + brittle: where does damage away from the cracks come from?

    python benchmarks/fracture_ablation.py variant VARIANT LEVEL [--impact 32] [--end 5e-5]
    python benchmarks/fracture_ablation.py elastic MODEL LEVEL [--impact 32] [--end 6e-5]

``variant`` runs ``examples/fracture/kalthoff_winkler.toml --variant brittle`` (the scene
before session 10) with one of issue #19's suspects switched off or changed (VARIANT):
``shipped``; ``no_stabilisation`` (the bond gradient is the
mean of the two points' gradients, without the bond-associative correction);
``linear_rk`` (``rk_order = 1``: no quadratic-to-linear gradient fallback); ``bond_normal``
(damage from the bond's normal stress ξ̂·σ·ξ̂ instead of the maximum principal stress);
``point_stress`` (from the maximum principal of the two points' kernel-averaged stress). It
prints the points with damage ≥ 0.05 at the struck edge (x < 2δ between the notches, farther
than δ from them), between the notches (the rest of x < 50 mm there) and at the back face's
centre (x > 100 mm − 2δ, |y − 100 mm| < 40 mm). The switches replace a kernel or the damage
update of this process only (nothing shipped has them).

``elastic`` runs the plate without damage (MODEL ``cc``: the brittle variant's, m = 2.5; or
``pmb``) and prints the peak tensile
principal stress and its time in three regions (back-face centre: x > 90 mm, |y − 100| < 10 mm;
between the notches: 10 < x < 45 mm, |y − 100| < 15 mm; struck edge: x < 10 mm there): for the
correspondence model its point stress and its bond stress, for the PMB (which has no stress)
σ = λ tr ε I + 2με of its displacements by central differences on the grid (λ = μ = 0.4E):
a reference that shares none of the correspondence model's stress machinery.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pd_fracture import KW_MIRROR_Y, scene_data  # noqa: E402

from blastfsi.core.scene import Scene  # noqa: E402
from blastfsi.core.simulation import Simulation  # noqa: E402
from blastfsi.plugins.materials import kernels as MK  # noqa: E402
from blastfsi.plugins.pd_solid import kernels as K  # noqa: E402

VARIANTS = ("shipped", "no_stabilisation", "linear_rk", "bond_normal", "point_stress")


@njit(cache=True)
def _mean_bond_gradient(values, x, pairs, g_node, out):
    """The bond gradient without the bond-associative correction: ½(G_i + G_j)."""
    for p in range(pairs.shape[0]):
        i = pairs[p, 0]
        j = pairs[p, 1]
        for a in range(2):
            for b in range(2):
                out[p, a, b] = 0.5 * (g_node[i, a, b] + g_node[j, a, b])


@njit(cache=True)
def _bond_normal_damage(cauchy, x, pairs, sigma_t, r_th, damage_old, damage_new):
    """d⁺ = max(d, ramp(ξ̂·σ·ξ̂ / σ_t)) per pair, ξ the current bond."""
    for p in range(pairs.shape[0]):
        i = pairs[p, 0]
        j = pairs[p, 1]
        y0 = x[j, 0] - x[i, 0]
        y1 = x[j, 1] - x[i, 1]
        normal = (cauchy[p, 0, 0] * y0 * y0 + 2.0 * cauchy[p, 0, 1] * y0 * y1
                  + cauchy[p, 1, 1] * y1 * y1) / (y0 * y0 + y1 * y1)
        damage_new[p] = max(damage_old[p], MK.ramp(normal / sigma_t, r_th, 1.0))


def _point_average(solid, per_pair):
    """Kernel-weighted point average (n, 3, 3) of a per-pair (n_pairs, 3, 3) tensor."""
    fam, out, tmp = solid.fam, np.empty((solid.n, 3, 3)), np.empty(solid.n)
    for a in range(3):
        for b in range(3):
            K.point_average_into(solid._omega0_ref, solid.volumes, fam.offsets, fam.neighbors,
                                 fam.pair_of, np.ascontiguousarray(per_pair[:, a, b]),
                                 solid._m0_ref, tmp)
            out[:, a, b] = tmp
    return out


def _switch(variant, solid):
    """Install the variant's change on a built correspondence body (this process only)."""
    model, pairs = solid.damage_model, solid.fam.pairs
    if variant == "no_stabilisation":
        K.bond_gradient_into = _mean_bond_gradient
    elif variant == "bond_normal":
        def update(cauchy, history, old, new):
            _bond_normal_damage(cauchy, solid.forces._x, pairs, model.sigma_cr, model.r_th,
                                old, new)
        model.update_damage_into = update
    elif variant == "point_stress":
        def update(cauchy, history, old, new):
            avg = _point_average(solid, cauchy)
            both = 0.5 * (avg[pairs[:, 0]] + avg[pairs[:, 1]])
            MK.brittle_damage_into(both, model.sigma_cr, model.r_th, model.r_cr, False, 1.0,
                                   old, new)
        model.update_damage_into = update


def _simulation(data, end):
    data["time"]["end"] = end
    data["output"]["fields_at"] = []
    sim = Simulation(Scene.from_dict(data), write=False)
    return sim, next(iter(sim.solids.values()))


def run_variant(variant, level, impact, end) -> dict:
    data = scene_data("kw_cc", level, impact, variants=("brittle",))
    if variant == "linear_rk":
        data["bodies"][0]["solid"]["rk_order"] = 1
    sim, solid = _simulation(data, end)
    _switch(variant, solid)
    sim.run(progress=False, handle_signals=False)
    X, d, delta = solid.reference_positions, solid.damage(), solid.delta
    dy = np.abs(X[:, 1] - KW_MIRROR_Y)
    edge = (X[:, 0] < 2 * delta) & (dy < 0.025 - delta)
    between = (X[:, 0] < 0.05) & (dy < 0.025 - delta) & ~edge
    back = (X[:, 0] > 0.1 - 2 * delta) & (dy < 0.04)
    hit = d >= 0.05
    return {"variant": variant, "level": level, "impact": impact, "end": end,
            "struck_edge": int(np.count_nonzero(hit & edge)),
            "between_notches": int(np.count_nonzero(hit & between)),
            "back_face_centre": int(np.count_nonzero(hit & back)),
            "damaged": int(np.count_nonzero(d >= 0.5))}


def _principal(s):
    """Largest principal value per row of (n, 2, 2) or (n, 3, 3) stresses (σ33 included)."""
    c = 0.5 * (s[:, 0, 0] + s[:, 1, 1])
    r = np.sqrt(0.25 * (s[:, 0, 0] - s[:, 1, 1]) ** 2 + s[:, 0, 1] ** 2)
    return np.maximum(c + r, s[:, 2, 2]) if s.shape[1] == 3 else c + r


def _grid_stress(solid, youngs_modulus):
    """σ (n, 2, 2) of the displacements by central differences on the body's grid."""
    X, h = solid.reference_positions, solid.spacing
    ix = np.rint(X[:, 0] / h - 0.5).astype(int)
    iy = np.rint(X[:, 1] / h - 0.5).astype(int)
    u = np.zeros((ix.max() + 1, iy.max() + 1, 2))
    u[ix, iy] = solid.block.q[0]
    gx, gy = np.gradient(u, h, axis=0)[ix, iy], np.gradient(u, h, axis=1)[ix, iy]
    lam = mu = youngs_modulus / 2.5   # ν = 1/4
    eps = np.stack([np.stack([gx[:, 0], 0.5 * (gx[:, 1] + gy[:, 0])], 1),
                    np.stack([0.5 * (gx[:, 1] + gy[:, 0]), gy[:, 1]], 1)], 1)
    trace = eps[:, 0, 0] + eps[:, 1, 1]
    return lam * trace[:, None, None] * np.eye(2)[None] + 2 * mu * eps


def run_elastic(model, level, impact, end) -> dict:
    data = (scene_data("kw_pmb", level, impact) if model == "pmb"
            else scene_data("kw_cc", level, impact, variants=("brittle",)))
    body = data["bodies"][0]
    body["solid"].pop("fracture_energy", None)
    body.pop("damage", None)
    sim, solid = _simulation(data, end)
    X, pairs = solid.reference_positions, solid.fam.pairs
    dy = np.abs(X[:, 1] - KW_MIRROR_Y)
    regions = {"back_face_centre": (X[:, 0] > 0.09) & (dy < 0.01),
               "between_notches": (X[:, 0] > 0.01) & (X[:, 0] < 0.045) & (dy < 0.015),
               "struck_edge": (X[:, 0] < 0.01) & (dy < 0.015)}
    peaks = {f"{k}_{what}": [0.0, 0.0] for k in regions for what in ("point", "bond")}
    while not sim.done():
        sim.advance()
        if sim.step_index % 5:
            continue
        if model == "pmb":
            fields = {"point": _principal(_grid_stress(solid, solid.youngs_modulus))}
        else:
            fields = {"point": _principal(solid.point_stress()),
                      "bond": _principal(solid.forces._cauchy_old)}
        for name, mask in regions.items():
            for what, s1 in fields.items():
                sel = mask if what == "point" else mask[pairs[:, 0]] & mask[pairs[:, 1]]
                peak = float(s1[sel].max())
                if peak > peaks[f"{name}_{what}"][0]:
                    peaks[f"{name}_{what}"] = [peak, sim.t]
    return {"model": model, "level": level, "impact": impact,
            **{k: {"GPa": round(v[0] / 1e9, 3), "us": round(v[1] * 1e6, 1)}
               for k, v in peaks.items() if v[1] > 0 or k.endswith("point")}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    v = sub.add_parser("variant")
    v.add_argument("variant", choices=VARIANTS)
    e = sub.add_parser("elastic")
    e.add_argument("model", choices=("cc", "pmb"))
    for p, end in ((v, 5e-5), (e, 6e-5)):
        p.add_argument("level", choices=("coarse", "medium", "fine"))
        p.add_argument("--impact", type=float, default=32.0, help="edge speed [m/s]")
        p.add_argument("--end", type=float, default=end, help="end time [s]")
    args = ap.parse_args(argv)
    if args.what == "variant":
        out = run_variant(args.variant, args.level, args.impact, args.end)
    else:
        out = run_elastic(args.model, args.level, args.impact, args.end)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
