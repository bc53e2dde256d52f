"""The simulated user study of paper T (SPEC 2.5): measures, statistics, study runner."""
