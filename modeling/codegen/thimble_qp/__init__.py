"""The thimble-force allocator's QP as generated C: OSQP's embedded solver and its extension.

``files`` (what ``make codegen`` writes into ``generated/thimble_qp/``), ``template`` (the C text
of the extension ``_thimble_qp.c``, assembled from ``state``, ``polish`` and ``call``).
"""
