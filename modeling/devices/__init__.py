"""Bring your own device: the modelling API behind ``haptic-codegen codegen`` and ``check``.

``model`` (a :class:`~haptic_codegen.modeling.devices.model.DeviceModel` from a DH table, a
rigid-body tree, a URDF file or a closed chain, and its export), ``urdf`` (the URDF reader),
``consistency`` (the consistency suite of every device). Imports ``mechanics`` and the registry.
"""
