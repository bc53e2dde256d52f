"""``haptic-codegen codegen`` and ``haptic-codegen check``: a user device, end to end.

    haptic-codegen codegen --urdf PATH --tip LINK --name NAME --out DIR [--mimic independent]
    haptic-codegen codegen --model module:function --out DIR   (function() -> DeviceModel)
    haptic-codegen codegen --description FILE.toml --out DIR [--name NAME]   (docs/descriptions.md)
    ... [--dobc]   (also the fused DOBC control ticks, docs/models.md#dobc)
    ... [--estimator]   (also the EKF estimator ticks, docs/models.md#estimator)
    ... [--identification]   (also the regressors, docs/identification.md#user-devices)
    haptic-codegen check NAME|DIR [--no-sympy]

``codegen`` writes and compiles the package ``DIR/NAME/`` (see
:mod:`haptic_codegen.modeling.codegen.package`); ``check`` runs the consistency suite
(:mod:`haptic_codegen.modeling.devices.consistency`) on a package folder or a built-in device
(``lwr4``). Bad arguments print ``--flag: message`` and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from haptic_codegen.generated.exceptions import ConfigurationError, HapticCodegenError

__all__ = ["add_check_arguments", "add_codegen_arguments", "check_main", "codegen_main"]


class UsageError(Exception):
    """A bad command-line value: printed as ``flag: message``, exit status 2."""

    def __init__(self, flag: str, message: str) -> None:
        super().__init__(f"{flag}: {message}")


def add_codegen_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``haptic-codegen codegen``."""
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--urdf", type=Path, help="URDF file of the device")
    source.add_argument("--model", help="module:function returning a DeviceModel "
                        "(the module is imported with the current folder on sys.path)")
    source.add_argument("--description", type=Path, help="device description file (TOML, "
                        "docs/descriptions.md): closed chains, hardware, workspace")
    parser.add_argument("--tip", help="tip link of the URDF (where J and the task inertia act)")
    parser.add_argument("--name", help="package name (required with --urdf; with "
                        "--description the file's [device] name by default)")
    parser.add_argument("--out", type=Path, required=True, help="folder that receives NAME/")
    parser.add_argument("--mimic", choices=("refuse", "independent"), default="refuse",
                        help="URDF mimic joints: refuse (default) or independent coordinates")
    parser.add_argument("--task-axes", help="task axes among x y z (translational) and rx ry "
                        "rz (rotational), e.g. xy, xyz or xyzrxryrz; at most as many as "
                        "joints (default: the translational axes the tip moves along)")
    parser.add_argument("--no-build", action="store_true", help="write the sources only")
    parser.add_argument("--dobc", action="store_true", help="also generate the fused DOBC "
                        "control ticks control_tick[_<law>_<observer>] and their layouts "
                        "(task axes: at most as many as joints, docs/models.md#rotational-and-"
                        "redundant-task-spaces)")
    parser.add_argument("--estimator", action="store_true", help="also generate the fused "
                        "EKF estimator ticks estimator_tick_<law>_<force_model> and their "
                        "layouts (docs/models.md#estimator; task axes: at most as many as joints)")
    parser.add_argument("--identification", action="store_true", help="also generate the "
                        "identification regressors and base parameters (docs/identification.md; "
                        "a DH, URDF or tree device)")


def add_check_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``haptic-codegen check``."""
    parser.add_argument("target", help="a package folder written by codegen, or a built-in "
                        "device name (lwr4)")
    parser.add_argument("--no-sympy", action="store_true",
                        help="skip the sympy cross-derivation (minutes for n >= 6)")


def _model(arguments: argparse.Namespace) -> object:
    from haptic_codegen.modeling.devices.model import (
        DeviceModel,
        device_from_urdf,
        parse_task_axes,
    )

    try:
        axes = parse_task_axes(arguments.task_axes) if arguments.task_axes else None
    except ConfigurationError as error:
        raise UsageError("--task-axes", str(error)) from error
    if arguments.urdf is not None:
        if not arguments.tip:
            raise UsageError("--tip", "the tip link is required with --urdf")
        if not arguments.name:
            raise UsageError("--name", "the package name is required with --urdf")
        _check_name(arguments.name, arguments.out)
        if not arguments.urdf.is_file():
            raise UsageError("--urdf", f"{arguments.urdf} is not a file")
        try:
            return device_from_urdf(arguments.name, arguments.urdf, arguments.tip,
                                    arguments.mimic, axes)
        except HapticCodegenError as error:
            flag = str(getattr(error, "field", ""))
            flag = "--task-axes" if flag == "task_axes" else flag
            raise UsageError(flag if flag.startswith("--") else "--urdf", str(error)) from error
    if getattr(arguments, "description", None) is not None:
        return _described(arguments)
    module_name, _, function_name = arguments.model.partition(":")
    if not module_name or not function_name:
        raise UsageError("--model", f"{arguments.model!r}: expected module:function")
    sys.path.insert(0, str(Path.cwd()))
    try:
        function = getattr(importlib.import_module(module_name), function_name)
    except (ImportError, AttributeError) as error:
        raise UsageError("--model", f"cannot load {arguments.model} ({error})") from error
    if not callable(function):
        raise UsageError("--model", f"{arguments.model} is not a function; expected "
                         "module:function with function() -> DeviceModel")
    try:
        model = function()
    except HapticCodegenError as error:
        raise UsageError("--model", str(error)) from error
    if not isinstance(model, DeviceModel):
        raise UsageError("--model", f"{arguments.model}() returned {type(model).__name__}, "
                         "expected a haptic_codegen.modeling.devices.model.DeviceModel")
    if arguments.name and arguments.name != model.name:
        raise UsageError("--name", f"{arguments.name!r} differs from the model's name "
                         f"{model.name!r}; omit --name or rename the model")
    _check_name(model.name, arguments.out)
    return model


def _described(arguments: argparse.Namespace) -> object:
    """The model of ``--description FILE``; every refusal is ``--description: FILE:LINE: ...``."""
    from haptic_codegen.modeling.devices.described import device_from_description
    from haptic_codegen.modeling.devices.description import load_description

    if arguments.tip or arguments.mimic != "refuse" or arguments.task_axes:
        raise UsageError("--description", "--tip, --mimic and --task-axes belong to the "
                         "description file ([device] tip, task_axes), not the command line")
    path = arguments.description
    if not path.is_file():
        raise UsageError("--description", f"{path} is not a file")
    try:
        name = arguments.name or load_description(path).name
        _check_name(name, arguments.out)
        return device_from_description(path, name=name)
    except HapticCodegenError as error:
        raise UsageError("--description", str(error)) from error


def _check_name(name: str, out: Path) -> None:
    """The package name's rules, before anything is read or written (``--name: ...``)."""
    from haptic_codegen.modeling.codegen.package import check_package_name
    from haptic_codegen.modeling.devices.model import check_name

    try:
        check_package_name(check_name(name), out)
    except ConfigurationError as error:
        raise UsageError("--name", str(error)) from error


def codegen_main(arguments: argparse.Namespace) -> int:
    """Write (and compile) the package; print its folder."""
    from haptic_codegen.modeling.codegen.package import write_package

    try:
        model = _model(arguments)
        try:
            root = write_package(model, arguments.out,  # type: ignore[arg-type]
                                 build=not arguments.no_build, dobc=arguments.dobc,
                                 estimator=getattr(arguments, "estimator", False),
                                 identification=getattr(arguments, "identification", False))
        except ConfigurationError as error:
            if error.field == "identification":
                raise UsageError("--identification", str(error)) from error
            if error.field != "task_axes":
                raise
            estimator = getattr(arguments, "estimator", False) and (
                not arguments.dobc or "--estimator" in str(error))
            raise UsageError("--estimator" if estimator else "--dobc", str(error)) from error
    except UsageError as error:
        print(error, file=sys.stderr)
        return 2
    except HapticCodegenError as error:
        print(f"--out: {error}", file=sys.stderr)
        return 2
    print(f"wrote {root} (import {root.name} / {root.name}.native with {root.parent} on "
          f"sys.path)")
    return 0


def check_main(arguments: argparse.Namespace) -> int:
    """Run the consistency suite; print one line per check; 1 if any fails."""
    from haptic_codegen.modeling.devices import consistency

    target = Path(arguments.target)
    try:
        if target.is_dir():
            model, forms = consistency.load_package(target)
        elif arguments.target in consistency.BUILT_IN:
            model, forms = consistency.BUILT_IN[arguments.target]()
        else:
            raise UsageError("target", f"{arguments.target!r} is neither a package folder nor "
                             f"a built-in device ({', '.join(sorted(consistency.BUILT_IN))})")
        results = consistency.check_device(model, forms, sympy=not arguments.no_sympy)
    except UsageError as error:
        print(error, file=sys.stderr)
        return 2
    except (HapticCodegenError, ImportError) as error:
        print(f"target: {error}", file=sys.stderr)
        return 2
    for result in results:
        verdict = "ok  " if result.passed else "FAIL"
        print(f"{verdict} {result.name:<12} {result.error:9.2e} <= {result.tolerance:7.0e}  "
              f"{result.detail}")
    return 0 if all(result.passed for result in results) else 1
