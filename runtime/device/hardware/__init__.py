"""The simulated hardware of a haptic device and its supervision (docs/hardware.md).

Per joint: the encoder and the drive chain (DAC, current amplifier, motor) of :mod:`.drive`;
the stiff force-sensor clamp (:mod:`.force_sensor`); the operator's hand and its trajectories
(:mod:`.hand`); the safety supervisor with the workspace guard and the velocity brake
(:mod:`.safety`). The defaults are the Pantograph's parts (paper P section IV-A); a device
description's ``[hardware.<joint>]`` tables set them per joint.
"""
