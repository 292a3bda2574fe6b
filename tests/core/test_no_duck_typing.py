"""core/ reads other components only through declared interface attributes and methods.

An AST scan of core/ for ``getattr``/``hasattr`` and for private attributes (``x._name``) read
on anything but ``self``/``cls``. Each legitimate use is listed below with the reason; a new
one fails here until it is either replaced by a declared attribute of an interface or added to
the list with its reason.
"""

import ast
from pathlib import Path

CORE = Path(__file__).resolve().parents[2] / "core"

#: moving out of core to the tools layer (issue 14): not part of the contracts
TOOLS = {"cli.py", "plotting.py", "study"}

#: (file, attribute) of every allowed getattr/hasattr; "*" is a computed name
ALLOWED_REFLECTION = {
    # the name of a type, or of a Python callable in a scene, for messages and mappings
    ("config.py", "__name__"), ("config.py", "__qualname__"),
    # the fields of an attrs config class, walked to write a scene back as a mapping
    ("config.py", "*"),
    # the optional config-class API that core/hookspecs.py documents (whole-scene checks)
    ("consistency.py", "probe_fields"), ("consistency.py", "bounds"),
    ("consistency.py", "contains"), ("consistency.py", "estimate_bytes"),
    ("scene.py", "requires_damage"), ("testing.py", "requires_damage"),
    ("scene.py", "check_substeps"),
    # an OSError's strerror (not every OSError carries one)
    ("errors.py", "strerror"),
    # plugin loading: a plugin module's hook functions and name, a Component's fields, whether
    # a config class is frozen, the abstract methods a built object leaves out; the nested
    # component fields of a config (Registry.build_nested)
    ("plugin_checks.py", "*"), ("plugin_checks.py", "__name__"),
    ("registry.py", "__name__"), ("registry.py", "__abstractmethods__"),
    ("registry.py", "__isabstractmethod__"), ("registry.py", "*"), ("testing.py", "__name__"),
    # a scene's own fields by key (background, coupling; a body's solid, material, damage)
    ("scene.py", "*"),
    # the size of a state value to reserve disk space: arrays and plain scalars alike
    ("simulation.py", "nbytes"),
    # the conformance suite runs its own check methods by name
    ("testing.py", "*"),
}

#: (file, "object._attribute") private reads on another object, each of the object's own class
ALLOWED_PRIVATE = {
    ("series.py", "table._data"), ("series.py", "table._capacity"),   # SeriesTable.from_columns
    ("simulation.py", "sim._setup"),                                  # Simulation.for_system
}


def _core_files():
    for path in sorted(CORE.rglob("*.py")):
        rel = path.relative_to(CORE)
        if rel.parts[0] not in TOOLS:
            yield rel, ast.parse(path.read_text(), str(path))


def _reflection(rel, tree):
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                and node.func.id in ("getattr", "hasattr") and len(node.args) >= 2):
            name = node.args[1]
            attr = name.value if isinstance(name, ast.Constant) else "*"
            yield (str(rel), attr), f"{rel}:{node.lineno} {ast.unparse(node)}"


def _private_reads(rel, tree):
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and node.attr.startswith("_")
                and not node.attr.startswith("__") and isinstance(node.value, ast.Name)
                and node.value.id not in ("self", "cls")):
            yield (str(rel), f"{node.value.id}.{node.attr}"), f"{rel}:{node.lineno}"


def test_core_reflects_only_where_listed():
    found = {key: where for rel, tree in _core_files() for key, where in _reflection(rel, tree)}
    unlisted = sorted(where for key, where in found.items() if key not in ALLOWED_REFLECTION)
    assert not unlisted, "getattr/hasattr in core/ outside the list: " + "; ".join(unlisted)
    assert ALLOWED_REFLECTION <= set(found), (
        f"listed but gone (drop them): {sorted(ALLOWED_REFLECTION - set(found))}")


def test_core_reads_no_other_objects_private_attributes():
    found = {key: where for rel, tree in _core_files() for key, where in _private_reads(rel, tree)}
    unlisted = sorted(f"{where} {key[1]}" for key, where in found.items()
                      if key not in ALLOWED_PRIVATE)
    assert not unlisted, "private attributes read in core/: " + "; ".join(unlisted)


def test_the_scan_sees_a_getattr():
    # the scanner itself: a fallback read of an undeclared attribute is found
    tree = ast.parse('rho = getattr(getattr(background, "alpha", None), "rho_inf", 0.5)')
    assert {key for key, _ in _reflection("system.py", tree)} == {
        ("system.py", "alpha"), ("system.py", "rho_inf")}
