"""Lint check: mypy, under ``make lint``'s configuration, sees across modules.

``haptic_codegen.*`` exists only through setup.py's package-dir mapping, which mypy cannot
see; ``make lint`` checks the folders through a link tree under ``build/typecheck``
(pyproject.toml ``[tool.mypy]``, docs/architecture.md). Should an import stop resolving to its
file, mypy types it ``Any`` and a wrong call passes silently: this test runs mypy on a small
snippet with wrong-typed calls into ``haptic_codegen`` and requires an error for each, and on
a correct snippet that it must accept (so the errors are about the types, not a missing import).
"""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from haptic_codegen.modeling.codegen.driver import REPOSITORY

pytestmark = pytest.mark.lint

WRONG = '''\
import numpy as np

from haptic_codegen.generated.exceptions import InputShapeError
from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.core.validation import require_int

require_int("count", 3, "1", 10)
frozen: str = snapshot(np.zeros(3))
error = InputShapeError("f", "x", (3,), 3)
'''

RIGHT = '''\
import numpy as np

from haptic_codegen.generated.exceptions import InputShapeError
from haptic_codegen.runtime.core.arrays import snapshot
from haptic_codegen.runtime.core.validation import require_int

require_int("count", 3, 1, 10)
frozen: np.ndarray = snapshot(np.zeros(3))
error = InputShapeError("f", "x", (3,), (4,))
'''


@pytest.mark.skipif(importlib.util.find_spec("mypy") is None or shutil.which("make") is None,
                    reason="needs mypy (the dev extra) and make")
def test_mypy_reports_wrong_typed_calls_into_the_package(tmp_path: Path) -> None:
    subprocess.run(["make", "--no-print-directory", "-s", "typecheck-tree"], cwd=REPOSITORY,
                   check=True)
    (tmp_path / "wrong_calls.py").write_text(WRONG)
    (tmp_path / "right_calls.py").write_text(RIGHT)
    completed = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(REPOSITORY / "pyproject.toml"),
         "--cache-dir", str(REPOSITORY / "build" / "typecheck-test-cache"),
         "wrong_calls.py", "right_calls.py"],
        cwd=tmp_path, capture_output=True, text=True, timeout=300)
    output = completed.stdout + completed.stderr
    assert completed.returncode == 1, output
    errors = [line for line in output.splitlines() if ": error:" in line]
    assert all(line.startswith("wrong_calls.py:") for line in errors), output
    assert 'wrong_calls.py:7: error: Argument 3 to "require_int" has incompatible type "str"; ' \
           'expected "int"  [arg-type]' in output
    assert 'wrong_calls.py:8: error: Incompatible types in assignment' in output
    assert 'wrong_calls.py:9: error: Argument 4 to "InputShapeError" has incompatible type ' \
           '"int"' in output
    assert len(errors) == 3, output
