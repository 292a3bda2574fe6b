"""The scene's memory estimate against the memory a built part really takes.

Run: ``python benchmarks/memory_estimate.py [--write]``. Each case runs in a fresh process: it
builds and steps a tiny copy first (numba kernels loaded), resets the peak RSS
(``/proc/self/clear_refs``), then builds the case and takes one step; the peak-RSS growth is the
measured size. The estimate is what ``estimate_bytes()`` of the part's config says before
anything is built (what ``blastfsi check`` refuses on). ``--write`` writes the table to
docs/benchmarks/memory_estimate.md.
"""

from __future__ import annotations

import json
import platform
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "benchmarks" / "memory_estimate.md"

MATERIAL = {"type": "j2", "density": 2700.0, "youngs_modulus": 70e9, "poisson_ratio": 0.3,
            "yield_stress": 1.5e8}
BAR = {"shape": "rectangle", "lower": [0.0, 0.0], "upper": [0.06, 0.03]}  # 60 x 30 mm

#: (part, size: elements per side or spacing [m], extra config keys)
CASES = [
    ("fluid", 80, {"degree": 1}), ("fluid", 80, {}), ("fluid", 80, {"degree": 3}),
    ("fluid", 160, {}),
    ("pd", 1e-3, {}), ("pd", 5e-4, {}), ("pd", 2.5e-4, {}), ("pd", 5e-4, {"horizon_factor": 5.0}),
    ("pd", 5e-4, {"support": "circular"}),
    ("rkpm", 1e-3, {}), ("rkpm", 5e-4, {}), ("rkpm", 2.5e-4, {}),
    ("rkpm", 5e-4, {"basis": "quadratic"}),
]

CHILD = """
import json, sys
from blastfsi.core.consistency import estimated_parts
from blastfsi.core.memory import peak_rss_mib, reset_peak_rss
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation

scene, small = (json.loads(a) for a in sys.argv[1:3])
Simulation(Scene.from_dict(small), write=False).run()
s = Scene.from_dict(scene)
reset_peak_rss()
base = peak_rss_mib()
Simulation(s, write=False).run()
print(json.dumps({"measured": (peak_rss_mib() - base) * 2**20,
                  "estimate": sum(b for _, b in estimated_parts(s))}))
"""


def scenes(part: str, size, extra: dict) -> tuple[dict, dict]:
    """(the case, a tiny copy that loads the same kernels), one step each, in memory."""
    time = {"end": 1e-6, "dt": 1e-9, "max_steps": 1}
    if part == "fluid":
        def make(n):
            return {"name": "f", "time": time, "output": {"fields": False},
                    "background": {"type": "iga_fluid", "upper": [0.2, 0.2],
                                   "elements": [n, n], **extra}}
        return make(size), make(4)

    def make(h):
        solid = {"type": part, "geometry": {**BAR, "spacing": h}, **extra}
        return {"name": "b", "time": time, "output": {"fields": False},
                "bodies": [{"name": "bar", "solid": solid, "material": MATERIAL}]}
    return make(size), make(6e-3)


def measure(part: str, size, extra: dict) -> dict:
    case, small = scenes(part, size, extra)
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps(case), json.dumps(small)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    rows = ["| part | size | options | measured [MiB] | estimate [MiB] | estimate / measured |",
            "|---|---|---|---|---|---|"]
    for part, size, extra in CASES:
        r = measure(part, size, extra)
        label = f"{size} × {size} elements" if part == "fluid" else f"h = {size * 1e3:g} mm"
        options = ", ".join(f"{k} = {v}" for k, v in extra.items()) or "defaults"
        rows.append(f"| {part} | {label} | {options} | {r['measured'] / 2**20:.1f} | "
                    f"{r['estimate'] / 2**20:.1f} | {r['estimate'] / r['measured']:.2f} |")
        print(rows[-1], flush=True)
    if "--write" in sys.argv:
        OUT.write_text(
            "# Memory estimate of a scene before it is built\n\n"
            "`blastfsi check` and `blastfsi run` refuse a scene whose parts' estimated memory "
            "exceeds `limits.memory_fraction` (default 0.5) of the memory available. Each "
            "part's config estimates its size from its grid or point cloud alone "
            "(`estimate_bytes()`); below, that estimate against the peak-RSS growth of "
            "building the part and taking one step, in a process whose kernels are already "
            "loaded. Fluid: a 0.2 m square; solids: a 60 × 30 mm bar of J2 aluminium.\n\n"
            + "\n".join(rows) + "\n\n"
            f"Command: `python benchmarks/memory_estimate.py --write` on {platform.node()} "
            f"({platform.machine()}, Python {platform.python_version()}), with other jobs "
            "running (peak RSS is per process, so the load changes the times, not the "
            "sizes).\n")


if __name__ == "__main__":
    main()
