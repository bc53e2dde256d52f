"""The operator side of the teleoperation: the simulated human, the motion capture, the command.

``human`` (the simulated operator of paper T's pick-and-place), ``mocap`` (the marker-based
motion capture; ``dropout``: its hold-then-stop policy), ``command_mapping`` (tracked fingertips
-> subtask velocity references, paper T eqs. 16-20). Imports ``haptics`` (the feedback the
operator feels, the virtual object).
"""
