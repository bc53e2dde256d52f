"""The runtime's core, shared by the Pantograph, the robot team and the study.

``errors`` (the one exception hierarchy), ``faults`` (fault injection into simulated
devices), ``log`` (the run-log format), ``results`` (experiment results and their writing),
``figures`` (saving figures), ``validation`` (configuration checks) and ``progress``.
It imports none of ``pantograph``, ``team`` or ``study``.
"""
