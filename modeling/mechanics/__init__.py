"""Mechanics on CasADi SX, shared by every device: Euler-Lagrange, rigid-body trees, serial arms.

``lagrange`` (the Euler-Lagrange toolkit), ``linalg`` (accurate symbolic linear algebra),
``rigid_body`` (trees: RNEA, CRBA, Jacobians), ``serial_arm`` (Denavit-Hartenberg arms).
Imports no other modeling subpackage.
"""
