"""The DOBC control tick and the EKF estimator of any n-joint device (paper P eqs. 18-24).

``tick`` (the fused DOBC tick: laws, observers), ``estimator`` (the model-based state and force
estimator fused with a law), ``layouts`` (the named layouts of their state and gains),
``device`` (both for a user device, ``haptic-codegen codegen --dobc``). Imports ``mechanics``,
``devices`` and the registry.
"""
