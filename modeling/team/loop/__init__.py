"""The system ``team_loop``: the team's fused 1 kHz control tick and its closed loop.

``tick`` (the SX graphs), ``layouts`` (controller state, gains), ``export``.
"""
