"""The Pantograph's simulated hardware and its supervision (paper P section IV-A).

See docs/hardware.md#pantograph: the drive chain of each joint (DAC, current amplifier,
motor) and the encoders (:mod:`.drive`), the Nano17 force sensor (:mod:`.force_sensor`), the
operator's hand and its trajectories (:mod:`.hand`), and the safety supervisor with the
workspace guard and the velocity brake (:mod:`.safety`).
"""
