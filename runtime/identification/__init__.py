"""Dynamic identification of the Pantograph (docs/identification.md).

``excitation`` (the finite Fourier series trajectory and its optimisation), ``tracking`` (its
joint-space PD tracking on the simulated hardware, logged), ``fit`` (least squares on the base
parameters, physically consistent), ``device_fit`` (the same for a user device package),
``study`` (a perturbed device identified, the felt force
before and after), ``cli`` (``haptic-codegen identify`` and ``haptic-codegen identification``).
"""
