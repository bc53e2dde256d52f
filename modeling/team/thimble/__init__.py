"""The system ``thimble``: the wearable 3-DoF fingertip thimble (docs/models.md#operator).

``kinematics`` (Fig. 6 of paper T), ``export``.
"""
