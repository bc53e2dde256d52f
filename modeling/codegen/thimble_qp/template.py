r"""C text of ``_thimble_qp.c``, the CPython extension around OSQP's generated solver.

Written by :mod:`.files` into ``generated/thimble_qp/`` (``{prefix}`` is the symbol
prefix of OSQP's workspace, ``{{``/``}}`` follow ``str.format``). The extension does the whole
allocation of docs/models.md#allocator in C: argument checks, the geometry-dependent Hessian
(refactorised only when the geometry changes), the closed-form shortcut, OSQP's embedded ADMM,
an exact polishing step (OSQP's own polishing is not part of its embedded code), the limit
check and the scaled fallback.
"""

from __future__ import annotations

from haptic_codegen.modeling.codegen.thimble_qp.call import CALL
from haptic_codegen.modeling.codegen.thimble_qp.polish import POLISH
from haptic_codegen.modeling.codegen.thimble_qp.state import STATE

__all__ = ["MODULE"]

#: The whole extension source: state and geometry, polishing, the call.
MODULE = STATE + POLISH + CALL
