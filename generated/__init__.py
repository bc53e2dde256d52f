"""Output of ``make codegen``: generated Python, generated C, manifest, native bindings.

Generated Python in ``generated.<system>``, C in ``generated/c``, bindings of the compiled C
in ``generated.native.<system>``, stamps in ``generated/MANIFEST.json``.

Hand-written support modules: ``exceptions``, ``_arguments`` and ``native._loader`` /
``native.build``. Importing this package imports neither CasADi nor any system.
"""
