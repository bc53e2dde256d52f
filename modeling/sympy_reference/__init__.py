"""Independent sympy/mpmath derivations used by the tests to cross-check the CasADi models."""
