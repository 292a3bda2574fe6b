"""The budget's quadrature totals in one loop: the bits of numpy's sums (the twin), and the
accepted state's totals kept by the fluid equal a fresh evaluation."""

from pathlib import Path

import numpy as np
import pytest

from blastfsi.plugins.iga_fluid import kernels as K
from blastfsi.plugins.iga_fluid.totals import (
    TOTALS,
    quadrature_totals,
    quadrature_totals_into,
)


@pytest.mark.parametrize("n", [1, 7, 8, 129, 3600, 32_400])   # 3600: the demo's 20² × 9 points
def test_quadrature_totals_equal_the_numpy_twin_bitwise(n):
    rng = np.random.default_rng(n)
    yq = np.column_stack([rng.uniform(1e4, 1e6, n), rng.normal(0, 300, n),
                          rng.normal(0, 300, n), rng.uniform(250, 3000, n)])
    thermo = rng.uniform(0.1, 1e6, (n, K.N_THERMO))
    w = rng.uniform(0.0, 1e-4, n)
    out = np.empty(len(TOTALS))
    quadrature_totals_into(w, yq, thermo, np.empty((len(TOTALS), n)), out)
    assert out.tobytes() == quadrature_totals(w, yq, thermo).tobytes()


def test_kept_totals_equal_a_fresh_evaluation(tmp_path):
    """After accepted steps integrals() serves the totals accept_step kept; they are the bits
    of an evaluation from the state, and a changed state is evaluated anew."""
    from blastfsi.core.scene import Scene
    from blastfsi.core.simulation import Simulation

    demo = Path(__file__).resolve().parents[3] / "examples" / "chamber_detonation.toml"
    scene = Scene.from_toml(demo, ["output.fields_at=[]", "time.max_steps=3",
                                   "background.elements=[8, 8]"])    # small: a few seconds
    sim = Simulation(scene, run_dir=str(tmp_path))
    sim.run()
    fluid = sim.system.background
    kept = fluid.integrals()
    y = fluid.block.q[0]
    assert np.array_equal(fluid._totals_of, y)         # served from what accept_step kept
    fresh = dict(zip(TOTALS, np.append(fluid._quadrature_totals(y), np.nan)))
    assert [kept[k] for k in TOTALS[:4]] == [fresh[k] for k in TOTALS[:4]]
    y[5, 0] *= 1.01                                    # a changed state: not the kept bits
    changed = fluid.integrals()
    assert changed["energy"] != kept["energy"]
    assert changed["energy"] == float(fluid._quadrature_totals(y)[3])
