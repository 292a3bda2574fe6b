"""Checks a solid makes when it pairs a material with a damage model."""

from __future__ import annotations

from blastfsi.core.errors import SceneError


def check_damage_history(material, damage) -> None:
    """SceneError when ``damage`` reads history (``requires_history``) the material lacks."""
    if damage is None:
        return
    needed = getattr(damage, "requires_history", ())
    missing = [k for k in needed if k not in material.history_layout()]
    if missing:
        raise SceneError("damage", f"damage model needs material history {missing}",
                         value=sorted(material.history_layout()),
                         hint="use a plastic material (type = 'j2') or a stress-based damage "
                              "model (type = 'brittle')")
