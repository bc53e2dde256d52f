"""Runtime of the robot-team teleoperation (SPEC 2): allocator, operator side, arms, experiments."""
