"""The simulated plant of the robot team in numpy: one LWR 4+ arm, the grasped box.

``arm`` (kinematics and rigid-body dynamics of one arm in the world), ``grasped_object`` (the
box on compliant frictional patch contacts). Imports no other team subpackage (only the shared
``rotations``). The generated plant step is ``generated_plant`` (one level up).
"""
