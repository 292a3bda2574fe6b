"""Dynamic-fracture benchmarks of the PD solid: Kalthoff–Winkler and the branching plate.

    python benchmarks/pd_fracture.py kw_cc coarse          # one run: CASE LEVEL
    python benchmarks/pd_fracture.py kw_pmb fine --impact 32   # the edge at 32 m/s instead
    python benchmarks/pd_fracture.py kw_cc medium --fracture-energy 22170 --support circular
    python benchmarks/pd_fracture.py --table --out OUT_DIR # the Markdown table of finished runs
    python benchmarks/pd_fracture.py --fragments           # their fragment statistics
    python benchmarks/pd_fracture.py --conditioning        # edge/corner families vs the bulk
    python benchmarks/pd_fracture.py --angles RUN_DIR ...  # a KW run's angle on other windows
    python benchmarks/pd_fracture.py --tip-stretch RUN_DIR ... --at 3e-5 4e-5  # its tip's bonds
    python benchmarks/pd_fracture.py --cut-energy         # a cut's energy off the grid's axes

CASE is one of ``kw_cc``, ``kw_pmb`` (examples/fracture/kalthoff_winkler*.toml) or
``branch_cc``, ``branch_pmb`` (examples/fracture/branching_plate*.toml); LEVEL is ``coarse``
(the scene's default), ``medium``, ``fine`` (its variants) or ``finest`` (kw_pmb only).
Each run writes into ``OUT_DIR/CASE_LEVEL/`` (``--out``, default ``runs/fracture``):

  history.csv   every ``--every`` steps: time, the crack length from each tip (farthest point with
                damage ≥ 0.5 beyond the tip, ``cracks.tip_distance``), mirror asymmetry
  result.json   final measures: crack angle per tip (``cracks.crack_angle``, damaged points δ to
                δ + 25 mm from the tip), mirror asymmetry (``cracks.mirror_asymmetry``), damaged
                points between the notches and at the back face's centre, crack speed (the
                slope of the crack length over its growth from 10 % to 90 % of its final
                length) against the Rayleigh speed, branching onset (branching plate),
                fragment summary (``fragments.fragment_summary``),
                wall time and steps
  final.npz     reference positions, the final damage, and the damage and displacement at every
                history row (float32: the path in time, ``--angles``; the bond stretches ahead
                of the tip, ``--tip-stretch``)
  damage.png    the final damage field (docs/figures/ copies are made by hand)

Runs in memory (no checkpoints): the run directory holds only these files.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import platform
import time
import tomllib
from pathlib import Path

import numpy as np

from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation
from blastfsi.core.variants import apply_variants, split_variants
from blastfsi.plugins.pd_solid import cracks
from blastfsi.plugins.pd_solid.fragments import fragment_summary, solid_fragments

ROOT = Path(__file__).resolve().parent.parent
SCENES = {"kw_cc": "kalthoff_winkler.toml", "kw_pmb": "kalthoff_winkler_pmb.toml",
          "branch_cc": "branching_plate.toml", "branch_pmb": "branching_plate_pmb.toml"}
#: Kalthoff–Winkler: notch tips (x, y) and the side (+1 up, −1 down) each crack runs to; the
#: plate's mirror line y = 0.1 m; the region between the notches (x < tip, |y − 0.1| < 25 mm)
KW_TIPS = (((0.05, 0.125), +1), ((0.05, 0.075), -1))
KW_MIRROR_Y = 0.1
#: ... the back face x = 0.1 m; its centre: x > 0.1 m − 2δ, |y − 0.1 m| < 40 mm (away from where
#: the main cracks meet the plate's edges; fracture.md §C.2)
KW_BACK_X, KW_BACK_HALF = 0.1, 0.04
#: the crack angle: a line fitted to the damaged points from ANGLE_FROM (or 2δ, the larger) to
#: ANGLE_TO from the tip [m], the crack's straight part, past the kink where it leaves the notch
#: and before it bends to the plate's edge; the kink itself: from δ to that start, through the tip
ANGLE_FROM, ANGLE_TO = 0.010, 0.050
#: ... seen from the tip at 15° or more to the notch: an inward crack that starts near the notch's
#: line (medium PMB) is not part of the one measured
ANGLE_SECTOR = 15.0
#: branching plate: the pre-crack's tip and mirror line y = 0.02 m
BRANCH_TIP = (0.05, 0.02)
BRANCH_MIRROR_Y = 0.02


def scene_data(case: str, level: str, impact: float | None = None,
               horizon: float | None = None, centred: bool = False,
               fracture_energy: float | None = None, support: str | None = None,
               family_ratio: float | None = None, end: float | None = None,
               cut: str | None = None, variants: tuple[str, ...] = ()) -> dict:
    """The case's scene table at a level; ``impact`` [m/s] replaces Kalthoff–Winkler's edge
    speed, ``horizon`` the horizon ratio m = δ/h; ``centred`` moves the body by −(its mirror
    line's y) so that the mirror line is y = 0;
    ``fracture_energy`` [J/m²] replaces a correspondence solid's damage table by bond breaking
    at the critical stretch calibrated from G0; ``support`` replaces the family's shape;
    ``family_ratio`` sets the solid's ``damaged_family_ratio`` (fracture.md §C.5); ``end`` [s]
    stops the run earlier than the scene's end (a diagnostic of the crack's early path);
    ``cut`` sets the solid's ``fracture_energy_cut`` (the crack s0 is calibrated on, §C.9);
    ``variants``: the scene's named variants applied before the level's (``brittle``: the
    Kalthoff–Winkler scene before session 10)."""
    path = ROOT / "examples" / "fracture" / SCENES[case]
    data, table = split_variants(tomllib.loads(path.read_text()))
    apply_variants(data, table, [*variants] + ([] if level == "coarse" else [level]))
    if impact is not None:
        data["bodies"][0]["solid"]["prescribed_velocity"][0]["velocity"] = [impact, 0.0]
    if horizon is not None:
        data["bodies"][0]["solid"]["horizon_factor"] = horizon
    if centred:
        _shift_y(data["bodies"][0]["solid"], -mirror_line(case))
    if fracture_energy is not None:
        data["bodies"][0].pop("damage", None)
        data["bodies"][0]["solid"]["fracture_energy"] = fracture_energy
    if support is not None:
        data["bodies"][0]["solid"]["support"] = support
    if family_ratio is not None:
        data["bodies"][0]["solid"]["damaged_family_ratio"] = family_ratio
    if cut is not None:
        data["bodies"][0]["solid"]["fracture_energy_cut"] = cut
    if end is not None:  # the field outputs after it go too (the benchmark writes none)
        data["time"]["end"] = end
        data["output"]["fields_at"] = [t for t in data["output"]["fields_at"] if t <= end]
    return data


def mirror_line(case: str) -> float:
    """y [m] of the case's mirror line."""
    return KW_MIRROR_Y if case.startswith("kw") else BRANCH_MIRROR_Y


def _shift_y(solid: dict, dy: float) -> None:
    """Move the geometry, pre-cracks and load boxes of a solid's table by dy in y (rounded to
    1 nm: the shifted scene's numbers are the ones a user would write)."""
    boxes = [solid["geometry"], *solid.get("prescribed_velocity", []),
             *solid.get("tractions", [])]
    for box in boxes:
        for key in ("lower", "upper"):
            if key in box:
                box[key] = [box[key][0], round(box[key][1] + dy, 9)]
    for crack in solid.get("precracks", []):
        for key in ("start", "end"):
            crack[key] = [crack[key][0], round(crack[key][1] + dy, 9)]


def load_scene(case: str, level: str, impact: float | None = None,
               horizon: float | None = None, centred: bool = False,
               fracture_energy: float | None = None, support: str | None = None,
               family_ratio: float | None = None, end: float | None = None,
               cut: str | None = None, variants: tuple[str, ...] = ()) -> Scene:
    """The case's scene at a level (:func:`scene_data`)."""
    return Scene.from_dict(scene_data(case, level, impact, horizon, centred, fracture_energy,
                                      support, family_ratio, end, cut, variants))


def kw_measures(X, damage, delta) -> dict:
    """Crack angle per notch tip (the straight part: a line fitted to the damaged points from
    max(``ANGLE_FROM``, 2δ) to ``ANGLE_TO`` from it), the kink's angle (the chord from the tip
    to the points from δ to that start), and the points with new damage (d ≥ 0.05) between the
    notches (farther than δ from both, left of the tips) and at the back face's centre."""
    out = {}
    start = max(ANGLE_FROM, 2.0 * delta)
    for k, (tip, side) in enumerate(KW_TIPS):
        out[f"angle_{k}"] = cracks.crack_angle(X, damage, tip, side, start, ANGLE_TO,
                                               min_polar=ANGLE_SECTOR)
        out[f"kink_{k}"] = cracks.kink_angle(X, damage, tip, side, delta, start)
    between = ((X[:, 0] < KW_TIPS[0][0][0]) & (np.abs(X[:, 1] - KW_MIRROR_Y) < 0.025 - delta))
    out["damaged_between_notches"] = int(np.count_nonzero(between & (damage >= 0.05)))
    back = (X[:, 0] > KW_BACK_X - 2.0 * delta) & (np.abs(X[:, 1] - KW_MIRROR_Y) < KW_BACK_HALF)
    out["damaged_back_face"] = int(np.count_nonzero(back & (damage >= 0.05)))
    return out


#: --angles: the fit windows [m] (from, to; "2δ" and "δ" are the horizon's) and the thresholds
#: beside the measure's own (d ≥ 0.5): does the angle depend on where and what it fits?
ANGLE_WINDOWS = (("δ", 0.020), ("2δ", 0.030), (0.010, 0.030), (0.020, 0.050), (0.0, 0.200))
ANGLE_THRESHOLDS = (0.5, 0.3)


def path_angle(X, damage, tip, side, h, r_max, threshold=cracks.DAMAGED) -> float:
    """Angle [°] of the crack's path from ``tip``, not a fit to its points: per row of points
    (y in steps of h) the mean x of the damaged ones beyond the tip (polar angle ≥
    ``ANGLE_SECTOR``, within r_max), then the least-squares slope of x over y of those rows.
    A crack a few points wide counts once per row, so its width does not weigh on the
    direction as it does on the point cloud's principal axis."""
    rel, _ = cracks._crack_points(X, damage, tip, side, 0.0, r_max, threshold)
    rel = rel[np.degrees(np.arctan2(side * rel[:, 1], rel[:, 0])) >= ANGLE_SECTOR]
    rows = np.round(side * rel[:, 1] / h).astype(np.int64)
    ys = np.unique(rows)
    if len(ys) < 2:
        return float("nan")
    xs = np.array([rel[rows == r, 0].mean() for r in ys])
    slope = np.polyfit(ys * h, xs, 1)[0]
    return float(np.degrees(np.arctan2(1.0, slope)))


def angle_table(run_dirs) -> str:
    """The upper crack's angle of finished Kalthoff–Winkler runs (their final.npz) on the
    windows ``ANGLE_WINDOWS`` and thresholds ``ANGLE_THRESHOLDS``, the path angle
    (:func:`path_angle`), and the crack's extent: is the measure or the path what changes?"""
    head = ["run", "h [mm]", "d ≥", "damaged points", "farthest [mm]"]
    head += [f"fit {_window_label(a)}–{b * 1e3:g} mm" for a, b in ANGLE_WINDOWS]
    head += ["path [°]"]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    in_time = []
    tip, side = KW_TIPS[0]
    for run_dir in map(Path, run_dirs):
        r = json.loads((run_dir / "result.json").read_text())
        final = np.load(run_dir / "final.npz")
        X, damage, h = final["positions"], final["damage"], r["spacing"]
        delta = r.get("delta", 2.5 * h)
        for thr in ANGLE_THRESHOLDS:
            rel, dist = cracks._crack_points(X, damage, tip, side, 0.0, 0.2, thr)
            far = dist[np.degrees(np.arctan2(side * rel[:, 1], rel[:, 0])) >= ANGLE_SECTOR]
            cells = [f"{r['case']} {r['level']}", f"{h * 1e3:g}", f"{thr:g}", str(len(far)),
                     f"{far.max() * 1e3:.1f}" if len(far) else "–"]
            for a, b in ANGLE_WINDOWS:
                a = {"δ": delta, "2δ": 2 * delta}.get(a, a)
                ang = cracks.crack_angle(X, damage, tip, side, a, b, thr, ANGLE_SECTOR)
                cells.append(f"{ang % 180.0:.1f}")  # a line leaning back past 90°: 90.7, not −89.3
            cells.append(f"{path_angle(X, damage, tip, side, h, 0.2, thr):.1f}")
            rows.append("| " + " | ".join(cells) + " |")
        if "history_damage" in final:
            in_time.append(f"- {r['case']} {r['level']}, the path in time: "
                           + _path_in_time(X, final, h))
    return "\n".join(rows + [""] * bool(in_time) + in_time)


def _path_in_time(X, final, h, every=5e-6) -> str:
    """The upper crack's length and path angle (d ≥ 0.5) every ``every`` [s] of a run."""
    tip, side = KW_TIPS[0]
    out, last = [], -np.inf
    for t, d in zip(final["history_times"], final["history_damage"]):
        if t - last >= every - 1e-12:
            last = t
            length = cracks.tip_distance(X, d, tip, side, 0.2)
            if length > 0:
                out.append(f"{t * 1e6:.0f} µs {length * 1e3:.1f} mm "
                           f"{path_angle(X, d, tip, side, h, 0.2):.1f}°")
    return "; ".join(out)


#: --tip-stretch: sectors of the polar angle about the crack's tip [°, from +x, towards the
#: crack's side] and the ring of bond midpoints read [in δ]: where, around the tip, the bonds
#: that have not broken are nearest their critical stretch
STRETCH_SECTORS = (0.0, 30.0, 60.0, 75.0, 90.0, 105.0, 120.0, 180.0)
STRETCH_RING = (0.5, 2.0)


def sector_stretch(X, u, pairs, s0, tip, side, delta) -> list[float]:
    """Per sector of ``STRETCH_SECTORS`` about ``tip``, the largest bond stretch over s0 of the
    unbroken bonds (s < s0: a broken bond of the G0 law stays open) whose midpoint lies
    ``STRETCH_RING``·δ from the tip on ``side``; NaN where no bond is."""
    xi = X[pairs[:, 1]] - X[pairs[:, 0]]
    cur = xi + u[pairs[:, 1]] - u[pairs[:, 0]]
    stretch = (np.hypot(cur[:, 0], cur[:, 1]) - np.hypot(xi[:, 0], xi[:, 1])) / np.hypot(
        xi[:, 0], xi[:, 1])
    mid = 0.5 * (X[pairs[:, 0]] + X[pairs[:, 1]]) - tip
    r = np.hypot(mid[:, 0], mid[:, 1])
    polar = np.degrees(np.arctan2(side * mid[:, 1], mid[:, 0]))
    near = (r >= STRETCH_RING[0] * delta) & (r <= STRETCH_RING[1] * delta) & (stretch < s0)
    out = []
    for a, b in zip(STRETCH_SECTORS[:-1], STRETCH_SECTORS[1:]):
        pick = near & (polar >= a) & (polar < b)
        out.append(float(stretch[pick].max() / s0) if pick.any() else float("nan"))
    return out


def tip_stretch_table(run_dirs, times) -> str:
    """For Kalthoff–Winkler runs with the G0 law (their final.npz with the displacement
    history): at each of ``times`` [s] (the nearest history row), the upper crack's length and
    tip (the farthest damaged point; the notch tip before it grows) and
    :func:`sector_stretch` about it: which way the tip's unbroken bonds are driven, and how
    near breaking, at one level against another."""
    from blastfsi.plugins.pd_solid.families import bonds_crossing, build_families

    head = ["run", "h [mm]", "t [µs]", "length [mm]", "tip (x, y) [mm]"]
    head += [f"{a:g}–{b:g}°" for a, b in zip(STRETCH_SECTORS[:-1], STRETCH_SECTORS[1:])]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    notch, side = KW_TIPS[0]
    for run_dir in map(Path, run_dirs):
        r = json.loads((run_dir / "result.json").read_text())
        final = np.load(run_dir / "final.npz")
        X, h, delta, s0 = final["positions"], r["spacing"], r["delta"], r["critical_stretch"]
        support = "circular" if " circular" in r["case"] else "rectangular"
        pairs = build_families(X, delta, support).pairs
        cut = np.zeros(len(pairs), dtype=bool)
        for (x, y), _ in KW_TIPS:  # the notches' pre-cut bonds: broken, however little open
            cut |= bonds_crossing(X, pairs, (0.0, y), (x, y))
        pairs = pairs[~cut]
        hist_t = final["history_times"]
        for t in times:
            k = int(np.argmin(np.abs(hist_t - t)))
            d = final["history_damage"][k]
            rel, dist = cracks._crack_points(X, d, notch, side, 0.0, 0.2, cracks.DAMAGED)
            tip = np.asarray(notch) + (rel[np.argmax(dist)] if len(dist) else 0.0)
            u = final["history_displacement"][k].astype(float)
            cells = [f"{r['case']} {r['level']}", f"{h * 1e3:g}", f"{hist_t[k] * 1e6:.1f}",
                     f"{dist.max() * 1e3 if len(dist) else 0.0:.1f}",
                     f"({tip[0] * 1e3:.1f}, {tip[1] * 1e3:.1f})"]
            cells += [f"{v:.2f}" for v in sector_stretch(X, u, pairs, s0, tip, side, delta)]
            rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)


#: --cut-energy: the crack directions' normals [° from +x] and the families' horizon ratios
CUT_NORMALS = (0.0, 10.0, 20.0, 30.0, 45.0)
CUT_HORIZONS = (2.5, 3.0, 4.0)


def _unit_family(support: str, m: float):
    """The bulk family of a unit grid at horizon ratio m: its bonds ξ and kernel weights ω_j."""
    from blastfsi.plugins.geometry.cloud import rectangle
    from blastfsi.plugins.pd_solid.families import build_families
    from blastfsi.plugins.pd_solid.kernels import cubic_spline

    side = 2 * math.ceil(m) + 3
    X = rectangle((0.0, 0.0), (side, side), 1.0).positions
    i = int(np.argmin(np.hypot(X[:, 0] - side / 2, X[:, 1] - side / 2)))
    fam = build_families(X, m, support)
    xi = X[fam.neighbors[fam.offsets[i]:fam.offsets[i + 1]]] - X[i]
    if support == "rectangular":
        w = np.array([cubic_spline(a / m) * cubic_spline(b / m) for a, b in xi])
    else:
        w = np.array([cubic_spline(math.hypot(a, b) / m) for a, b in xi])
    return xi, w


def cut_energy(support: str, m: float, normal_deg: float) -> float:
    """The energy a straight cut with normal at ``normal_deg`` releases at a uniform stretch,
    over the cut along the grid's y axis (normal +x, the cut s0 is calibrated on, §C.4):
    Σ_{ξ·n>0} (ξ·n) ω_j over the bulk family of a unit grid (the bonds from a unit length of the
    cut's one side, each holding the share ω V_j; V_j uniform)."""
    xi, w = _unit_family(support, m)

    def moment(deg):
        proj = xi @ np.array([math.cos(math.radians(deg)), math.sin(math.radians(deg))])
        return float(np.sum(np.where(proj > 0, proj * w, 0.0)))

    return moment(normal_deg) / moment(0.0)


def cut_energy_table() -> str:
    """:func:`cut_energy` per family shape and horizon ratio: how much more a crack costs off
    the grid's axes (a crack at 70° to the notch has its normal at 20°), and the mean over all
    directions (``fracture_energy_cut = "mean"`` calibrates s0 on it, §C.9)."""
    from blastfsi.plugins.geometry.config import lattice_neighbours
    from blastfsi.plugins.pd_solid.forces.stretch import cut_moment

    head = (["support", "m", "bonds"] + [f"normal {a:g}°" for a in CUT_NORMALS]
            + ["mean over directions"])
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for m in CUT_HORIZONS:
        for support in ("rectangular", "circular"):
            bonds = lattice_neighbours(m, support == "circular") - 1
            xi, w = _unit_family(support, m)
            mean = cut_moment(xi, w, "mean") / cut_moment(xi, w, "axis")
            rows.append(f"| {support} | {m:g} | {bonds} | "
                        + " | ".join(f"{cut_energy(support, m, a):.3f}" for a in CUT_NORMALS)
                        + f" | {mean:.4f} |")
    return "\n".join(rows)


def _window_label(a) -> str:
    return a if isinstance(a, str) else f"{a * 1e3:g}"


def _branch_onset(X, delta, damage):
    """x [m] of the first damaged point (d ≥ 0.5) more than 2δ off the pre-crack's line ahead of
    the tip: where the crack has split (NaN: no branch)."""
    off = ((damage >= cracks.DAMAGED - cracks.ROUNDING) & (X[:, 0] > BRANCH_TIP[0])
           & (np.abs(X[:, 1] - BRANCH_MIRROR_Y) > 2 * delta))
    return float(X[off, 0].min()) if off.any() else float("nan")


def _lengths(case, X, damage):
    if case.startswith("kw"):
        return [cracks.tip_distance(X, damage, tip, side, 0.2) for tip, side in KW_TIPS]
    ahead = (damage >= cracks.DAMAGED - cracks.ROUNDING) & (X[:, 0] > BRANCH_TIP[0])
    return [float(X[ahead, 0].max() - BRANCH_TIP[0]) if ahead.any() else 0.0]


def crack_speed(times, lengths) -> float:
    """Slope [m/s] of the crack length over its growth from 10 % to 90 % of its final length."""
    t, a = np.asarray(times), np.asarray(lengths)
    if a.max() <= 0:
        return float("nan")
    grow = (a >= 0.1 * a.max()) & (a <= 0.9 * a.max())
    if np.count_nonzero(grow) < 2:
        return float("nan")
    return float(np.polyfit(t[grow], a[grow], 1)[0])


def run(case: str, level: str, out: Path, every: int, impact: float | None = None,
        horizon: float | None = None, centred: bool = False,
        fracture_energy: float | None = None, support: str | None = None,
        family_ratio: float | None = None, end: float | None = None,
        rise: float | None = None, cut: str | None = None,
        variants: tuple[str, ...] = ()) -> dict:
    """One run (the module docstring); ``rise`` [s]: the held edge's speed grows linearly
    from 0 to the scene's over that time instead of starting at it (the contact's rise time
    of a projectile impact: a sensitivity run)."""
    scene = load_scene(case, level, impact, horizon, centred, fracture_energy, support,
                       family_ratio, end, cut, variants)
    sim = Simulation(scene, write=False)
    solid = next(iter(sim.solids.values()))
    # measured in the scene's own frame (the tips and regions are in it)
    X = solid.reference_positions + [0.0, mirror_line(case) if centred else 0.0]
    mirror = cracks.mirror_map(X, 1, mirror_line(case))
    rows, fields, moves = [], [], []
    held = solid.block.fixed[:, 0].copy()
    edge_speed = solid.block.q[1][held, 0].copy()
    start = time.perf_counter()
    while not sim.done():
        if rise is not None:
            # a held point's velocity stays what it is at the step's start (its increment is
            # held at 0): the edge moves at the ramp's speed at t_n over each step
            solid.block.q[1][held, 0] = edge_speed * min(1.0, sim.t / rise)
        sim.advance()
        if sim.step_index % every == 0 or sim.done():
            d = solid.damage()
            rows.append([sim.t, *_lengths(case, X, d), cracks.mirror_asymmetry(d, mirror)])
            fields.append(d.astype(np.float32))
            moves.append(solid.block.q[0].astype(np.float32))
    wall = time.perf_counter() - start
    damage = solid.damage()
    mat = solid.material
    nu = 0.25 if solid.config.model == "bond_based" else float(mat.poisson_ratio)
    c_s = math.sqrt(mat.youngs_modulus / (2 * (1 + nu)) / mat.density)
    c_r = cracks.rayleigh_speed(c_s, nu)
    times = [r[0] for r in rows]
    n_tips = len(rows[0]) - 2
    speeds = [crack_speed(times, [r[1 + k] for r in rows]) for k in range(n_tips)]
    label = case + "".join(f" {v}" for v in variants) + (
        "" if impact is None else f"@{impact:g}m/s") + (
        "" if horizon is None else f" m={horizon:g}") + (" centred" if centred else "") + (
        "" if fracture_energy is None else f" G0={fracture_energy:g}") + (
        "" if cut is None else f" cut={cut}") + (
        "" if support is None else f" {support}") + (
        "" if family_ratio is None else f" ratio={family_ratio:g}") + (
        "" if end is None else f" to {end * 1e6:g} µs") + (
        "" if rise is None else f" rise={rise * 1e6:g}µs")
    result = {"case": label, "level": level,
              "spacing": solid.spacing, "delta": solid.delta, "points": solid.n,
              "steps": sim.step_index, "wall_s": wall, "threads": 1,
              "machine": platform.processor() or platform.machine(),
              "asymmetry": cracks.mirror_asymmetry(damage, mirror),
              "rayleigh_speed": c_r, "crack_speeds": speeds,
              "critical_stretch": getattr(solid.forces, "critical_stretch", None),
              **fragment_summary(solid_fragments(solid))}
    if case.startswith("kw"):
        result.update(kw_measures(X, damage, solid.delta))
    else:
        result["branch_onset_x"] = _branch_onset(X, solid.delta, damage)
        onset = result["branch_onset_x"] - BRANCH_TIP[0]
        hit = [r[0] for r in rows if r[1] >= onset] if math.isfinite(onset) else []
        result["branch_onset_time"] = hit[0] if hit else float("nan")
    name = case + "".join(f"_{v}" for v in variants) + (
        "" if impact is None else f"_v{impact:g}") + (
        "" if horizon is None else f"_m{horizon:g}") + ("_centred" if centred else "") + (
        "" if fracture_energy is None else f"_g{fracture_energy:g}") + (
        "" if cut is None else f"_cut{cut}") + (
        "" if support is None else f"_{support}") + (
        "" if family_ratio is None else f"_r{family_ratio:g}") + (
        "" if end is None else f"_to{end * 1e6:g}us") + (
        "" if rise is None else f"_rise{rise * 1e6:g}us")
    target = out / f"{name}_{level}"
    target.mkdir(parents=True, exist_ok=True)
    with open(target / "history.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", *[f"length_{k}" for k in range(n_tips)], "asymmetry"])
        w.writerows(rows)
    (target / "result.json").write_text(json.dumps(result, indent=1))
    np.savez_compressed(target / "final.npz", positions=X, damage=damage,
                        history_times=times, history_damage=np.array(fields),
                        history_displacement=np.array(moves))
    _figure(X, damage, solid.spacing, target / "damage.png",
            f"{case} {level} (h = {solid.spacing * 1e3:g} mm)")
    return result


def _figure(X, damage, h, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    span = np.ptp(X, axis=0) + h
    fig, ax = plt.subplots(figsize=(2 + 4 * span[0] / span.max(), 1 + 4 * span[1] / span.max()))
    size = (72 * 4 * h / span.max()) ** 2
    sc = ax.scatter(X[:, 0] * 1e3, X[:, 1] * 1e3, c=damage, s=size, marker="s", cmap="magma_r",
                    vmin=0, vmax=1, linewidths=0)
    ax.set_aspect("equal")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_title(title, fontsize=9)
    fig.colorbar(sc, ax=ax, label="damage", shrink=0.8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(out: Path) -> str:
    rows = ["| case | level | h [mm] | points | angles [°] | Δangle [°] | kink [°] | asymmetry | "
            "damaged between notches | back-face centre | branch onset x [mm], t [µs] | "
            "crack speed / c_R | fragments (≥ 2 points) | debris points | largest fragment | "
            "mean fragment speed [m/s] | steps | wall [s] |", "|" + "---|" * 18]
    for path in sorted(out.glob("*/result.json")):
        r = json.loads(path.read_text())
        final = np.load(path.parent / "final.npz")
        mirror_y = KW_MIRROR_Y if r["case"].startswith("kw") else BRANCH_MIRROR_Y
        X, damage = final["positions"], final["damage"]
        # the measures again from the final field: one definition for runs of every date
        r["asymmetry"] = cracks.mirror_asymmetry(damage, cracks.mirror_map(X, 1, mirror_y))
        if r["case"].startswith("kw"):
            r.update(kw_measures(X, damage, r.get("delta", 2.5 * r["spacing"])))
        speeds = [s / r["rayleigh_speed"] for s in r["crack_speeds"]]
        if r["case"].startswith("kw"):
            ang = f"{r['angle_0']:.1f}, {r['angle_1']:.1f}"
            dang = f"{abs(r['angle_0'] - r['angle_1']):.2f}"
            kink = f"{r['kink_0']:.1f}, {r['kink_1']:.1f}"
            between, onset = str(r["damaged_between_notches"]), "–"
            back = str(r["damaged_back_face"])
        else:
            ang, dang, kink, between, back = "–", "–", "–", "–", "–"
            onset = f"{r['branch_onset_x'] * 1e3:.1f}, {r['branch_onset_time'] * 1e6:.1f}"
        rows.append(f"| {r['case']} | {r['level']} | {r['spacing'] * 1e3:g} | {r['points']} | "
                    f"{ang} | {dang} | {kink} | {r['asymmetry']:.4f} | {between} | {back} | "
                    f"{onset} | "
                    f"{', '.join(f'{s:.2f}' for s in speeds)} | {r['fragments']:.0f} | "
                    f"{r['debris_points']:.0f} | {r['largest_mass_fraction']:.3f} | "
                    f"{r['mean_speed']:.2f} | {r['steps']} | {r['wall_s']:.0f} |")
    return "\n".join(rows)


def fragment_table(out: Path) -> str:
    """The fragment statistics of finished runs (``fragments.fragment_summary`` at the end)."""
    rows = ["| case | level | fragments (≥ 2 points) | debris points | largest | median | "
            "mean points per fragment | mean speed [m/s] | max speed [m/s] |", "|" + "---|" * 9]
    for path in sorted(out.glob("*/result.json")):
        r = json.loads(path.read_text())
        rows.append(f"| {r['case']} | {r['level']} | {r['fragments']:.0f} | "
                    f"{r['debris_points']:.0f} | {r['largest_mass_fraction']:.4f} | "
                    f"{r['median_mass_fraction']:.4f} | {r['mean_points']:.0f} | "
                    f"{r['mean_speed']:.2f} | {r['max_speed']:.2f} |")
    return "\n".join(rows)


def conditioning_table(side: int = 16) -> str:
    """The smallest moment eigenvalue of an edge and a corner family of a plate, relative to the
    bulk family's (the quadratic basis of ``rk_order = 2`` and the linear one), per support at
    the default m = 2.5: the families a body (and a straight crack's face) gives its points,
    against which the solid's ``damaged_family_ratio`` is set (fracture.md §C.5); and the same
    families with the bonds along the edge broken too (a crack face whose point has lost its
    neighbours on the face, fracture.md §C.6)."""
    from blastfsi.plugins.pd_solid import kernels as K
    from blastfsi.plugins.pd_solid.families import build_families

    g = np.arange(side, dtype=float)  # spacing 1 (the ratios do not depend on it)
    X = np.array([(a, b) for a in g for b in g])
    where = {"edge": (0.0, side // 2), "corner": (0.0, 0.0)}
    rows = ["| support | family | quadratic λ_min / bulk | linear λ_min / bulk |",
            "|---|---|---|---|"]
    for support in ("rectangular", "circular"):
        fam = build_families(X, 2.5, support)
        on_edge = X[fam.owners(), 0] == 0.0
        along = np.zeros(fam.n_pairs)  # the bonds between two points of the edge x = 0
        along[fam.pair_of[on_edge & (X[fam.neighbors, 0] == 0.0)]] = 1.0
        for damage, cut in ((np.zeros(fam.n_pairs), ""), (along, ", bonds along it broken")):
            om0, om = np.empty(fam.n_directed), np.empty(fam.n_directed)
            K.kernel_weights_into(X, fam.offsets, fam.neighbors, fam.pair_of, damage, 2.5,
                                  support == "rectangular", om0, om)
            low = np.empty((len(X), 2))
            K.moment_eigen_min_into(X, np.ones(len(X)), fam.offsets, fam.neighbors, om, 2.5, 2,
                                    low)
            bulk = low[np.argmin(np.linalg.norm(X - side // 2, axis=1))]
            for name, at in where.items():
                r = low[np.argmin(np.linalg.norm(X - at, axis=1))] / bulk
                rows.append(f"| {support} | {name}{cut} | {r[0]:.4f} | {r[1]:.4f} |")
    return "\n".join(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", nargs="?", choices=sorted(SCENES))
    ap.add_argument("level", nargs="?", default="coarse",
                    choices=["coarse", "medium", "fine", "finest"])
    ap.add_argument("--out", type=Path, default=Path("runs/fracture"))
    ap.add_argument("--every", type=int, default=10, help="history row every N steps")
    ap.add_argument("--impact", type=float, help="Kalthoff–Winkler: edge speed [m/s] instead "
                    "of the scene's 16 m/s (a sensitivity run)")
    ap.add_argument("--horizon", type=float, help="horizon ratio m = δ/h instead of the "
                    "scene's (a sensitivity run)")
    ap.add_argument("--centred", action="store_true", help="the plate moved to its mirror line "
                    "at y = 0 (a symmetry run: the same grid about the body's centre)")
    ap.add_argument("--fracture-energy", type=float, help="correspondence: bonds break at the "
                    "critical stretch calibrated from this G0 [J/m^2] instead of the scene's "
                    "damage table")
    ap.add_argument("--variant", action="append", default=[], help="a named variant of the "
                    "scene, applied before the level's (kw_cc: brittle, the scene before "
                    "session 10)")
    ap.add_argument("--cut", choices=["axis", "mean"], help="the solid's fracture_energy_cut: "
                    "s0 from G0 on the crack along the grid's axis (default) or on the mean "
                    "over crack directions (§C.9)")
    ap.add_argument("--support", choices=["rectangular", "circular"],
                    help="the family's shape instead of the scene's (a sensitivity run)")
    ap.add_argument("--family-ratio", type=float, help="correspondence: the solid's "
                    "damaged_family_ratio (the conditioning test of damaged families, default "
                    "0.01; 0 turns it off: docs/verification/fracture.md §C.5–C.8)")
    ap.add_argument("--rise", type=float, help="Kalthoff–Winkler: the edge's speed ramps up "
                    "linearly over this time [s] (a projectile's contact rise) instead of a step")
    ap.add_argument("--end", type=float, help="stop at this time [s] instead of the scene's "
                    "end (a diagnostic of the crack's early path; its measures are partial)")
    ap.add_argument("--angles", nargs="+", type=Path, metavar="RUN_DIR",
                    help="Kalthoff–Winkler runs: the angle on other fit windows and thresholds, "
                    "and along the path")
    ap.add_argument("--tip-stretch", nargs="+", type=Path, metavar="RUN_DIR",
                    help="Kalthoff–Winkler runs with the G0 law: the unbroken bonds' largest "
                    "stretch / s0 per sector about the crack's tip, at --at")
    ap.add_argument("--at", nargs="+", type=float, default=[3.0e-5, 4.0e-5, 5.0e-5],
                    help="--tip-stretch: the times [s]")
    ap.add_argument("--cut-energy", action="store_true", help="print the energy of a straight "
                    "cut off the grid's axes over the cut along them, per family")
    ap.add_argument("--table", action="store_true", help="print the table of finished runs")
    ap.add_argument("--fragments", action="store_true",
                    help="print the fragment statistics of finished runs")
    ap.add_argument("--conditioning", action="store_true",
                    help="print the edge and corner families' conditioning against the bulk's")
    args = ap.parse_args(argv)
    if args.conditioning:
        print(conditioning_table())
        return
    if args.angles:
        print(angle_table(args.angles))
        return
    if args.cut_energy:
        print(cut_energy_table())
        return
    if args.tip_stretch:
        print(tip_stretch_table(args.tip_stretch, args.at))
        return
    if args.table or args.fragments:
        print(table(args.out) if args.table else fragment_table(args.out))
        return
    if args.case is None:
        ap.error("give CASE LEVEL, or --table")
    print(json.dumps(run(args.case, args.level, args.out, args.every, args.impact,
                         args.horizon, args.centred, args.fracture_energy, args.support,
                         args.family_ratio, args.end, args.rise, args.cut,
                         tuple(args.variant)),
                     indent=1))


if __name__ == "__main__":
    main()
