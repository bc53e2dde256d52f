"""Output of ``make codegen``: generated Python (``generated.<system>``), generated C
(``generated/c``), the manifest, and the native bindings (``generated.native.<system>``).

Hand-written support modules: ``exceptions``, ``_arguments`` and ``native._loader`` /
``native.build``. Importing this package imports neither CasADi nor any system.
"""
