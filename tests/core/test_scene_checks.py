"""Whole-scene checks at ``blastfsi check`` (issue #13, items 6, 8 and 9): sizes, decoding,
nesting, magnitudes, geometry, output times, the gas table, names, unused fields.

Each test takes a shipped scene and breaks one thing; the answer must be a SceneError naming
the key, before anything is built.
"""

from pathlib import Path

import attrs
import pytest

from blastfsi.core.errors import SceneError
from blastfsi.core.scene import ComponentSpec, Scene, TimeConfig
from blastfsi.core.simulation import Simulation
from blastfsi.tools.cli import check_scene, main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
CHAMBER = EXAMPLES / "chamber_detonation.toml"      # 0.2 m square, bar at x 0.09–0.15
CYLINDER = EXAMPLES / "brittle_cylinder.toml"       # ring r 0.02–0.035 about (0.09, 0.09)
PLATE = EXAMPLES / "rkpm_plate_impact.toml"         # a solid alone, automatic dt


def refused(path, overrides=(), **kw) -> SceneError:
    with pytest.raises(SceneError) as info:
        Scene.from_toml(path, overrides, **kw)
    assert "\n" not in str(info.value)
    return info.value


# -- item 6: sizes --------------------------------------------------------------------------

@pytest.mark.parametrize("elements", ["[1000000, 20]", "[1000000, 1000000]"])
def test_a_grid_too_large_for_memory_is_refused_naming_its_size(elements):
    # 2e7 elements at 9 quadrature points of 1.2 kB each: ~200 GiB, past any machine's half
    err = refused(CHAMBER, [f"background.elements={elements}"])
    assert err.path == "background"
    assert "GiB" in err.message and "limits.memory_fraction" in err.message


def test_the_memory_fraction_is_a_setting():
    scene = Scene.from_toml(CHAMBER)
    need = sum(scene.background.config.estimate_bytes() for _ in [0]) + sum(
        b.solid.config.estimate_bytes() for b in scene.bodies)
    from blastfsi.core.consistency import check_memory

    check_memory(scene, available=int(need / 0.4))      # 0.4 of it: within the default 0.5
    with pytest.raises(SceneError, match="memory_fraction = 0.5"):
        check_memory(scene, available=int(need / 0.6))  # 0.6 of it: past 0.5
    lax = attrs.evolve(scene, limits=attrs.evolve(scene.limits, memory_fraction=0.9))
    check_memory(lax, available=int(need / 0.6))
    assert refused(CHAMBER, ["limits.memory_fraction=2"]).path == "limits"


def test_a_body_too_fine_for_memory_is_refused():
    # h = 1 µm: 1.8e9 nodes of the 60 x 30 mm bar
    err = refused(CHAMBER, ["bodies.bar.solid.geometry.spacing=1e-6"])
    assert err.path == "bodies[0].solid" and "GiB" in err.message


# -- item 8: decoding, nesting, missing files, magnitudes -----------------------------------

def test_a_file_that_is_not_utf8_is_a_scene_error(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(CHAMBER.read_bytes().replace(b'"chamber_detonation"', b'"chambre \xe9"'))
    with pytest.raises(SceneError, match="not UTF-8"):
        Scene.from_toml(path)


def test_arrays_nested_past_the_parser_are_a_scene_error_naming_the_key(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text(CHAMBER.read_text() + "\n[limits]\nx = " + "[" * 3000 + "]" * 3000 + "\n")
    err = refused(path)
    assert err.path == "limits.x" and "nested more than" in err.message


def test_deep_python_mappings_are_a_scene_error_naming_the_key():
    deep = [1.0]
    for _ in range(5000):  # past Python's recursion limit of 1000
        deep = [deep]
    data = {"time": {"end": 1.0}, "background": {"type": "iga_fluid", "lower": deep}}
    with pytest.raises(SceneError, match="nested more than") as info:
        Scene.from_dict(data)
    assert info.value.path.startswith("background.lower")


def test_a_missing_mesh_file_is_a_scene_error_at_check(tmp_path):
    err = refused(CHAMBER, [f"bodies.bar.solid.geometry={{shape = 'mesh', path = "
                            f"'{tmp_path / 'nope.msh'}'}}"])
    assert err.path == "bodies[0].solid.geometry.path" and "no such mesh file" in err.message
    bad = tmp_path / "garbage.msh"
    bad.write_text("not a mesh")
    err = refused(CHAMBER, [f"bodies.bar.solid.geometry={{shape = 'mesh', path = '{bad}'}}"])
    assert err.path == "bodies[0].solid.geometry.path" and "cannot read the mesh" in err.message


@pytest.mark.parametrize("key, value", [
    ("background.regions[0].radius", "1e308"),      # the OverflowError
    ("background.regions[0].p", "1e31"),
    ("bodies.bar.solid.geometry.spacing", "-1e300"),
    ("time.end", "1e308"),
])
def test_absurd_magnitudes_are_refused_with_their_key(key, value):
    if key.startswith("background.regions"):  # an array entry is replaced whole
        region = {"shape": "'disc'", "center": "[0.05, 0.1]", "radius": "0.01", "p": "5e8",
                  "T": "3000.0", key.rsplit(".", 1)[1]: value}
        overrides = ["background.regions=[{" + ", ".join(f"{k} = {v}" for k, v in
                                                           region.items()) + "}]"]
    else:
        overrides = [f"{key}={value}"]
    err = refused(CHAMBER, overrides)
    assert err.path == key.replace("bodies.bar", "bodies[0]") and "sane range" in err.message


def test_a_spacing_too_small_to_count_is_refused():
    # h = 1e-300 m: area / h² overflows; the size check says so instead of dividing by zero
    err = refused(CHAMBER, ["bodies.bar.solid.geometry.spacing=1e-300"])
    assert err.path == "bodies[0].solid" and "cannot estimate its size" in err.message


# -- item 9: whole-scene consistency ---------------------------------------------------------

def test_a_charge_outside_the_domain_is_refused():
    err = refused(CHAMBER, ["background.regions=[{shape = 'disc', center = [0.5, 0.1], "
                            "radius = 0.01, p = 5e8, T = 3000.0}]"])
    assert err.path == "background.regions[0]" and "outside the domain" in err.message
    # a charge against a wall (half of it inside) paints the domain: accepted
    Scene.from_toml(CHAMBER, ["background.regions=[{shape = 'disc', center = [0.0, 0.1], "
                              "radius = 0.01, p = 5e8, T = 3000.0}]"])


def test_a_duplicated_body_is_refused_unless_allowed():
    data = Scene.from_toml(CHAMBER).source
    twin = {**data["bodies"][0], "name": "twin"}
    with pytest.raises(SceneError, match="overlaps body 'bar'") as info:
        Scene.from_dict({**data, "bodies": [data["bodies"][0], twin]})
    assert info.value.path == "bodies[1]"
    Scene.from_dict({**data, "bodies": [data["bodies"][0], {**twin, "allow_overlap": True}]})


def test_a_body_in_the_bore_of_a_ring_does_not_overlap_it():
    # a 20 mm square about the ring's centre: its corners lie 14 mm out, inside the 20 mm bore
    data = Scene.from_toml(CYLINDER).source
    core = {**data["bodies"][0], "name": "core", "damage": None,
            "solid": {"type": "pd", "geometry": {"shape": "rectangle", "lower": [0.08, 0.08],
                                                 "upper": [0.1, 0.1], "spacing": 0.002}}}
    del core["damage"]
    Scene.from_dict({**data, "bodies": [data["bodies"][0], core]})
    inside_ring = {**core, "solid": {**core["solid"], "geometry": {
        **core["solid"]["geometry"], "lower": [0.115, 0.08], "upper": [0.12, 0.1]}}}
    with pytest.raises(SceneError, match="overlaps"):
        Scene.from_dict({**data, "bodies": [data["bodies"][0], inside_ring]})


def test_probes_outside_the_domain_or_on_an_unknown_field_are_refused():
    err = refused(CHAMBER, ["output.probes=[{name = 'far', field = 'p', point = [0.5, 0.1]}]"])
    assert err.path == "output.probes[0].point"
    err = refused(CHAMBER, ["output.probes=[{name = 'q', field = 'pressure', "
                            "point = [0.1, 0.1]}]"])
    assert err.path == "output.probes[0].field" and "allowed:" in str(err)


def test_output_times_outside_the_run_are_refused():
    err = refused(CHAMBER, ["output.fields_at=[-1.0, 1e9]"])
    assert err.path == "output.fields_at[0]"
    err = refused(CHAMBER, ["output.fields_at=[1e-4, 1e9]"])
    assert err.path == "output.fields_at[1]"


def test_a_run_of_astronomically_many_steps_is_refused():
    # end 1000 s at the coarse chamber's 0.125 µs: 8e9 steps, past limits.max_steps = 1e9
    err = refused(CHAMBER, ["time.end=1000.0"])
    assert err.path == "time.end" and "limits.max_steps" in err.message
    Scene.from_toml(CHAMBER, ["time.end=1000.0", "time.max_steps=10"])  # stopped early: fine


def test_check_build_bounds_the_steps_of_an_automatic_dt():
    with pytest.raises(SceneError, match="limits.max_steps") as info:
        check_scene(PLATE, ["time.end=1e6"], build=True)
    assert info.value.path == "time.end"


def test_run_refuses_an_automatic_dt_of_too_many_steps_before_writing(tmp_path, capsys):
    """Plain ``check`` cannot count an automatic dt's steps; ``run`` counts them once the parts
    are built: 1e6 s at the plate's first stable step (under a µs: > 1e12 steps) is past
    limits.max_steps = 1e9, and nothing is written."""
    run_dir = tmp_path / "run"
    assert main(["run", str(PLATE), "--set", "time.end=1e6", "-o", str(run_dir),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("blastfsi: time.end")
    assert "automatic dt" in err and "limits.max_steps" in err
    assert not run_dir.exists() or not any(run_dir.iterdir())
    # stopped early by time.max_steps, the same end is a run (one step of it)
    sim = Simulation(Scene.from_toml(PLATE, ["time.end=1e6", "time.max_steps=1"]), write=False)
    assert sim.run().step_index == 1


def test_the_gas_table_is_checked_with_the_scene():
    err = refused(CHAMBER, ["background.gas={type = 'idael'}"])
    assert err.path == "background.gas.type" and "did you mean 'ideal'" in str(err)
    err = refused(CHAMBER, ["background.gas={gamma = 0.9}"])
    assert err.path == "background.gas" and "gamma" in err.message
    gas = Scene.from_toml(CHAMBER, ["background.gas={gamma = 1.3}"]).background.config.gas
    assert gas.type == "ideal" and gas.config.gamma == 1.3     # a config object, not a table


def test_python_built_configs_are_held_to_the_toml_rules():
    with pytest.raises(SceneError, match="exceeds the end time") as info:
        TimeConfig(end=1e-7, dt=1e-6)
    assert info.value.path == "dt"
    scene = Scene.from_toml(CHAMBER)
    # a spec whose config is not its component's class is refused when it is made
    with pytest.raises(SceneError, match="takes a IGAFluidConfig"):
        Scene(time=scene.time, background=ComponentSpec("iga_fluid", scene.time))
    with pytest.raises(SceneError, match="background.type"):
        Scene(time=scene.time, background=ComponentSpec("nosuch", scene.background.config))


@pytest.mark.parametrize("key, name", [("name", "../../escape"), ("name", "/tmp/abs"),
                                       ("name", "a/b"), ("name", ""),
                                       ("bodies.bar.name", "x/y"),
                                       ("bodies.bar.name", "..")])
def test_names_that_leave_the_run_directory_are_refused(key, name):
    err = refused(CHAMBER, [f"{key}='{name}'"])
    assert err.path in ("name", "bodies[0].name") and "safe name" in err.message


def test_an_unused_setting_is_not_accepted():
    # output.field_refinement was read by nothing: it is gone, and a scene giving it is told so
    err = refused(CHAMBER, ["output.field_refinement=3"])
    assert err.path == "output.field_refinement" and "unknown key" in err.message


@pytest.mark.slow
@pytest.mark.parametrize("part, size, extra", [("fluid", 80, {}), ("pd", 5e-4, {}),
                                               ("rkpm", 1e-3, {})])
def test_the_memory_estimate_matches_the_measured_peak(part, size, extra):
    # measured: the peak-RSS growth of building the part and taking a step, in a fresh process
    # (benchmarks/memory_estimate.py); the estimates were fitted at these sizes within 4 %,
    # so 15 % leaves room for allocator noise, not for a wrong model
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "memory_estimate", Path(__file__).resolve().parents[2] / "benchmarks" /
        "memory_estimate.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    r = bench.measure(part, size, extra)
    assert 0.85 < r["estimate"] / r["measured"] < 1.15, r


def test_check_refuses_kinetic_lumped_with_body_substeps(capsys):
    """``blastfsi check`` refuses what ``blastfsi run`` refuses when it builds the penalty
    system: 'kinetic_lumped' books the drag's dissipation at the fluid's step, multi-rate
    bodies' sub-steps do not (the CLI, not only the scene, and before anything is built)."""
    lumped = "coupling.energy_exchange='kinetic_lumped'"
    assert main(["check", str(CHAMBER), "--set", lumped, "--set", "time.solid_substeps=4"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("blastfsi: coupling.energy_exchange")
    assert "time.solid_substeps = 1" in err
    # either alone is a valid scene
    assert main(["check", str(CHAMBER), "--set", lumped]) == 0
    assert main(["check", str(CHAMBER), "--set", "time.solid_substeps=4"]) == 0
