"""Parts shared by every flow background (IGA, FV): the gas states, initial regions and
boundary kinds of a ``[background]`` table, and the painting of regions over the ambient state.

A solver plugin imports this, never another solver (tests/test_architecture.py).
"""
