"""blastfsi core: interfaces, scene model, registry, integrator, outputs, CLI (no physics)."""

import logging as _logging

# Library code never prints: without an application handler, log records go nowhere.
_logging.getLogger("blastfsi").addHandler(_logging.NullHandler())
