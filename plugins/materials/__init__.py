"""Constitutive laws and damage models shared by every solid (PD, RKPM).

Materials: ``elastic`` (hypoelastic linear elasticity) and ``j2`` (J2 plasticity, radial return,
linear or saturation-plus-linear hardening), both in the Green–Naghdi/Flanagan–Taylor unrotated
frame. Damage: ``ductile`` (plastic-strain ramp) and ``brittle`` (principal-stress ramp).
"""
