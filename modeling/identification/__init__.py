"""Dynamic identification models: inverse-dynamics regressors linear in the inertial parameters.

``regressor`` (the generic regressor and the numerical base parameters), ``pantograph`` (the
Pantograph's closed-chain regressor and its base parameters), ``serial`` (serial devices'
RNEA regressor), ``device`` (a device package's regressors, ``codegen --identification``),
``export`` (the generated system ``pantograph_identification``).
See docs/identification.md.
"""
