"""blastfsi core: interfaces, scene model, registry, integrator, outputs (no physics, no tools)."""

import logging as _logging

from .numba_cache import use_user_cache as _use_user_cache

# Library code never prints: without an application handler, log records go nowhere.
_logging.getLogger("blastfsi").addHandler(_logging.NullHandler())
_use_user_cache()  # before any kernel module imports numba
