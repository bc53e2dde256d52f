"""Templates of the package modules of ``generated/``: ``__init__.py``, ``native/__init__.py``."""

from __future__ import annotations

__all__ = ["GENERATED_INIT", "NATIVE_INIT"]

GENERATED_INIT = r'''
"""Output of ``make codegen``: generated Python, generated C, manifest, compiled extensions.

Generated Python in ``haptic_codegen.generated.<system>``, C in ``generated/c``, the compiled
extensions in ``haptic_codegen.generated.native.<system>``, source digests and stamps in
``MANIFEST.json``.

Support modules (emitted from templates in ``modeling/codegen/support/`` like the rest):
``exceptions``, ``_layout``, ``_arguments`` and ``native._support``.
Importing this package imports neither CasADi nor any system.
"""
'''[1:]

NATIVE_INIT = r'''
"""Compiled form of the generated C: ``from haptic_codegen.generated.native import pantograph``.

Each submodule has the names and signatures of the generated Python module of the same
name and calls a CPython extension compiled at install time from ``generated/c`` (no build
step at import, no CasADi). The extension carries the SHA-256 of the sources it was built
from; importing one that differs from ``MANIFEST.json`` raises ``StaleBuildError``.
"""
'''[1:]
