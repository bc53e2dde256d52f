"""Code generation: the C, Python and native-binding emitters and the ``make codegen`` driver."""

from haptic_codegen.modeling.codegen.driver import generate, generated_files, main

__all__ = ["generate", "generated_files", "main"]
