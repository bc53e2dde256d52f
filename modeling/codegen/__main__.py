"""``python -m modeling.codegen``: see :mod:`modeling.codegen.driver`."""

from modeling.codegen.driver import main

main()
