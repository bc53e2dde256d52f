"""Fault campaigns: every fault kind injected at several magnitudes (``haptic-codegen faults``).

Each row says what the safety layer did. The package imports ``core``, ``pantograph`` and
``team``; nothing imports it but the command line.
"""
