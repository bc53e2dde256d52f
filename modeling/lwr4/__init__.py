"""The KUKA LWR 4+ arm of paper T: the system ``lwr4`` (docs/models.md#arms).

``model`` (DH table, limits, default inertial parameters), ``export`` (its registration in the
code generator). Imports ``mechanics`` and the registry.
"""
