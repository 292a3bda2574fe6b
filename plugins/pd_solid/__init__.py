"""Peridynamic solid (RK-PD correspondence with bond-associative stabilisation, and bond-based PMB).

Public pieces: :mod:`.geometry` (point clouds, shared with the RKPM solid), :mod:`.families`
(CSR bond lists), :mod:`.fragments` (connected components of intact bonds), :class:`.model.PDSolid`.
"""
