"""Point-cloud geometry shared by every meshfree solid (PD, RKPM, third-party ones), as
``plugins/materials/`` shares the constitutive laws.

:mod:`.config` holds the scene tables (:class:`~.config.GeometryConfig`, the body's shape and
spacing; :class:`~.config.VelocityBox`, points with a prescribed velocity), :mod:`.cloud` the
point clouds they build (:class:`~.cloud.PointCloud` and its generators), :mod:`.boxes` what a
solid does with boxes of points (:func:`~.boxes.apply_velocities_into`,
:func:`~.boxes.traction_forces`). Nothing here is a registered component: solids import it.
"""
