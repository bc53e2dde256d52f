"""Symbolic derivations in CasADi SX and the code-generation choke point.

``haptic_codegen.modeling.mechanics.lagrange`` (the Euler-Lagrange toolkit),
``haptic_codegen.modeling.pantograph.model`` (the Pantograph
model), ``haptic_codegen.modeling.registry`` (every exported function),
``haptic_codegen.modeling.codegen`` (the emitters),
``haptic_codegen.modeling.sympy_reference`` (independent sympy derivations used by the tests).
"""
