"""The Python API (``import blastfsi``), ``--version``, the docs that ship with the package, and
the install layout (pip install into a private target, as a user installs it)."""

import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import blastfsi
from blastfsi.core.errors import SceneError
from blastfsi.tools import cli

ROOT = Path(__file__).resolve().parents[2]
VERSION = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


def test_version_is_the_distributions():
    assert blastfsi.__version__ == VERSION


def test_version_flag(capsys):
    with pytest.raises(SystemExit) as done:
        cli.main(["--version"])
    assert done.value.code == 0 and capsys.readouterr().out.strip() == f"blastfsi {VERSION}"


def test_import_blastfsi_is_cheap():
    """No plugin, kernel or numba import until a name is used (docs/benchmarks/startup.md)."""
    code = ("import sys, blastfsi; blastfsi.__version__; "
            "print(sorted(m for m in sys.modules if m.startswith(('numba', 'blastfsi.'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT.parent)
    assert out.stdout.strip() == "[]"


def test_every_public_name_resolves_to_its_module():
    from blastfsi.core.registry import KIND_HOOKS, get_registry
    from blastfsi.core.scene import Scene
    from blastfsi.core.simulation import Simulation

    for name in blastfsi.__all__:
        assert getattr(blastfsi, name) is not None, name
    assert blastfsi.Scene is Scene and blastfsi.Simulation is Simulation
    # the config of every built-in component is exported
    reg = get_registry()
    builtin = {c.config.__name__ for k in KIND_HOOKS for c in reg.components(k)
               if c.config.__module__.startswith(("blastfsi.plugins", "blastfsi.coupling"))}
    assert builtin <= set(blastfsi.__all__), builtin - set(blastfsi.__all__)
    with pytest.raises(AttributeError, match="no attribute 'Scenes'"):
        blastfsi.Scenes  # noqa: B018


def test_component_spec_takes_its_name_from_the_config():
    assert blastfsi.ComponentSpec(blastfsi.StrongConfig()).type == "strong"
    assert blastfsi.ComponentSpec(blastfsi.DamagedPenaltyConfig()).type == "damaged_penalty"
    spec = blastfsi.ComponentSpec("penalty", blastfsi.PenaltyConfig(beta=3.0))
    assert spec.type == "penalty" and spec.config.beta == 3.0


def test_a_name_that_contradicts_the_config_is_a_scene_error():
    with pytest.raises(SceneError, match="'penalty' takes a PenaltyConfig, not a StrongConfig"):
        blastfsi.ComponentSpec("penalty", blastfsi.StrongConfig())
    with pytest.raises(SceneError, match="no registered component has config class dict"):
        blastfsi.ComponentSpec({"beta": 1.0})


def test_a_scene_built_in_python_from_configs_alone():
    fluid = blastfsi.IGAFluidConfig(upper=(0.1, 0.1), elements=(4, 4))
    scene = blastfsi.Scene(time=blastfsi.TimeConfig(end=1e-6),
                           background=blastfsi.ComponentSpec(fluid))
    assert scene.background.type == "iga_fluid"
    sim = blastfsi.Simulation(scene, write=False)
    assert sim.background.block.shape[0] == 36          # (4 + 2)² quadratic B-spline controls


# -- docs that ship -------------------------------------------------------------------------

CITING = [*ROOT.glob("core/**/*.py"), *ROOT.glob("plugins/**/*.py"),
          *ROOT.glob("coupling/**/*.py"), *ROOT.glob("examples/*.toml"),
          *ROOT.glob("examples/studies/*.toml")]


def test_sources_and_scene_files_cite_only_pages_that_ship():
    cited = {}
    for path in CITING:
        text = path.read_text(encoding="utf-8")
        assert "../shared" not in text, path
        for page in re.findall(r"docs/([\w/]+\.(?:md|png))", text):
            cited.setdefault(page, path)
    missing = {page: str(path.relative_to(ROOT)) for page, path in cited.items()
               if not (ROOT / "docs" / page).exists()}
    assert cited and not missing


def test_docs_command_lists_and_prints_pages(capsys):
    assert cli.main(["docs"]) == 0
    out = capsys.readouterr().out
    assert {"  study", "  paraview", "  plugins", "  series_columns"} <= set(out.splitlines())
    assert cli.main(["docs", "paraview"]) == 0
    assert capsys.readouterr().out.startswith("# Opening a run in ParaView")
    assert cli.main(["docs", "studdy"]) == cli.EXIT_INPUT
    assert "did you mean 'study'" in capsys.readouterr().err


def test_pip_install_ships_the_api_docs_and_examples_and_no_top_level_core(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".venv", "build", "*.egg-info", "__pycache__", ".pytest_cache", ".hypothesis", "runs",
        ".git", "tests", "benchmarks"))
    target = tmp_path / "site"
    # build isolation, as a user's `pip install .` has: the test environment need not hold the
    # build backend (a fresh venv's setuptools may lack bdist_wheel)
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--target", str(target), str(src)], check=True)
    assert sorted(p.name for p in target.iterdir() if not p.name.endswith(".dist-info")) == [
        "bin", "blastfsi"]
    package = target / "blastfsi"
    assert (package / "__init__.py").exists() and (package / "core" / "testing.py").exists()
    assert (package / "tools" / "cli.py").exists()  # the console script's module
    assert (package / "docs" / "paraview.md").exists()
    assert (package / "examples" / "chamber_detonation.toml").exists()
    # the conformance helper a plugin author imports comes from the installed package
    code = ("import blastfsi, blastfsi.core.testing as t; from blastfsi.core.shipped import "
            "shipped; print(blastfsi.__version__, t.__file__, shipped('docs'))")
    out = subprocess.run([sys.executable, "-S", "-c", code], capture_output=True, text=True,
                         env={"PYTHONPATH": f"{target}:{':'.join(p for p in sys.path if p)}"},
                         cwd=tmp_path, check=True)
    version, testing, docs = out.stdout.split()
    assert version == VERSION and Path(testing) == package / "core" / "testing.py"
    assert Path(docs) == package / "docs"
