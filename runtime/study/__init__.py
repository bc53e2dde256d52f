"""The simulated user study of paper T: measures, statistics, study runner.

See docs/experiments.md#paper-t.
"""
