"""Paper T's experiments on the simulated team, with and without the operator.

``autonomous`` (experiments (i)-(iii) without the operator, section V-B, and a slip test),
``three_arm`` (an N = 3 cooperative carry), ``teleoperation`` (the loop closed through the
operator, the team and the thimbles), ``pick_and_place`` (experiment (iv)), ``study_trial`` (one
trial of the user study). Imports every other team subpackage and the team simulation.
"""
