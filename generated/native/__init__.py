"""Compiled form of the generated C: ``from haptic_codegen.generated.native import pantograph``.

Each submodule has the names and signatures of the generated Python module of the same
name and calls a CPython extension compiled at install time from ``generated/c`` (no build
step at import, no CasADi). The extension carries the SHA-256 of the sources it was built
from; importing one that differs from ``MANIFEST.json`` raises ``StaleBuildError``.
"""
