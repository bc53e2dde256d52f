"""Native bindings of the generated C: ``from generated.native import pantograph``.

Each submodule has the names and signatures of the generated Python module of the same
name, runs the compiled C through ctypes with preallocated buffers, and does not import
CasADi. Build the libraries with ``make install``.
"""
