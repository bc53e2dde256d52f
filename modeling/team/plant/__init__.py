"""The system ``team_plant``: N LWR 4+ arms, box, pads and table (docs/models.md#team-plant).

``step`` (one plant step as one SX graph), ``layouts`` (state, parameters), ``export``.
"""
