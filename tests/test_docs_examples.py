"""The Python-API examples in docs/examples/ run, and what they print is physically sensible."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "docs" / "examples"


def load(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_compare_couplings():
    results = load("compare_couplings").main()
    assert set(results) == {"strong", "penalty", "damaged_penalty"}
    for speed, impulse in results.values():
        # The plate, launched at 5 m/s, only loses momentum to the still air it pushes.
        assert 4.5 < speed <= 5.0
        assert impulse < 0.0
    # No damage grows at 5 m/s, so the damaged penalty equals the penalty to round-off.
    np.testing.assert_allclose(results["damaged_penalty"], results["penalty"], rtol=1e-12)


def test_fluid_blast(tmp_path):
    series = load("fluid_blast").main(tmp_path / "run")
    # The blast front (from r = 0.15 m at ~400 m/s) reaches the wall 0.35 m away by ~0.9 ms:
    # the wall pressure rises well above ambient; the closed box keeps its mass.
    assert series["p_wall"].max() > 1.2 * 101325.0
    # Updates in primitive variables (p, u, T) conserve mass only to the time-discretisation
    # error (the residual rows sum to ∫ρ̇ exactly; ρ(Y) is nonlinear): measured 1.5e-4 over the
    # 21 CFL-0.5 steps of this coarse grid, bound 1e-3.
    assert abs(series["fluid_mass"][-1] / series["fluid_mass"][0] - 1) < 1e-3
    # The field series reads back (ParaView's reader follows the same XDMF → HDF5 reference).
    import meshio

    with meshio.xdmf.TimeSeriesReader(str(tmp_path / "run" / "fields" / "background.xdmf")) as r:
        points, _ = r.read_points_cells()
        assert r.num_steps == 3  # t = 0, fields_at = 6e-4 and the end time
        t, point_data, _ = r.read_data(r.num_steps - 1)
    assert t == pytest.approx(1.2e-3) and len(point_data["p"]) == len(points)
    assert min(point_data["p"]) > 0
