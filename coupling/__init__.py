"""Coupling operators between a background solver and foreground solids."""
