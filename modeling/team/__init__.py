"""The robot team of paper T and its operator side: five systems, one subpackage each but the first.

The system ``team`` here: ``model`` (the subtask model of N >= 2 robots), ``symbols`` (its
quantities built for one N), ``export``. Subpackages: ``loop`` (the system ``team_loop``: the
fused 1 kHz control tick and closed loop), ``plant`` (``team_plant``: arms, box, pads, table),
``thimble`` (``thimble``: the fingertip thimble's kinematics), ``feedback`` (``feedback``: the
feedback mapping of paper T eqs. 21-24). Imports ``mechanics``, ``lwr4`` and the registry.
"""
