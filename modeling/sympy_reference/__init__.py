"""Independent sympy/mpmath reference derivations used by the tests to cross-check the CasADi models."""
