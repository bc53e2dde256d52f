"""Thin runtime: observers, controllers, allocator, simulated hardware, experiments, CLI.

Hot paths call the generated functions (``haptic_codegen.generated.native``), never CasADi graphs.
"""
