"""blastfsi-rigid: a rigid-body foreground solid and a stiffened-gas equation of state.

A worked third-party plugin for blastfsi (see ``docs/plugins.md`` of blastfsi). Importing this
package is cheap: the hook module :mod:`blastfsi_rigid.plugin` imports only configs; the models
load inside ``build``.
"""

__version__ = "0.1.0"
