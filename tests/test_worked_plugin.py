"""The worked plugin of docs/plugins.md, installed as a user would and run in scenes.

``examples/plugins/blastfsi_rigid`` is copied to a temporary directory, installed with pip into a
private target directory, found through its entry point, checked with blastfsi's solid
conformance suite and run: a rigid plate at rest in still air, a rigid plate launched through a
closed box of air under the penalty coupling, and free rigid bodies (spin, gravity) against
closed forms. Its stiffened gas runs the IGA fluid.
"""

import re
import shutil
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest

from blastfsi.core import testing
from blastfsi.core.registry import get_registry
from blastfsi.core.scene import Scene
from blastfsi.core.simulation import Simulation

PACKAGE = Path(__file__).resolve().parents[1] / "examples" / "plugins" / "blastfsi_rigid"
# steel and the small air box of tools/scenes.py (plate_scene)
STEEL = {"type": "elastic", "density": 7850.0, "youngs_modulus": 200e9, "poisson_ratio": 0.3}
SLIP = {"left": "slip", "right": "slip", "bottom": "slip", "top": "slip"}
PLATE = {"shape": "rectangle", "lower": [0.015, 0.015], "upper": [0.025, 0.025],
         "spacing": 1e-3}


INSTALLED = {}


@pytest.fixture(scope="module")
def reg(tmp_path_factory):
    src = tmp_path_factory.mktemp("src") / "blastfsi_rigid"
    shutil.copytree(PACKAGE, src, ignore=shutil.ignore_patterns(
        "__pycache__", "build", "*.egg-info", ".pytest_cache", ".hypothesis"))
    site = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--target", str(site), str(src)], check=True)
    sys.path.insert(0, str(site))
    INSTALLED.update(site=site, src=src)
    yield get_registry(reload=True)
    sys.path.remove(str(site))
    for name in [m for m in sys.modules if m.split(".")[0] == "blastfsi_rigid"]:
        sys.modules.pop(name)
    get_registry(reload=True)


def test_the_plugins_own_tests_pass_against_the_installed_package(reg):
    """The package's tests (SolidConformance subclasses, closed forms, the gas's A0), run the
    way its author runs them, but importing the pip-installed copy."""
    import os

    env = dict(os.environ, PYTHONPATH=str(INSTALLED["site"]))
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          str(INSTALLED["src"] / "tests")], cwd=INSTALLED["src"], env=env,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert " passed" in out.stdout and "failed" not in out.stdout
    # the conformance test (blastfsi.core.testing.parametrize_with_checks) ran every check of
    # both kinds' suites
    expected = len(testing.check_names("solid")) + len(testing.check_names("gas"))
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "--collect-only", str(INSTALLED["src"] / "tests" /
                                                "test_blastfsi_conformance.py")],
                         cwd=INSTALLED["src"], env=env, capture_output=True, text=True)
    assert f"{expected} tests collected" in out.stdout, out.stdout[-2000:]


def test_the_plugin_uses_only_installed_blastfsi_modules():
    """Every ``blastfsi`` import of the worked plugin (package and tests) is a module that ships
    in the installed distribution; nothing comes from blastfsi's own test tree."""
    import importlib.util

    imports = re.compile(r"^\s*(?:from|import)\s+([\w.]+)", re.M)
    names = {m for path in PACKAGE.rglob("*.py") for m in imports.findall(path.read_text())}
    assert "blastfsi.core.testing" in names
    assert not any(n == "tests" or n.startswith("tests.") for n in names)
    for name in (n for n in names if n.split(".")[0] == "blastfsi"):
        spec = importlib.util.find_spec(name)
        assert spec is not None and "tests" not in Path(spec.origin).parts, name


def pair_distances(x):
    diff = x[:, None, :] - x[None, :, :]
    return np.sqrt((diff ** 2).sum(axis=-1))


def max_stretch(x, ref):
    d, d0 = pair_distances(x), pair_distances(ref)
    off = d0 > 0
    return float((np.abs(d - d0)[off] / d0[off]).max())


def test_entry_point_registers_both_components(reg):
    assert "rigid" in reg.names("solid") and "stiffened" in reg.names("gas")
    owner = reg.owner("solid", "rigid")
    assert (owner.distribution, owner.version) == ("blastfsi-rigid", "0.1.0")  # its pyproject


def _coupled(reg, velocity, dt, end, coupling="penalty"):
    return Scene.from_dict({
        "name": "rigid_plate",
        "background": {"type": "iga_fluid", "lower": [0.0, 0.0], "upper": [0.04, 0.04],
                       "elements": [8, 8], "boundaries": dict(SLIP)},
        "bodies": [{"name": "plate", "material": dict(STEEL),
                    "solid": {"type": "rigid", "geometry": dict(PLATE),
                              "initial_velocity": list(velocity)}}],
        "coupling": {"type": coupling}, "time": {"end": end, "dt": dt}}, registry=reg)


def _steps(sim, n, dt, each=None):
    for _ in range(n):
        sim.integrator.step(sim.system, sim.t, dt)
        sim.t += dt
        if each is not None:
            each()


def test_rigid_plate_in_still_air_stays_at_rest(reg):
    dt = 1e-6                                  # fluid CFL limit is 7.3e-6 s on this grid
    sim = Simulation(_coupled(reg, (0.0, 0.0), dt, 50 * dt), write=False, registry=reg)
    body = sim.solids["plate"]
    x0 = body.positions().copy()
    _steps(sim, 50, dt)
    s = body.rigid_state()
    # quiescent air has a zero residual up to round-off (p ~ 1e5 Pa × 1e-16): nothing moves
    assert np.abs(s["V"]).max() < 1e-9 and abs(s["omega"]) < 1e-9
    assert np.abs(body.positions() - x0).max() < 1e-13


# The penalty's first 3 steps carry the generalized-α start transient (a(0) = 0 while the drag
# on the fictitious fluid at rest under the plate is largest: measured +3.9e-3 m/s rebound at
# step 1); the strong coupling slaves the plate to the fluid and has none.
@pytest.mark.parametrize("coupling, transient", [("penalty", 3), ("strong", 0)])
def test_rigid_plate_launched_in_a_closed_box_slows_down_and_stays_rigid(reg, coupling,
                                                                          transient):
    v0, dt, n = 20.0, 1e-6, 100                # m/s; 100 µs, before the box's air stops it
    sim = Simulation(_coupled(reg, (v0, 0.0), dt, n * dt, coupling), write=False,
                     registry=reg)
    body = sim.solids["plate"]
    x0 = body.positions().copy()
    speeds, stretch = [], []

    def record():
        speeds.append(body.rigid_state()["V"][0])
        stretch.append(max_stretch(body.positions(), x0))

    _steps(sim, n, dt, record)
    speeds = np.array(speeds)
    # after the start transient the plate slows down at every step
    assert np.all(np.diff(speeds[transient:]) < 0), np.diff(speeds)[:10]
    assert speeds[-1] < v0
    assert max(stretch) < 1e-12                # rigid: every pairwise distance kept
    s = body.rigid_state()
    assert abs(s["omega"]) < 1e-9 and abs(s["V"][1]) < 1e-9   # symmetric about y: no turn
    # Drag against the acoustic piston estimate: each face of width L pushes (pulls) air at
    # ρ c v, so M dv/dt ≈ −2 ρ c v L. Measured mean deceleration over 10–40 µs (before the
    # box's walls matter): 0.92 × the estimate (penalty), 1.22 (strong) on this coarse 8 × 8
    # grid; bound ±50 %.
    gas = sim.background.gas
    rho, c = float(gas.density(101325.0, 288.15)), float(gas.sound_speed(101325.0, 288.15))
    estimate = 2.0 * rho * c * v0 * 0.01 / body.total_mass          # L = 10 mm plate
    decel = (speeds[9] - speeds[39]) / (30 * dt)
    assert 0.5 * estimate < decel < 1.5 * estimate, (decel, estimate)


def test_coupled_rigid_plate_restarts_bit_identically(reg, tmp_path):
    dt = 1e-6
    straight = Simulation(_coupled(reg, (20.0, 0.0), dt, 20 * dt), write=False, registry=reg)
    _steps(straight, 20, dt)
    first = Simulation(_coupled(reg, (20.0, 0.0), dt, 20 * dt), run_dir=tmp_path / "a",
                       registry=reg)
    _steps(first, 10, dt)
    path = first.checkpoint(tmp_path / "ckpt.h5")             # HDF5, every participant's state
    resumed = Simulation(_coupled(reg, (20.0, 0.0), dt, 20 * dt), run_dir=tmp_path / "b",
                         registry=reg)
    resumed.restore(path)
    _steps(resumed, 10, dt)
    expected = straight.state_dict()
    got = resumed.state_dict()
    assert set(got) == set(expected) and "plate/theta" in got
    for key, value in expected.items():
        assert np.array_equal(np.asarray(got[key]), np.asarray(value)), key


def _alone(reg, solid, dt, steps):
    scene = Scene.from_dict({"name": "free", "time": {"end": dt * steps, "dt": dt},
                             "bodies": [{"name": "b", "solid": solid,
                                         "material": dict(STEEL)}]}, registry=reg)
    return Simulation(scene, write=False, registry=reg)


def test_free_spin_turns_by_omega_t_in_a_scene(reg):
    w, dt, steps = 25.0, 2e-4, 400             # rad/s; ω Δt = 5e-3 rad, 2 rad in all
    sim = _alone(reg, {"type": "rigid", "geometry": dict(PLATE),
                       "initial_angular_velocity": w}, dt, steps)
    body = sim.solids["b"]
    x0 = body.positions().copy()
    sim.run()
    s = body.rigid_state()
    t = sim.t
    assert t == pytest.approx(dt * steps, rel=1e-12)
    # no torque: θ_{n+1} = θ_n + ω Δt exactly; only round-off of 400 sums remains
    assert s["theta"] == pytest.approx(w * t, rel=1e-12)
    assert s["omega"] == pytest.approx(w, rel=1e-12)
    # the centre does not move: round-off only (measured 6e-16 m after 400 steps; bound 1e-14 m,
    # 1e-12 of the 10 mm plate)
    assert np.abs(s["c"]).max() < 1e-14
    assert max_stretch(body.positions(), x0) < 1e-12


def test_free_fall_under_a_body_force_in_a_scene(reg):
    g, dt, steps = -9.81, 1e-3, 100             # m/s², s
    sim = _alone(reg, {"type": "rigid", "body_force": [0.0, g], "initial_velocity": [2.0, 0.0],
                       "geometry": {"shape": "annulus", "center": [0.0, 0.0], "r_inner": 0.0,
                                    "r_outer": 0.004, "spacing": 0.001}}, dt, steps)
    body = sim.solids["b"]
    x0 = body.positions().copy()
    sim.run()
    s = body.rigid_state()
    t = sim.t
    # generalized-α is exact for constant acceleration: c = v0 t + ½ g t², V = v0 + g t
    np.testing.assert_allclose(s["c"], [2.0 * t, 0.5 * g * t * t], rtol=1e-12)
    np.testing.assert_allclose(s["V"], [2.0, g * t], rtol=1e-12)
    assert abs(s["theta"]) < 1e-13 and max_stretch(body.positions(), x0) < 1e-12


def test_stiffened_gas_runs_the_iga_fluid(reg):
    # water at rest in a closed box stays at rest (the gas enters the fluid through the registry)
    water = {"type": "stiffened", "gamma": 4.4, "p_inf": 6e8, "cv": 588.0}
    scene = Scene.from_dict({"name": "water", "time": {"end": 1e-6 * 10, "dt": 1e-6},
                             "background": {"type": "iga_fluid", "lower": [0.0, 0.0],
                                            "upper": [0.04, 0.04], "elements": [6, 6],
                                            "boundaries": dict(SLIP), "gas": water,
                                            "ambient": {"p": 1e5, "T": 300.0}}},
                            registry=reg)
    sim = Simulation(scene, write=False, registry=reg).run()
    assert sim.background.gas.describe().startswith("stiffened gas")
    y = sim.background.block.q[0]
    assert np.abs(y[:, 1:3]).max() < 1e-9                      # m/s
    np.testing.assert_allclose(y[:, 0], 1e5, rtol=1e-9)        # Pa
    # the CFL limit is cfl·h/(|u| + c) and u = 0, so it must scale with 1/c of the gas: water's
    # c = sqrt(γ (p + p∞)/ρ) (stiffened-gas definition) against air's sqrt(γ R T) at 300 K
    air = Simulation(Scene.from_dict({**scene.source, "background": {
        **scene.source["background"], "gas": {"type": "ideal"}}}, registry=reg), write=False,
        registry=reg)
    rho_w = (1e5 + 6e8) / (3.4 * 588.0 * 300.0)
    c_water, c_air = np.sqrt(4.4 * (1e5 + 6e8) / rho_w), np.sqrt(1.4 * 287.05 * 300.0)
    ratio = sim.background.stable_dt().dt / air.background.stable_dt().dt
    assert ratio == pytest.approx(c_air / c_water, rel=1e-12)


GUIDE = Path(__file__).resolve().parents[1] / "docs" / "plugins.md"
FENCE = re.compile(r"^([ \t]*)```(\w+)([^\n]*)\n(.*?)^[ \t]*```", re.M | re.S)


def test_plugins_guide_snippets_run(reg):
    """docs/plugins.md: python blocks run in order in one namespace; excerpt blocks are lines
    of the named file; toml blocks parse."""
    text = GUIDE.read_text(encoding="utf-8")
    namespace = {"__name__": "plugins_guide"}
    ran = excerpts = 0
    for _indent, lang, info, body in FENCE.findall(text):
        body = textwrap.dedent(body)
        if lang == "toml":
            tomllib.loads(body)
        elif lang == "python" and "excerpt=" in info:
            path = Path(__file__).resolve().parents[1] / info.split("excerpt=")[1].strip()
            lines = {line.strip() for line in path.read_text(encoding="utf-8").splitlines()}
            missing = [ln for ln in body.splitlines() if ln.strip() and ln.strip() not in lines]
            assert not missing, f"{path.name}: guide excerpt lines not in the file: {missing}"
            excerpts += 1
        elif lang == "python":
            exec(compile(body, f"docs/plugins.md block {ran}", "exec"), namespace)
            ran += 1
    assert ran >= 8 and excerpts >= 4, (ran, excerpts)   # the guide's own count of blocks
    get_registry(reload=True)
