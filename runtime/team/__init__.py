"""Runtime of the robot-team teleoperation: allocator, operator side, arms, experiments.

See docs/models.md#team.
"""
