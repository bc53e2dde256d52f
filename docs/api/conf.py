"""Sphinx configuration of the API reference, built by ``make docs`` into build/docs/html."""

from __future__ import annotations

import re
import sys
import types
from pathlib import Path

from sphinx.application import Sphinx

ROOT = Path(__file__).resolve().parents[2]

# ``python -m`` entry points run their command when imported; autosummary's scan of a
# package's submodules imports them, so each is replaced by an empty module first.
for _entry in sorted(path for folder in ("modeling", "generated", "runtime")
                     for path in (ROOT / folder).rglob("__main__.py")):
    _name = ".".join(("haptic_codegen", *_entry.relative_to(ROOT).with_suffix("").parts))
    sys.modules.setdefault(_name, types.ModuleType(_name))

project = "haptic-codegen"
author = "haptic-codegen maintainers"
copyright = "haptic-codegen maintainers"

extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary", "sphinx.ext.napoleon"]

# The Google-style docstrings of the whole package (ruff's pydocstyle convention "google").
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_rtype = False
napoleon_attr_annotations = True
napoleon_use_ivar = True  # the Attributes: sections as fields (autodoc documents the members)

autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": True,
                           "member-order": "bysource"}
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autoclass_content = "class"

# The generated straight-line Python twins (generated/<system>.py, up to ~160k lines each)
# have the names, signatures and docstrings of the compiled forms
# (haptic_codegen.generated.native.<system>), which the reference documents instead; the
# compiled extensions themselves and ``__main__`` modules are left out. Every other module
# documents what it defines (not what it re-exports), so each object has one home.
SYSTEMS = sorted(path.stem[1:] for path in (ROOT / "generated" / "native").glob("_*.c"))
EXTENSIONS = [*SYSTEMS, "thimble_qp"]
autosummary_context = {
    "skipped_modules": [*(f"haptic_codegen.generated.{name}" for name in SYSTEMS),
                        *(f"haptic_codegen.generated.native._{name}" for name in EXTENSIONS)],
    # Their functions live in the extension: documented from the binding's __all__.
    "bindings": [f"haptic_codegen.generated.native.{name}" for name in SYSTEMS],
}

templates_path = ["_templates"]
exclude_patterns = ["_build", "README.md"]
html_theme = "alabaster"
html_static_path: list[str] = []
html_title = "haptic-codegen API reference"


_CODE = re.compile(r"(``.*?``)")


def _escape_bars(app: Sphinx, what: str, name: str, obj: object, options: object,
                 lines: list[str]) -> None:
    """Docstrings write norms as |x| (plain text): not reST substitutions."""
    for index, line in enumerate(lines):
        if "|" in line:
            parts = _CODE.split(line)
            lines[index] = "".join(part if part.startswith("``") else part.replace("|", r"\|")
                                   for part in parts)


def setup(app: Sphinx) -> None:
    """Escape the docstrings' bars before napoleon reads them."""
    app.connect("autodoc-process-docstring", _escape_bars, priority=100)
