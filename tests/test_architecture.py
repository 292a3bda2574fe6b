"""The dependency rule of docs/architecture.md, checked on the import graph of the source tree.

Every module of the installed package roots (``ROOTS`` in setup.py) is parsed with ``ast``, and
every import in it is an arrow: ``import a.b``, ``from a import b``, relative ``from . import x``
and ``from ..x import y``, at the top or inside a function (deferred imports count: they run).
The layers, bottom up:

- ``core``: the contracts; imports only itself;
- shared plugin parts (``plugins/materials``, ``plugins/flow``, ``plugins/geometry``): import
  the core and each other;
- solver plugins (every other folder of ``plugins/``): import the core, the shared parts and
  themselves, never another solver;
- ``coupling``: imports the core and the shared parts, never a solver (it reaches one only
  through the interfaces);
- ``tools`` (CLI, studies, plotting): may import anything; nothing below imports a tool.

The ``blastfsi`` package itself (its ``__init__``) names the public API as strings and imports
none of the layers at import time, so any module may import it (``core.shipped`` does, to find
the installed docs).
"""

from __future__ import annotations

import ast
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "blastfsi"

#: plugin folders that are shared parts rather than solvers (a new solver needs no entry here;
#: a new shared part must be named)
SHARED_PARTS = ("materials", "flow", "geometry")

#: which layers each layer may import ("self": its own package, for a solver)
ALLOWED = {
    "core": {"core"},
    "shared": {"core", "shared"},
    "solver": {"core", "shared", "self"},
    "coupling": {"core", "shared", "coupling"},
    "tools": {"core", "shared", "solver", "coupling", "tools"},
}

# Arrows that break the rule but are tolerated for now, each with why: none today. An entry whose
# arrow is gone fails test_every_known_arrow_still_exists, so the list cannot go stale.
KNOWN_ARROWS: set[tuple[str, str]] = set()


def package_roots(tree: Path) -> dict[str, str]:
    """{folder: package} from the ``ROOTS`` literal of ``tree/setup.py``, plus the API package."""
    for node in ast.parse((tree / "setup.py").read_text()).body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", None) == "ROOTS":
            return {PACKAGE: PACKAGE, **ast.literal_eval(node.value)}
    raise AssertionError("setup.py defines no ROOTS")


def modules(tree: Path) -> dict[str, Path]:
    """{dotted module name: file} of every module under the package roots."""
    found = {}
    for folder, package in package_roots(tree).items():
        for path in sorted((tree / folder).rglob("*.py")):
            parts = path.relative_to(tree / folder).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join((package, *parts))] = path
    return found


def imports(name: str, path: Path, known: set[str]) -> list[tuple[str, int]]:
    """(imported module, line) for every import statement of module ``name``, relative ones
    resolved; ``from p import x`` counts as ``p.x`` where that is a module of the tree."""
    is_package = path.name == "__init__.py"
    arrows = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            arrows += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                base = base[:len(base) - node.level + (1 if is_package else 0)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module
            for alias in node.names:
                target = f"{source}.{alias.name}"
                arrows.append((target if target in known else source, node.lineno))
    return arrows


def layer(module: str) -> tuple[str, str] | None:
    """(layer, package) of a module of the tree; None for the API package and outside ones."""
    parts = module.split(".")
    if parts[0] != PACKAGE or len(parts) < 2:
        return None
    top = parts[1]
    if top == "plugins":
        if len(parts) < 3 or parts[2] in SHARED_PARTS:
            return "shared", ".".join(parts[:3])
        return "solver", ".".join(parts[:3])
    return (top, f"{PACKAGE}.{top}") if top in ALLOWED else ("unknown", module)


def violations(tree: Path, known_arrows=frozenset()) -> list[str]:
    """One line per arrow against the rule (the known arrows left out)."""
    found = modules(tree)
    bad = []
    for name, path in found.items():
        source = layer(name)
        if source is None:
            continue
        kind, package = source
        assert kind != "unknown", f"{name}: a package root without a layer in ALLOWED"
        for target, line in sorted(set(imports(name, path, set(found)))):
            dest = layer(target)
            if dest is None or (name, target) in known_arrows:
                continue
            if dest[0] == "solver" and kind == "solver":
                ok = dest[1] == package
            else:
                ok = dest[0] in ALLOWED[kind]
            if not ok:
                where = path.relative_to(tree)
                bad.append(f"{where}:{line}: {name} ({kind}) imports {target} ({dest[0]})")
    return bad


def all_arrows(tree: Path) -> set[tuple[str, str]]:
    found = modules(tree)
    return {(name, target) for name, path in found.items()
            for target, _ in imports(name, path, set(found))}


def test_the_tree_keeps_the_dependency_rule():
    assert violations(ROOT, KNOWN_ARROWS) == []


def test_every_known_arrow_still_exists():
    """An arrow another branch removed leaves its allowlist entry stale: delete the entry."""
    assert KNOWN_ARROWS <= all_arrows(ROOT)


def test_the_tools_are_a_layer_of_their_own():
    """The CLI, the studies and plotting live in tools/, installed as blastfsi.tools."""
    names = modules(ROOT)
    assert {"blastfsi.tools.cli", "blastfsi.tools.plotting", "blastfsi.tools.study"} <= set(names)
    assert not any(n.startswith(("blastfsi.core.cli", "blastfsi.core.study",
                                 "blastfsi.core.plotting")) for n in names)


def _write(tree: Path, files: dict[str, str]) -> None:
    (tree / "setup.py").write_text('ROOTS = {"core": "blastfsi.core", "plugins": '
                                   '"blastfsi.plugins", "coupling": "blastfsi.coupling", '
                                   '"tools": "blastfsi.tools"}\n')
    for rel, text in files.items():
        path = tree / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    for folder in ("blastfsi", "core", "plugins", "coupling", "tools"):
        (tree / folder).mkdir(exist_ok=True)
        (tree / folder / "__init__.py").touch()


def test_every_import_form_is_seen(tmp_path):
    """Absolute, from-, relative (both forms, from a module and from a package) and deferred
    imports all resolve to the module they name."""
    _write(tmp_path, {
        "plugins/pd_solid/__init__.py": "from . import model\n",
        "plugins/pd_solid/config.py": "",
        "plugins/pd_solid/model.py": """\
            import numpy
            import blastfsi.core.errors
            from blastfsi.core import scene
            from .config import X
            from ..materials.model import Y

            def build():
                from . import config
                return config
            """,
        "plugins/materials/model.py": "", "core/errors.py": "", "core/scene.py": "",
    })
    found = modules(tmp_path)
    got = imports("blastfsi.plugins.pd_solid.model", found["blastfsi.plugins.pd_solid.model"],
                  set(found))
    assert sorted(got) == sorted([
        ("numpy", 1), ("blastfsi.core.errors", 2), ("blastfsi.core.scene", 3),
        ("blastfsi.plugins.pd_solid.config", 4), ("blastfsi.plugins.materials.model", 5),
        ("blastfsi.plugins.pd_solid.config", 8)])
    init = imports("blastfsi.plugins.pd_solid", found["blastfsi.plugins.pd_solid"], set(found))
    assert init == [("blastfsi.plugins.pd_solid.model", 1)]


@pytest.mark.parametrize("rel, text, arrow", [
    ("core/bad.py", "def f():\n    from ..tools import cli\n",               # deferred, relative
     "blastfsi.core.bad (core) imports blastfsi.tools.cli (tools)"),
    ("core/bad.py", "import blastfsi.coupling.base\n",
     "blastfsi.core.bad (core) imports blastfsi.coupling.base (coupling)"),
    ("core/bad.py", "from blastfsi.plugins import materials\n",
     "blastfsi.core.bad (core) imports blastfsi.plugins.materials (shared)"),
    ("plugins/rkpm_solid/bad.py", "from ..pd_solid.config import GeometryConfig\n",
     "blastfsi.plugins.rkpm_solid.bad (solver) imports blastfsi.plugins.pd_solid.config (solver)"),
    ("coupling/bad.py", "from blastfsi.plugins.iga_fluid import model\n",
     "blastfsi.coupling.bad (coupling) imports blastfsi.plugins.iga_fluid.model (solver)"),
    ("plugins/materials/bad.py", "import blastfsi.plugins.pd_solid\n",
     "blastfsi.plugins.materials.bad (shared) imports blastfsi.plugins.pd_solid (solver)"),
    ("plugins/iga_fluid/bad.py", "from blastfsi.tools import plotting\n",
     "blastfsi.plugins.iga_fluid.bad (solver) imports blastfsi.tools.plotting (tools)"),
])
def test_a_module_against_the_rule_fails(tmp_path, rel, text, arrow):
    _write(tmp_path, {rel: text, "tools/cli.py": "", "coupling/base.py": "",
                      "plugins/pd_solid/config.py": "", "plugins/iga_fluid/model.py": "",
                      "plugins/materials/__init__.py": "", "plugins/pd_solid/__init__.py": "",
                      "tools/plotting.py": ""})
    assert [line.split(": ", 1)[1] for line in violations(tmp_path)] == [arrow]


def test_the_allowed_arrows_pass(tmp_path):
    """What the rule allows: tools over everything, solvers over shared parts and themselves,
    couplings over the core and shared parts, anyone over the API package."""
    _write(tmp_path, {
        "tools/cli.py": "import blastfsi.plugins.pd_solid.model\nimport blastfsi.coupling.base\n",
        "plugins/pd_solid/model.py": "from . import config\nfrom ..materials import model\n"
                                     "from ..flow.config import GasState\n",
        "plugins/pd_solid/config.py": "", "plugins/materials/model.py": "",
        "plugins/flow/config.py": "from ..materials import model\n",
        "coupling/base.py": "from blastfsi.core import scene\nfrom ..plugins.flow import config\n",
        "core/scene.py": "import blastfsi\nfrom . import errors\n", "core/errors.py": "",
    })
    assert violations(tmp_path) == []
