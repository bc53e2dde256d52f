"""A self-contained Python package of one user device: ``haptic-codegen codegen --out DIR``.

``write_package(model, DIR)`` writes ``DIR/<name>/``::

    <name>/__init__.py          generated Python (``import <name>``), no CasADi
    <name>/native/__init__.py   the compiled form (``import <name>.native``), same functions
    <name>/native/_<name>.c     its CPython extension source; the built ``_<name>*.so``
    <name>/c/<name>{,_api}.{c,h} the CasADi kernels and the C call API ``hc_<name>_<quantity>``
    <name>/MANIFEST.json        graph hashes, per-file SHA-256 digests, stamp, the description
    <name>/exceptions.py, _arguments.py, native/_support.py   support code, see below
    <name>/layouts.py, _layout.py   with ``dobc=True``: the DOBC ticks' state and gains layouts

With ``dobc=True`` (CLI ``--dobc``) the package also has the fused DOBC control ticks
``control_tick`` and ``control_tick_<law>_<observer>`` of
:mod:`haptic_codegen.modeling.dobc.device` (docs/models.md#dobc) and the simulated plant and
closed loop of :mod:`haptic_codegen.modeling.dobc.device_simulation`
(``haptic-codegen device simulate``).

Support code: the package carries copies of ``haptic_codegen.generated.exceptions``,
``._arguments`` and ``.native._support`` (the templates ``make codegen`` writes them from,
:mod:`haptic_codegen.modeling.codegen.support`), with their imports pointed at ``<name>``, instead
of importing the installed ``haptic_codegen``. Reason: the folder is meant to be copied to the
machine that runs the device (a lab PC with numpy only), and its extension must be checked
against *its own* ``MANIFEST.json``, not the toolkit's. Consequence: its typed errors are
``<name>.exceptions.*``, classes of the same names and messages as the toolkit's but not the
same objects.

The extension is compiled by setuptools' ``build_ext`` in a subprocess
(:mod:`haptic_codegen.modeling.codegen.package_build`), with the strict flags of ``setup.py``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import subprocess
import sys
from pathlib import Path

from haptic_codegen.generated.exceptions import CodegenError, ConfigurationError
from haptic_codegen.modeling.codegen.c_emitter import SUPPORT_FILES, emit_c_sources
from haptic_codegen.modeling.codegen.driver import CASADI_VERSION, _system_manifest
from haptic_codegen.modeling.codegen.layout_emitter import emit_layouts_module
from haptic_codegen.modeling.codegen.native_emitter import (
    emit_extension_source,
    emit_native_module,
)
from haptic_codegen.modeling.codegen.python_emitter import emit_python_module
from haptic_codegen.modeling.codegen.support import TEMPLATES
from haptic_codegen.modeling.devices.model import DeviceModel, device_export
from haptic_codegen.modeling.dobc.device import with_dobc, with_estimator
from haptic_codegen.modeling.dobc.device_simulation import simulated, with_simulation
from haptic_codegen.modeling.registry import CODEGEN_OPTIONS

__all__ = ["build_extension", "check_package_name", "package_files", "write_package"]

_TOOLKIT = "haptic_codegen.generated"
_SUPPORT = {"exceptions.py": "exceptions.py", "_arguments.py": "_arguments.py",
            "native/_support.py": "native/_support.py"}
_LAYOUT_SUPPORT = "_layout.py"
# Appended to the copied loader: its advice is about a device package, not the toolkit.
_LOADER_ADVICE = '''
# A device package is rebuilt by the command that wrote it (the copied advice is the toolkit's).
_REBUILD = ("rebuild the package: rerun `haptic-codegen codegen ...` with the same --out "
            "(it recompiles the extension)")
_REGENERATE = "regenerate the package with `haptic-codegen codegen ...`"
'''


def _support_copy(relative: str, name: str) -> str:
    text = TEMPLATES[relative]  # the text make codegen writes into generated/, headerless
    text = text.replace(f"{_TOOLKIT}.", f"{name}.").replace(f'"{_TOOLKIT}"', f'"{name}"')
    header = (f'# Copied by haptic-codegen from {_TOOLKIT}.{relative[:-3].replace("/", ".")}, '
              f"imports pointed at the package '{name}'.\n")
    if relative == "native/_support.py":
        text += _LOADER_ADVICE
    return header + text


def _layouts_module(system_layouts: str, name: str) -> str:
    """``generated/layouts.py``'s text for one device package, imports pointed at it."""
    return (system_layouts.replace(f"{_TOOLKIT}.", f"{name}.")
            .replace("``make codegen``", "``haptic-codegen codegen``")
            .replace("``PANTOGRAPH_", f"``{name.upper()}_"))


def package_files(model: DeviceModel, out: Path, dobc: bool = False,
                  estimator: bool = False, identification: bool = False) -> dict[Path, str]:
    """Every file of the package ``out/<name>/`` and its text (the extension not built).

    Args:
        model: The device.
        out: Folder that receives ``<name>/``.
        dobc: Add the DOBC control ticks and their layouts (needs m = n task axes).
        estimator: Add the EKF estimator ticks and their layouts (docs/models.md#estimator;
            needs m = n task axes).
        identification: Add the regressors and base parameters (docs/identification.md;
            needs a rigid-body tree).

    Raises:
        ConfigurationError: ``dobc`` with a device whose task axes are not as many as its
            joints.
    """
    name = model.name
    system = device_export(model)
    simulation = dobc and simulated(model)
    if dobc:
        system = with_dobc(system, model)
    if simulation:
        system = with_simulation(system, model)
    if estimator:
        system = with_estimator(system, model)
    if identification:
        from haptic_codegen.modeling.identification.device import with_identification

        system = with_identification(system, model)
    stamp, entry = _system_manifest(system)
    compiled = {f"c/{file}": text for file, text in emit_c_sources(system, stamp).items()}
    compiled[f"native/_{name}.c"] = emit_extension_source(system, package=name)
    compiled.update({f"c/{file}": text for file, text in SUPPORT_FILES.items()})
    entry["sources"] = {file: hashlib.sha256(text.encode()).hexdigest()
                        for file, text in sorted(compiled.items())}
    manifest = {
        "generator": "haptic-codegen (haptic_codegen.modeling.codegen.package)",
        "casadi_version": CASADI_VERSION,
        "codegen_options": CODEGEN_OPTIONS,
        "systems": {name: entry},
        "device": {"joint_names": list(model.joint_names), "task_axes": list(model.task_axes),
                   "source": model.source, "dobc": dobc, "estimator": estimator,
                   "simulation": simulation, "identification": identification},
    }
    root = out / name
    files = {root / file: text for file, text in compiled.items()}
    files[root / "__init__.py"] = emit_python_module(system, package=name,
                                                     native_module=f"{name}.native")
    files[root / "native" / "__init__.py"] = emit_native_module(
        system, stamp, package=name, python_module=name, c_folder=f"{name}/c")
    for relative in _SUPPORT:
        files[root / relative] = _support_copy(relative, name)
    if system.layouts:
        files[root / _LAYOUT_SUPPORT] = _support_copy(_LAYOUT_SUPPORT, name)
        files[root / "layouts.py"] = _layouts_module(emit_layouts_module([system]), name)
    files[root / "py.typed"] = ""
    files[root / "MANIFEST.json"] = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    return files


def build_extension(root: Path) -> None:
    """Compile ``root/native/_<name>.c`` with its kernels in place (a subprocess).

    Raises:
        CodegenError: the compiler failed; its output is in the message.
    """
    command = [sys.executable, "-m", "haptic_codegen.modeling.codegen.package_build",
               str(root)]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise CodegenError(f"compiling the extension of {root} failed:\n{done.stdout}\n"
                           f"{done.stderr}")


def check_package_name(name: str, out: Path) -> None:
    """Refuse a package name that ``import <name>`` would resolve to another module.

    A module of the standard library (``sys.stdlib_module_names``, installed or not) or any
    top-level module importable here (``importlib.util.find_spec``) wins over, or is hidden
    by, the generated package. Not refused: an earlier package written to ``out/<name>``, and
    a namespace package made of plain folders outside ``site-packages`` (e.g. a folder of the
    current directory with the device's meshes, which a regular package wins over). An
    installed namespace package or one served by an import hook (an editable install, such as
    ``haptic_codegen``'s own) is refused.

    Raises:
        ConfigurationError: field ``--name``, naming the module it would shadow.
    """
    if name in sys.stdlib_module_names:
        found = f"the standard library's module '{name}'"
    else:
        try:
            spec = importlib.util.find_spec(name)
        except (ImportError, ValueError):  # a broken or half-imported module: not ours either
            spec = None
        if spec is None:
            return
        if spec.origin is None:  # a namespace package: refused if installed
            locations = list(spec.submodule_search_locations or [])
            installed = [location for location in locations if not Path(location).is_dir()
                         or {"site-packages", "dist-packages"} & set(Path(location).parts)]
            if not installed:
                return
            found = f"the installed package '{name}' ({installed[0]})"
        elif Path(spec.origin).resolve().parent == (out / name).resolve():
            return
        else:
            found = f"the module '{name}' importable from {spec.origin}"
    raise ConfigurationError("--name", name, f"a package name no other module has: '{name}' "
                             f"would shadow {found} (`import {name}` would load that, never "
                             f"the generated package); choose another name, e.g. "
                             f"'{name}_device'")


def write_package(model: DeviceModel, out: Path, build: bool = True,
                  dobc: bool = False, estimator: bool = False,
                  identification: bool = False) -> Path:
    """Write (and by default compile) the package ``out/<name>/``; return its folder.

    Files whose text is unchanged are not rewritten, so a rerun recompiles nothing when the
    model did not change. ``dobc`` adds the DOBC control ticks, ``estimator`` the EKF
    estimator ticks, ``identification`` the regressors (see :func:`package_files`).

    Raises:
        ConfigurationError: a name that shadows another module (:func:`check_package_name`).
    """
    check_package_name(model.name, out)
    files = package_files(model, out, dobc, estimator, identification)
    for path, text in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.exists() or path.read_text() != text:
            path.write_text(text)
    root = out / model.name
    if build:
        build_extension(root)
    return root
