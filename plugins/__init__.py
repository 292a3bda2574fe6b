"""Built-in blastfsi plugins: solvers, solids, materials."""

from blastfsi.core.numba_cache import use_user_cache

use_user_cache()  # before a kernel module of a plugin imports numba (blastfsi.core.numba_cache)
