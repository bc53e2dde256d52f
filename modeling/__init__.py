"""Symbolic derivations in CasADi SX and the code-generation choke point.

``modeling.lagrange`` (the Euler-Lagrange toolkit), ``modeling.pantograph`` (the Pantograph
model), ``modeling.registry`` (every exported function), ``modeling.codegen`` (the emitters),
``modeling.sympy_reference`` (independent sympy derivations used by the tests).
"""
