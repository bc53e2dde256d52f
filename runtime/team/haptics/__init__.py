"""The haptic side of the teleoperation: team wrenches -> forces and poses on the thimbles.

``feedback_mapping`` (paper T eqs. 21-24; ``feedback_native``: the same as one generated call),
``virtual_object`` (the object the mappings share, from the tracked points), ``allocator``
(the QP-based thimble-force allocator; ``qp_backends``: OSQP direct and qpsolvers;
``qp_native``: OSQP's generated embedded solver), ``force_limits`` (the thimbles' limits and
the safe fallback), ``thimble`` (the wearable 3-DoF thimble: servos, cables, pad),
``platform_pose`` (its push direction and range), ``fsr`` (the contact sensor under the pad),
``wireless_link`` (master -> thimble), ``feedback_chain`` (the whole chain, closed in the
teleoperation loop). Imports no other team subpackage.
"""
