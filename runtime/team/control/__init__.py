"""The controllers of the robot team in numpy, and the arms that carry them.

``impedance`` (the cooperative and relative subtask impedances, paper T eq. 15),
``resolved_rate_ik`` (each arm's reference joint vector), ``joint_servo`` (the KUKA's joint
position control), ``wrench_estimator`` (the flange wrench from the joint-torque sensors),
``arms`` (the team's arms: their layout and the parts of one arm). Imports ``plant``.
"""
