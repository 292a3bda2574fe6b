"""Checks a solid makes when it pairs a material with a damage model, and the plane-strain vouch
of a 2D solid's history."""

from __future__ import annotations

from blastfsi.core.errors import CheckpointError, SceneError


def planar_keywords(material) -> dict:
    """What a 2D solid passes to ``update_stress_into``: ``planar=True`` for a material that
    takes it (the built-in ones skip their per-point plane-strain test then), else nothing.

    The solid vouches that its history is plane strain: it starts so (V = R = I, σ̂ = 0), the
    2D update keeps it so, and a checkpoint is checked on load (``check_planar_history``)."""
    return {"planar": True} if getattr(material, "takes_planar", False) else {}


def check_planar_history(material, history, owner: str) -> None:
    """CheckpointError when a loaded history the solid vouches for is not plane strain."""
    if planar_keywords(material) and not material.is_planar(history):
        raise CheckpointError(
            f"{owner}: the checkpoint's history (σ̂, V, R) is not plane strain (out-of-plane "
            "entries, or V₃₃, R₃₃ ≠ 1), which no 2D run writes; it does not belong to this scene")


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
