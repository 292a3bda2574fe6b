"""Named scene variants: tables of overrides kept in the scene file itself.

A scene file may hold ``[variants.NAME]`` tables; ``blastfsi run SCENE --variant NAME`` (or
``Scene.from_toml(path, variants=[...])``) applies them in the order given, before any ``--set``::

    [variants.medium]
    "background.elements" = [40, 40]                  # a quoted dotted key is a path
    "bodies.bar.solid.geometry.spacing" = 1.0e-3      # bodies by name or index, as in --set
    time = { dt = 6.25e-8 }                           # tables merge into the scene's tables

    [variants.strong]
    coupling = { type = "strong" }                    # a new ``type`` replaces the whole table
    "time.dt" = 1.0e-6

Merging rule: a table merges key by key into the table it lands on, except that a table whose
``type`` differs from the existing one's replaces it (a different plugin has different keys, so
the old ones, like a penalty's ``beta``, must not leak into the new component). Any other value
replaces what is there.
"""

from __future__ import annotations

from .errors import SceneError, did_you_mean
from .keypaths import descend


def split_variants(data: dict) -> tuple[dict, dict]:
    """(scene mapping without ``variants``, {name: override table}), checked for shape."""
    table = data.get("variants", {})
    if not isinstance(table, dict) or not all(isinstance(v, dict) for v in table.values()):
        raise SceneError("variants", "expected tables [variants.NAME] of overrides", value=table)
    return {k: v for k, v in data.items() if k != "variants"}, table


def apply_variants(data: dict, table: dict, names) -> None:
    """Apply the named variants of ``table`` to the raw scene mapping ``data``, in order."""
    for name in names:
        if name not in table:
            known = ", ".join(sorted(table)) or "none defined"
            raise SceneError("variants", f"unknown variant {name!r} (this scene has: {known})",
                             value=name, hint=did_you_mean(name, table))
        for key, value in table[name].items():
            parts = [p for p in key.replace("[", ".").replace("]", "").split(".") if p]
            merge_at(data, parts, value, f"variants.{name}")


def merge_at(data: dict, parts: list[str], value, where: str) -> None:
    """Merge ``value`` into ``data`` at the key path ``parts`` (the rule in the module doc)."""
    node = descend(data, parts[:-1], where)
    last = parts[-1]
    if isinstance(node, list):
        raise SceneError(f"{where}.{'.'.join(parts)}",
                         "cannot replace an array entry; set one of its keys")
    old = node.get(last)
    same_component = isinstance(old, dict) and value.get("type", old.get("type")) == old.get(
        "type") if isinstance(value, dict) else False
    if same_component:
        for key, sub in value.items():
            merge_at(old, [key], sub, where)
    else:
        node[last] = value
