"""RKPM solid: reproducing-kernel shape functions on a point cloud, stabilised conforming nodal
integration (SCNI, optionally on sub-cells), lumped mass, explicit dynamics through the core
integrator, materials and damage from :mod:`blastfsi.plugins.materials`."""
