"""What of the Pantograph's simulated hardware is its own (paper P section IV-A).

The generic parts (encoders, DAC, amplifier, motor, force sensor, hand, safety) are in
:mod:`haptic_codegen.runtime.device.hardware`; here: the rigid-hand plant on the Pantograph's
own kinematics (:mod:`.rigid_hand`) and the hardware description its estimator takes
(:mod:`.description`).
"""
