"""Output of ``make codegen``: generated Python, generated C, manifest, compiled extensions.

Generated Python in ``haptic_codegen.generated.<system>``, C in ``generated/c``, the compiled
extensions in ``haptic_codegen.generated.native.<system>``, source digests and stamps in
``MANIFEST.json``.

Hand-written support modules: ``exceptions``, ``_arguments`` and ``native._support``.
Importing this package imports neither CasADi nor any system.
"""
