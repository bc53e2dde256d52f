"""The import rules of the package, checked over its import graph (every import statement).

Layers: ``modeling`` derives (CasADi), ``generated`` is its output (importable without
CasADi), ``runtime`` runs the generated functions. So ``generated`` imports neither of the
others, ``modeling`` never imports ``runtime``, and ``runtime`` never imports ``modeling``,
except the command-line entry point, which dispatches ``haptic-codegen codegen`` and
``haptic-codegen check`` to the code generator (:data:`CLI_EXCEPTION`, the one upward import).

Inside ``modeling`` (:data:`MODELING_DIRECTIONS`): ``mechanics`` and ``sympy_reference`` import
no other subpackage; ``devices`` imports ``mechanics`` (and, for the built-in devices of its
consistency suite, ``lwr4`` and ``sympy_reference``); ``dobc`` imports ``mechanics`` and
``devices``; the systems ``pantograph`` (on ``dobc``), ``lwr4`` and ``team`` (on ``lwr4``) import
``mechanics``; ``codegen`` imports ``devices``, ``dobc`` and ``identification`` (user device
packages); ``identification`` (the regressors) imports ``mechanics``, ``pantograph`` and
``devices``. Every
subpackage may import the registry (``modeling/registry.py``) and its composition
(``modeling/composition.py``, the kernels), which import none of them: the registry finds the
systems on disk (every ``export.py``).

Inside ``runtime``: ``core`` imports no other runtime package, ``campaign`` (experiment
campaigns: spec, store, executors) imports only ``core``, ``team`` imports only ``core``,
``device`` (the simulated hardware and closed loop of any generated device) imports ``core``
and ``campaign``, ``pantograph`` imports ``core``, ``campaign`` and ``device``, ``study``
imports ``core``, ``team`` and ``campaign``; ``fault_campaign`` (the command ``haptic-codegen
faults``) imports ``core``, ``device``, ``pantograph`` and ``team``; ``identification`` imports
``core``, ``device`` and ``pantograph``. Inside ``runtime/team``
(:data:`TEAM_DIRECTIONS`): ``plant`` and ``haptics`` import no other team subpackage (but the
feedback chain reads a tick's result), ``control`` imports ``plant``, ``operator`` imports
``haptics``, the team simulation (the modules directly in ``runtime/team``) imports ``plant``
and ``control``, ``experiments`` imports all of them, and the team CLI the experiments;
``rotations`` (a leaf) is shared by all. Runtime code imports its errors from
``runtime.core.errors`` only (one import path per error class). No module imports itself
through a cycle. The size rules: no hand-written module over 450 lines, no package folder with
more than 15 hand-written modules.
"""

from __future__ import annotations

import ast
import re
import textwrap
from pathlib import Path

import pytest

from haptic_codegen.modeling.codegen.driver import REPOSITORY

PACKAGE = "haptic_codegen"
LAYERS = ("modeling", "generated", "runtime")
#: Runtime package -> the runtime packages it may import.
RUNTIME_DIRECTIONS = {"core": set(), "device": {"core", "campaign"},
                      "pantograph": {"core", "campaign", "device"}, "team": {"core"},
                      "study": {"core", "team", "campaign"}, "embedded": set(),
                      "campaign": {"core"},
                      "fault_campaign": {"core", "device", "pantograph", "team"},
                      "passivity": {"core", "device", "pantograph"},
                      "identification": {"core", "device", "pantograph"}}
#: The one upward import: the CLI entry point dispatching to the code generator.
CLI_EXCEPTION = ("haptic_codegen.runtime.cli", "haptic_codegen.modeling.codegen")
#: Modeling subpackage (or the registry) -> the modeling subpackages it may import.
MODELING_DIRECTIONS = {"registry": set(), "composition": set(), "mechanics": set(),
                       "sympy_reference": set(),
                       "devices": {"mechanics", "lwr4", "sympy_reference"},
                       "dobc": {"mechanics", "devices"},
                       "pantograph": {"mechanics", "dobc"}, "lwr4": {"mechanics"},
                       "team": {"mechanics", "lwr4"},
                       "codegen": {"devices", "dobc", "identification"},
                       "identification": {"mechanics", "pantograph", "devices"}}
#: Team subpackage -> the team subpackages it may import ("simulation": the modules directly in
#: runtime/team, being rewritten into one simulation; "rotations": a leaf every one may import;
#: haptics.feedback_chain reads the TickResult of a simulation tick).
TEAM_DIRECTIONS = {"plant": set(), "control": {"plant"}, "haptics": {"simulation"},
                   "operator": {"haptics"}, "simulation": {"plant", "control"},
                   "experiments": {"plant", "control", "haptics", "operator", "simulation"},
                   "cli": {"simulation", "control", "experiments"}, "rotations": set()}
#: The one module of runtime that imports the generated error hierarchy (and re-exports it).
RUNTIME_ERRORS = "haptic_codegen.runtime.core.errors"
GENERATED_ERRORS = "haptic_codegen.generated.exceptions"
MAX_MODULE_LINES = 450
MAX_FOLDER_MODULES = 15


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(REPOSITORY).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join([PACKAGE, *parts])


#: Files larger than this are generated straight-line code (megabytes of arithmetic): only
#: their import statements are parsed (a full parse of the 12 MB of them takes ~25 s).
LARGE_FILE_BYTES = 200_000
_IMPORT_START = re.compile(r"^\s*(import|from)\s+[A-Za-z_.]")


def _import_statements(text: str) -> str:
    """The import statements of a module as source (with their parenthesised continuations).

    Each statement is kept only if it parses on its own (a docstring line that happens to
    start with "from " is dropped).
    """
    statements = []
    lines = iter(text.splitlines())
    for line in lines:
        if not _IMPORT_START.match(line):
            continue
        statement = line
        while statement.count("(") > statement.count(")"):
            statement += "\n" + next(lines, ")")
        statement = textwrap.dedent(statement)
        try:
            ast.parse(statement)
        except SyntaxError:
            continue
        statements.append(statement)
    return "\n".join(statements)


def _import_graph() -> dict[str, set[str]]:
    """Module -> the haptic_codegen modules it imports (anywhere in its body)."""
    graph: dict[str, set[str]] = {}
    for layer in LAYERS:
        for path in sorted((REPOSITORY / layer).rglob("*.py")):
            name = _module_name(path)
            imported: set[str] = set()
            text = path.read_text()
            if len(text) > LARGE_FILE_BYTES:
                text = _import_statements(text)
            for node in ast.walk(ast.parse(text, str(path))):
                if isinstance(node, ast.Import):
                    imported |= {alias.name for alias in node.names}
                elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                    imported.add(node.module)
                    imported |= {f"{node.module}.{alias.name}" for alias in node.names}
            graph[name] = {target for target in imported if target.startswith(PACKAGE + ".")}
    modules = set(graph)
    # "from package import module" names a module; "from module import name" does not.
    return {name: {target for target in targets if target in modules} for name, targets
            in graph.items()}


GRAPH = _import_graph()


def _layer(module: str) -> str:
    return module.split(".")[1]


def _runtime_package(module: str) -> str | None:
    parts = module.split(".")
    return parts[2] if len(parts) > 3 and parts[1] == "runtime" else None


def test_the_graph_covers_the_package() -> None:
    assert len(GRAPH) > 80
    assert "haptic_codegen.runtime.core.errors" in GRAPH["haptic_codegen.runtime.core.validation"]


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_layers_import_downwards_only(module: str) -> None:
    allowed = {"generated": {"generated"}, "modeling": {"modeling", "generated"},
               "runtime": {"runtime", "generated"}}[_layer(module)]
    for target in GRAPH[module]:
        if (module, target[:len(CLI_EXCEPTION[1])]) == CLI_EXCEPTION:
            continue
        assert _layer(target) in allowed, f"{module} imports {target}"


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if _runtime_package(m)))
def test_runtime_packages_keep_their_directions(module: str) -> None:
    package = _runtime_package(module)
    assert package in RUNTIME_DIRECTIONS, f"{package}: add it to RUNTIME_DIRECTIONS"
    for target in GRAPH[module]:
        other = _runtime_package(target)
        if other is None or other == package:
            continue
        assert other in RUNTIME_DIRECTIONS[package], f"{module} imports {target}"


def test_no_import_cycles() -> None:
    """Depth-first search over the graph; a back edge is a cycle (reported with its path)."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(module: str) -> None:
        state[module] = 1
        stack.append(module)
        for target in sorted(GRAPH[module]):
            if state.get(target) == 1:
                cycle = [*stack[stack.index(target):], target]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if target not in state:
                visit(target)
        stack.pop()
        state[module] = 2

    for module in sorted(GRAPH):
        if module not in state:
            visit(module)


def _modeling_package(module: str) -> str | None:
    """``mechanics`` for haptic_codegen.modeling.mechanics.linalg, ``registry`` for the registry."""
    parts = module.split(".")
    if parts[1] != "modeling" or len(parts) < 3:
        return None
    return parts[2]


def _team_package(module: str) -> str | None:
    """The runtime/team subpackage of a module (``simulation`` for one directly in team/)."""
    parts = module.split(".")
    if parts[1:3] != ["runtime", "team"] or len(parts) < 4:
        return None
    if len(parts) > 4 or parts[3] in ("cli", "rotations"):
        return parts[3]
    return "simulation"


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if _modeling_package(m)))
def test_modeling_packages_keep_their_directions(module: str) -> None:
    package = _modeling_package(module)
    assert package in MODELING_DIRECTIONS, f"{package}: add it to MODELING_DIRECTIONS"
    for target in GRAPH[module]:
        other = _modeling_package(target)
        if other is None or other in (package, "registry", "composition"):
            continue
        assert other in MODELING_DIRECTIONS[package], f"{module} imports {target}"


@pytest.mark.parametrize("module", sorted(m for m in GRAPH if _team_package(m)))
def test_team_packages_keep_their_directions(module: str) -> None:
    package = _team_package(module)
    assert package in TEAM_DIRECTIONS, f"{package}: add it to TEAM_DIRECTIONS"
    for target in GRAPH[module]:
        other = _team_package(target)
        if other is None or other in (package, "rotations"):
            continue
        assert other in TEAM_DIRECTIONS[package], f"{module} imports {target}"


def test_runtime_imports_its_errors_from_one_module() -> None:
    offenders = [module for module in sorted(GRAPH) if _layer(module) == "runtime"
                 and module != RUNTIME_ERRORS and GENERATED_ERRORS in GRAPH[module]]
    assert offenders == [], f"import the errors from {RUNTIME_ERRORS}: {offenders}"


def test_the_registry_finds_every_system_package() -> None:
    from haptic_codegen.modeling import registry

    systems = registry.systems()
    builders = {exported.name: registry._BUILDERS[exported.name].__module__
                for exported in systems}
    assert sorted(set(builders.values())) == sorted(registry.export_modules())
    assert all(module.endswith(".export") for module in builders.values())


def _hand_written(folder: str) -> list[Path]:
    return [path for path in sorted((REPOSITORY / folder).rglob("*.py"))
            if "__pycache__" not in path.parts]


def test_no_hand_written_module_is_too_long() -> None:
    long = {path.relative_to(REPOSITORY).as_posix(): length
            for folder in ("modeling", "runtime") for path in _hand_written(folder)
            if (length := len(path.read_text().splitlines())) > MAX_MODULE_LINES}
    assert long == {}, f"split along concept lines (<= {MAX_MODULE_LINES} lines): {long}"


def test_no_package_folder_holds_too_many_modules() -> None:
    counts: dict[str, int] = {}
    for folder in ("modeling", "runtime"):
        for path in _hand_written(folder):
            if path.name not in ("__init__.py", "__main__.py"):
                key = path.parent.relative_to(REPOSITORY).as_posix()
                counts[key] = counts.get(key, 0) + 1
    large = {key: count for key, count in counts.items() if count > MAX_FOLDER_MODULES}
    assert large == {}, f"group into subpackages (<= {MAX_FOLDER_MODULES} modules): {large}"
