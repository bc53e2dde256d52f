"""The 5-bar Pantograph of paper P: the system ``pantograph`` (docs/models.md#pantograph).

``model`` (the symbolic model), ``parameters`` (TABLE II), ``layouts`` (its named vectors),
``control`` (its DOBC tick, the instance n = m = 2 of ``dobc``), ``estimator`` (its EKF ticks
and their closed loop), ``plant`` (one RK4 step of device and hand), ``loop`` (one whole
closed-loop tick), ``export`` (its registration in the code generator). Imports ``mechanics``,
``dobc`` and the registry.
"""
