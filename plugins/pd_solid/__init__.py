"""Peridynamic solid (RK-PD correspondence with bond-associative stabilisation, and bond-based PMB).

Public pieces: :mod:`.families` (CSR bond lists), :mod:`.fragments` (connected components of
intact bonds), :class:`.model.PDSolid`. Its point clouds come from ``plugins/geometry/``, shared
with every point-cloud solid.
"""
