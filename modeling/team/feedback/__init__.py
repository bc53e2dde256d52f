"""The system ``feedback``: the feedback mapping of paper T eqs. 21-24 for two fingertips.

``mapping`` (one CasADi graph), ``export``.
"""
