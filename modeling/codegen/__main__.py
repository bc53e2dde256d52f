"""``python -m haptic_codegen.modeling.codegen``: see :mod:`.driver`."""

from haptic_codegen.modeling.codegen.driver import main

main()
